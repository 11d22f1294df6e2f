// foresight log export --candump FILE.mcap: the CAN traffic of a run log (every frame received and
// sent, in the order the controller saw them) in `candump -l` format, which canplayer, cansniffer
// and log2asc read: "(seconds.microseconds) interface id#data" per frame.
#include "commands.hpp"

#include "foresight/rt/mcap.hpp"
#include "foresight/rt/record_codec.hpp"
#include "foresight/rt/run_recorder.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

namespace foresight::apps {
namespace {

struct ExportOptions {
  std::string file;
  std::string interface = "can0";
  std::string out;  // empty: stdout
};

// One frame as candump -l writes it (linux/can.h: CAN_ERR_FLAG 0x20000000 on error frames).
std::string CandumpLine(std::int64_t t_ns, const drivers::CanFrame& f, const std::string& interface) {
  char line[96];
  const auto t = static_cast<unsigned long long>(t_ns < 0 ? 0 : t_ns);
  int n = std::snprintf(line, sizeof line, "(%llu.%06llu) %s ", t / 1'000'000'000ULL, (t % 1'000'000'000ULL) / 1000ULL,
                        interface.c_str());
  if (f.error) {
    n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), "%08X#", f.id | 0x20000000u);
  } else {
    n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), f.extended ? "%08X#" : "%03X#", f.id);
  }
  if (f.remote) {
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), "R");
  } else {
    for (int i = 0; i < f.dlc && i < 8; ++i)
      n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), "%02X",
                         f.data[static_cast<std::size_t>(i)]);
  }
  return line;
}

void Export(const ExportOptions& opt) {
  rt::McapContents log;
  try {
    log = rt::ReadMcap(opt.file);
  } catch (const rt::McapError& e) {
    throw CommandError(std::string("log export: ") + e.what());
  }
  std::map<std::uint16_t, std::string> topics;
  for (const rt::McapChannel& c : log.channels) topics[c.id] = c.topic;
  std::ofstream file;
  if (!opt.out.empty()) {
    file.open(opt.out);
    if (!file) throw CommandError("log export: cannot write " + opt.out);
  }
  std::ostream& out = opt.out.empty() ? std::cout : file;
  std::size_t frames = 0;
  for (std::size_t i = 0; i < log.messages.size(); ++i) {
    const rt::McapMessage& m = log.messages[i];
    const auto topic = topics.find(m.channel_id);
    if (topic == topics.end() || (topic->second != rt::kTopicCanRx && topic->second != rt::kTopicCanTx)) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(m.data.begin(), m.data.end());
      if (!j.contains("frame")) continue;  // a Receive that found nothing
      out << CandumpLine(static_cast<std::int64_t>(m.log_time_ns), rt::CanFrameFromJson(j.at("frame")), opt.interface)
          << '\n';
      ++frames;
    } catch (const std::exception& e) {
      throw CommandError("log export: " + opt.file + ": " + topic->second + " message " + std::to_string(i) + ": " +
                         e.what());
    }
  }
  out.flush();
  if (!out)
    throw CommandError("log export: writing " + (opt.out.empty() ? std::string("stdout") : opt.out) + " failed");
  std::fprintf(stderr, "log export: %zu frame(s)%s\n", frames,
               log.damage ? (", up to the damage: " + log.damage->message).c_str() : "");
}

}  // namespace

void RegisterLog(CLI::App& app) {
  CLI::App* log = app.add_subcommand("log", "Run logs recorded with foresight run --record");
  log->require_subcommand(1);
  auto opt = std::make_shared<ExportOptions>();
  CLI::App* sub =
      log->add_subcommand("export", "Write a run log's CAN traffic in candump -l format (canplayer reads it)");
  bool candump = false;
  sub->add_flag("--candump", candump, "candump -l format (the only one)")->required();
  sub->add_option("file", opt->file, "The run log (MCAP)")->required()->check(CLI::ExistingFile);
  sub->add_option("--interface", opt->interface, "The interface name written on each line")->capture_default_str();
  sub->add_option("--out", opt->out, "Write here instead of standard output");
  sub->callback([opt]() { Export(*opt); });
}

}  // namespace foresight::apps
