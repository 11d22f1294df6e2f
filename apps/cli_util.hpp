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

// `given` when not empty, else NAME in the data folder's config/ (models/data_files.hpp), which it
// names on stderr so that a run says which file it loaded. Throws CommandError when there is none.
std::string ConfigFileOr(const std::string& given, std::string_view name);
// The shipped scene vft/hard/test10.txt on the data search path (the default of demo and benches).
std::filesystem::path DefaultScene();
// What --help shows as the default of a configuration option.
std::string DataDefault(std::string_view name);

// --collision-margin-mm on a subcommand that builds a reference world (left unset: the scene's
// or suite's default), and the margin in metres it asks for.
void AddCollisionMarginOption(CLI::App* sub, std::optional<double>* margin_mm);
double CollisionMargin_m(const std::optional<double>& margin_mm, double default_m);

}  // namespace foresight::apps
