// Helpers shared by subcommands: numeric list parsing with clear errors, output folders, JSON.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::apps {

// Parses "a,b,c" into exactly `count` finite numbers; throws CommandError naming the option,
// the expected form and the offending text.
std::vector<double> ParseNumberList(std::string_view text, std::size_t count, std::string_view option,
                                    std::string_view form);

// Creates a folder (and parents); throws CommandError when it cannot.
void MakeDirectory(const std::filesystem::path& dir);

// Writes JSON (indented) to a file; throws CommandError when it cannot.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& j);

// Prints a benchmark report (one "key value" line per figure) and writes it as JSON when
// json_path is not empty.
void PrintReport(const nlohmann::json& report, const std::string& json_path);

// The project's parameter and configuration folder (config/ in the source tree).
std::filesystem::path ConfigDir();

}  // namespace foresight::apps
