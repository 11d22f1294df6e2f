// Replays every committed fuzz input through its target's body in the normal build (gcc, no
// libFuzzer): tests/fuzz/corpus/<target>/ (the seeds) and tests/fuzz/regressions/<target>/ (each
// input that once crashed, kept after the fix). One test per file, named
// fuzz_corpus_<target>.<corpus|regression>_<file>; a body that crashes, aborts or throws fails it.
#include "fuzz_targets.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#ifndef FORESIGHT_FUZZ_DIR
#error "FORESIGHT_FUZZ_DIR must name tests/fuzz"
#endif

namespace foresight::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A gtest name from a file name: letters, digits and '_' only.
std::string TestName(std::string_view kind, const fs::path& file) {
  std::string name = std::string(kind) + "_" + file.filename().string();
  std::replace_if(
      name.begin(), name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) == 0; }, '_');
  return name;
}

// The files of one folder, sorted (an absent folder has none).
std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class ReplayInput : public ::testing::Test {
 public:
  ReplayInput(FuzzBody body, fs::path file) : body_(body), file_(std::move(file)) {}
  void TestBody() override {
    const std::vector<std::uint8_t> bytes = ReadBytes(file_);
    SCOPED_TRACE(file_.string());
    EXPECT_EQ(body_(bytes.data(), bytes.size()), 0);
  }

 private:
  FuzzBody body_;
  fs::path file_;
};

// Registers one test per committed input of every target, before main runs.
bool RegisterReplays() {
  const fs::path root = FORESIGHT_FUZZ_DIR;
  for (const FuzzTarget& target : kFuzzTargets) {
    const std::string suite = "fuzz_corpus_" + std::string(target.name.substr(target.name.find('_') + 1));
    for (const auto& [kind, folder] : {std::pair{"corpus", "corpus"}, std::pair{"regression", "regressions"}}) {
      for (const fs::path& file : FilesIn(root / folder / target.name)) {
        const FuzzBody body = target.body;
        ::testing::RegisterTest(suite.c_str(), TestName(kind, file).c_str(), nullptr, nullptr, __FILE__, __LINE__,
                                [body, file]() -> ::testing::Test* { return new ReplayInput(body, file); });
      }
    }
  }
  return true;
}

const bool kRegistered = RegisterReplays();

// Every target has committed seeds, so none of them runs without being replayed.
TEST(fuzz_corpus_all, EveryTargetHasSeeds) {
  ASSERT_TRUE(kRegistered);
  for (const FuzzTarget& target : kFuzzTargets) {
    EXPECT_FALSE(FilesIn(fs::path(FORESIGHT_FUZZ_DIR) / "corpus" / target.name).empty()) << target.name;
  }
}

}  // namespace
}  // namespace foresight::fuzz
