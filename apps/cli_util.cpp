#include "cli_util.hpp"

#include "commands.hpp"

#include "foresight/models/data_files.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace foresight::apps {

std::vector<double> ParseNumberList(std::string_view text, std::size_t count, std::string_view option,
                                    std::string_view form) {
  std::vector<double> values;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view token = text.substr(pos, end - pos);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (token.empty() || ec != std::errc() || ptr != token.data() + token.size() || !std::isfinite(v)) {
      throw CommandError(std::string(option) + ": '" + std::string(token) + "' in '" + std::string(text) +
                         "' is not a finite number (expected " + std::string(form) + ")");
    }
    values.push_back(v);
    pos = end + 1;
  }
  if (values.size() != count) {
    throw CommandError(std::string(option) + ": expected " + std::to_string(count) + " comma-separated numbers " +
                       std::string(form) + ", got " + std::to_string(values.size()) + " in '" + std::string(text) +
                       "'");
  }
  return values;
}

void MakeDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw CommandError(dir.string() + ": cannot create folder: " + ec.message());
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw CommandError(path.string() + ": cannot open for writing");
  out << text;
  if (!out) throw CommandError(path.string() + ": write failed");
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& j) { WriteText(path, j.dump(2) + "\n"); }

void PrintReport(const nlohmann::json& report, const std::string& json_path) {
  for (const auto& [key, value] : report.items()) std::printf("  %-30s %s\n", key.c_str(), value.dump().c_str());
  if (!json_path.empty()) {
    WriteJson(json_path, report);
    std::printf("wrote %s\n", json_path.c_str());
  }
}

std::string ConfigFileOr(const std::string& given, std::string_view name) {
  if (!given.empty()) return given;
  try {
    const models::DataRoot root = models::FindDataRoot();
    const std::filesystem::path file = models::DataConfigFile(name);
    std::fprintf(stderr, "foresight: %s (%s)\n", file.c_str(), root.origin.c_str());
    return file.string();
  } catch (const std::runtime_error& e) {
    throw CommandError(e.what());
  }
}

std::filesystem::path DefaultScene() {
  try {
    return sim_hil::ScenarioRoot() / "vft" / "hard" / "test10.txt";
  } catch (const std::runtime_error& e) {
    throw CommandError(e.what());
  }
}

std::string DataDefault(std::string_view name) { return std::string(name) + " in the data folder"; }

void AddCollisionMarginOption(CLI::App* sub, std::optional<double>* margin_mm) {
  sub->add_option("--collision-margin-mm", *margin_mm,
                  "Objects collide this much larger on every side, as PyBullet's 1 mm hull margin made them in the "
                  "published scenes (default: 1 for the VFT scenes, 0 otherwise)")
      ->check(CLI::Range(0.0, 1000.0 * sim_hil::kMaxCollisionMargin_m));
}

double CollisionMargin_m(const std::optional<double>& margin_mm, double default_m) {
  return margin_mm ? *margin_mm / 1000.0 : default_m;
}

}  // namespace foresight::apps
