#include "foresight/models/data_files.hpp"

#include "test_files.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

namespace foresight::models {
namespace {

// A folder in the installed layout: config/robot.yaml and scenarios/.
std::filesystem::path MakeDataDir(const std::string& name) {
  std::filesystem::path dir = testing::TempDir(name);
  std::filesystem::create_directories(dir / "config");
  std::filesystem::create_directories(dir / "scenarios");
  std::ofstream(dir / "config" / "robot.yaml") << "# test\n";
  return dir;
}

// Each test starts and ends with neither the flag nor the variable set.
class DataFiles : public ::testing::Test {
 protected:
  void SetUp() override { Clear(); }
  void TearDown() override { Clear(); }
  static void Clear() {
    SetDataDirFlag({});
    unsetenv("FORESIGHT_DATA_DIR");
  }
};

TEST_F(DataFiles, WithNothingSetTheSourceTreeIsFoundLast) {
  const std::vector<DataRoot> path = DataSearchPath();
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.back().origin, "build tree");
  const DataRoot root = FindDataRoot();
  EXPECT_EQ(root.origin, "build tree");
  EXPECT_TRUE(std::filesystem::exists(root.config_dir / "drives.yaml"));
  EXPECT_TRUE(std::filesystem::exists(root.scenario_dir / "vft" / "hard" / "test10.txt"));
}

TEST_F(DataFiles, TheEnvironmentVariableComesBeforeTheSourceTree) {
  const std::filesystem::path dir = MakeDataDir("data-env");
  setenv("FORESIGHT_DATA_DIR", dir.c_str(), 1);
  const DataRoot root = FindDataRoot();
  EXPECT_EQ(root.origin, "FORESIGHT_DATA_DIR");
  EXPECT_EQ(root.config_dir, dir / "config");
  EXPECT_EQ(root.scenario_dir, dir / "scenarios");
  EXPECT_EQ(DataConfigFile("robot.yaml"), dir / "config" / "robot.yaml");
}

TEST_F(DataFiles, TheFlagComesBeforeTheEnvironmentVariable) {
  const std::filesystem::path flag = MakeDataDir("data-flag"), env = MakeDataDir("data-flag-env");
  setenv("FORESIGHT_DATA_DIR", env.c_str(), 1);
  SetDataDirFlag(flag);
  const std::vector<DataRoot> path = DataSearchPath();
  ASSERT_GE(path.size(), 3U);
  EXPECT_EQ(path[0].origin, "--data-dir");
  EXPECT_EQ(path[1].origin, "FORESIGHT_DATA_DIR");
  EXPECT_EQ(FindDataRoot().config_dir, flag / "config");
}

TEST_F(DataFiles, AnExplicitFolderWithoutConfigIsAnErrorNotSkipped) {
  const std::filesystem::path empty = testing::TempDir("data-empty");
  SetDataDirFlag(empty);
  const std::string error = testing::ErrorOf([] { FindDataRoot(); });
  EXPECT_NE(error.find("--data-dir " + empty.string()), std::string::npos) << error;
  EXPECT_NE(error.find("no config/ folder"), std::string::npos) << error;
}

TEST_F(DataFiles, AMissingFileNamesThePathAndWhereTheFolderCameFrom) {
  setenv("FORESIGHT_DATA_DIR", MakeDataDir("data-missing").c_str(), 1);
  const std::string error = testing::ErrorOf([] { DataConfigFile("drives.yaml"); });
  EXPECT_NE(error.find("config/drives.yaml: no such configuration file"), std::string::npos) << error;
  EXPECT_NE(error.find("FORESIGHT_DATA_DIR"), std::string::npos) << error;
}

}  // namespace
}  // namespace foresight::models
