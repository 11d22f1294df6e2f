// Helpers shared by subcommands: numeric list parsing with clear errors, output folders, JSON.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>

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
// Writes `text` as the whole file; errors name the file.
void WriteText(const std::filesystem::path& path, const std::string& text);

// Prints a benchmark report (one "key value" line per figure) and writes it as JSON when
// json_path is not empty.
void PrintReport(const nlohmann::json& report, const std::string& json_path);

// The project's parameter and configuration folder (config/ in the source tree).
std::filesystem::path ConfigDir();

// --collision-margin-mm on a subcommand that builds a reference world (left unset: the scene's
// or suite's default), and the margin in metres it asks for.
void AddCollisionMarginOption(CLI::App* sub, std::optional<double>* margin_mm);
double CollisionMargin_m(const std::optional<double>& margin_mm, double default_m);

}  // namespace foresight::apps
