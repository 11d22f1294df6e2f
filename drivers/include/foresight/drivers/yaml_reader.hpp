// Typed, strict reads out of a YAML configuration: every failure is an `Error` (constructible from
// a message) naming source:line:column, the key path and what was expected; unknown keys are
// errors, so a misspelt key never falls back to a default. Configure time only.
#pragma once

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>

namespace foresight::drivers {

// Reads typed values out of YAML nodes; every failure names source:line:col and the key path.
template <class Error>
class YamlReader {
 public:
  explicit YamlReader(std::string_view source) : source_(source) {}

  // Parses a whole document; a syntax error names source:line:column.
  YAML::Node Load(std::string_view yaml_text) const {
    try {
      return YAML::Load(std::string(yaml_text));
    } catch (const YAML::ParserException& e) {
      throw Error(source_ + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                  ": YAML syntax error: " + e.msg);
    }
  }

  // A configuration file's text; an unreadable file names the path and what it should hold.
  static std::string ReadFile(const std::filesystem::path& path, std::string_view what) {
    std::ifstream in(path);
    if (!in) throw Error(path.string() + ": cannot read the " + std::string(what));
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& path, const std::string& what) const {
    std::ostringstream out;
    out << source_;
    if (node.IsDefined() && node.Mark().line >= 0) out << ':' << node.Mark().line + 1 << ':' << node.Mark().column + 1;
    out << ": " << path << ": " << what;
    throw Error(out.str());
  }

  // Rejects keys outside `allowed`, so a misspelt key is an error rather than a silent default.
  void CheckKeys(const YAML::Node& map, const std::string& path,
                 std::initializer_list<std::string_view> allowed) const {
    if (!map.IsMap()) Fail(map, path, "expected a mapping");
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      bool known = false;
      for (std::string_view a : allowed) known = known || a == key;
      if (!known) Fail(kv.first, path, "unknown key '" + key + "'");
    }
  }

  YAML::Node Required(const YAML::Node& map, const std::string& path, const char* key) const {
    const YAML::Node value = map[key];
    if (!value.IsDefined() || value.IsNull()) Fail(map, path, std::string("missing key '") + key + "'");
    return value;
  }

  std::int64_t Integer(const YAML::Node& node, const std::string& path, std::int64_t min, std::int64_t max,
                       bool hex_range = false) const {
    const std::string text = node.IsScalar() ? node.Scalar() : std::string();
    std::int64_t value = 0;
    bool ok = !text.empty();
    if (ok) {
      // Decimal or 0x-prefixed hexadecimal, nothing else.
      const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
      const char* first = text.data() + (hex ? 2 : 0);
      const char* last = text.data() + text.size();
      const auto [end, ec] = std::from_chars(first, last, value, hex ? 16 : 10);
      ok = ec == std::errc() && end == last;
    }
    if (!ok || value < min || value > max) {
      std::ostringstream range;
      if (hex_range) {
        range << std::hex << "0x" << min << "..0x" << max;
      } else {
        range << min << ".." << max;
      }
      Fail(node, path, "expected an integer in " + range.str() + ", got '" + Text(node) + "'");
    }
    return value;
  }

  double Number(const YAML::Node& node, const std::string& path, double min, double max) const {
    const std::string text = node.IsScalar() ? node.Scalar() : std::string();
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value) || value < min ||
        value > max) {
      std::ostringstream range;
      range << min << ".." << max;
      Fail(node, path, "expected a number in " + range.str() + ", got '" + Text(node) + "'");
    }
    return value;
  }

  static std::string Text(const YAML::Node& node) {
    if (node.IsScalar()) return node.Scalar();
    if (node.IsSequence()) return "a sequence";
    if (node.IsMap()) return "a mapping";
    return "nothing";
  }

  template <typename Fn>
  void Optional(const YAML::Node& map, const char* key, Fn&& read) const {
    const YAML::Node value = map[key];
    if (value.IsDefined() && !value.IsNull()) read(value);
  }

 private:
  std::string source_;
};

}  // namespace foresight::drivers
