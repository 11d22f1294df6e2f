#include "foresight/sim_hil/scenario.hpp"

#include "foresight/sim_hil/suites.hpp"

#include <gtest/gtest.h>

namespace foresight::sim_hil {
namespace {

constexpr const char* kTarget =
    "cube.urdf 0.30588235294117647 0.47450980392156861 0.65490196078431373 0.5 0.0 0.0235 0 0 0\n";

std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "scene.txt");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ParseScenario, ReadsObjectsAndTarget) {
  const Scenario s =
      ParseScenario(std::string(kTarget) + "\n# comment\nrect.urdf 1 0.3 0.3 0.55 -0.05 0.0235 0 0 1.5\n", "scene.txt");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].shape, models::ShapeClass::kCube);
  EXPECT_EQ(s.objects[1].shape, models::ShapeClass::kRect);
  EXPECT_EQ(s.objects[1].line, 4);
  EXPECT_DOUBLE_EQ(s.objects[1].p_W.y(), -0.05);
  EXPECT_DOUBLE_EQ(s.objects[1].rpy_rad.z(), 1.5);
}

TEST(ParseScenario, FormatRoundTrips) {
  const Scenario s =
      ParseScenario(std::string(kTarget) + "triangle.urdf 1 0.3 0.3 0.62 -0.08 0.0235 0.1 0.2 1.5\n", "a");
  const Scenario t = ParseScenario(FormatScenario(s), "b");
  ASSERT_EQ(t.objects.size(), 2u);
  EXPECT_EQ(t.objects[1].p_W, s.objects[1].p_W);
  EXPECT_EQ(t.objects[1].rpy_rad, s.objects[1].rpy_rad);
  EXPECT_EQ(t.objects[0].rgb, s.objects[0].rgb);
}

TEST(ParseScenario, RejectsUnknownShape) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "sphere.urdf 1 0 0 0.5 0 0.02 0 0 0\n"),
            "scene.txt: line 2, field 1 (shape): unknown shape 'sphere.urdf' (expected one of cube.urdf, rect.urdf, "
            "half-cube.urdf, cylinder.urdf, half-cylinder.urdf, triangle.urdf, concave.urdf)");
}

TEST(ParseScenario, RejectsWrongFieldCount) {
  EXPECT_EQ(ErrorOf("cube.urdf 0.3 0.4 0.6 0.5 0.0\n"),
            "scene.txt: line 1: expected 10 fields (<shape> r g b x y z roll pitch yaw), found 6");
}

TEST(ParseScenario, RejectsNonNumericValue) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 0 0 0.5 abc 0.02 0 0 0\n"),
            "scene.txt: line 2, field 6 (y): 'abc' is not a number");
}

TEST(ParseScenario, RejectsNonFiniteValue) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 0 0 0.5 0 0.02 0 0 inf\n"),
            "scene.txt: line 2, field 10 (yaw): 'inf' is not a finite number");
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 0 0 nan 0 0.02 0 0 0\n"),
            "scene.txt: line 2, field 5 (x): 'nan' is not a finite number");
}

TEST(ParseScenario, RejectsObjectOutsideWorkspace) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 0 0 0.9 0 0.02 0 0 0\n"),
            "scene.txt: line 2, field 5 (x): x = 0.9 m is outside the workspace [0.276, 0.724]");
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 0 0 0.5 -0.3 0.02 0 0 0\n"),
            "scene.txt: line 2, field 6 (y): y = -0.3 m is outside the workspace [-0.224, 0.224]");
}

TEST(ParseScenario, RejectsColourOutOfRange) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + "cube.urdf 1 2 0 0.5 0 0.02 0 0 0\n"),
            "scene.txt: line 2, field 3 (g): colour 2 is outside [0, 1]");
}

TEST(ParseScenario, RejectsEmptyFile) {
  EXPECT_EQ(ErrorOf(""), "scene.txt: empty scene (no objects; line 1 must be the blue target)");
  EXPECT_EQ(ErrorOf("\n  \n# only a comment\n"), "scene.txt: empty scene (no objects; line 1 must be the blue target)");
}

TEST(ParseScenario, RejectsMissingBlueTarget) {
  EXPECT_EQ(
      ErrorOf("cube.urdf 1 0 0 0.5 0 0.02 0 0 0\n"),
      "scene.txt: line 1: no blue target: the first object must have the target colour RGB (78, 121, 167) / 255 = "
      "(0.306, 0.475, 0.655), found (1, 0, 0)");
}

// A cube of the published set beside the target (45 mm, on the table), x in metres.
std::string CubeAt(double x_m, double z_m = 0.0235) {
  return "cube.urdf 1 0.3 0.3 " + std::to_string(x_m) + " 0.0 " + std::to_string(z_m) + " 0 0 0\n";
}

TEST(ParseScenario, RefusesALineWrittenTwiceNamingBothLines) {
  const std::string rect = "rect.urdf 1 0.3 0.3 0.55 -0.08 0.0235 0 0 1.5\n";
  EXPECT_EQ(ErrorOf(std::string(kTarget) + rect + "# again\n" + rect),
            "scene.txt: lines 2 and 4: the objects overlap by 45.0 mm (at most 2.0 mm is accepted): no real scene "
            "holds them");
}

TEST(ParseScenario, RefusesObjectsOverlappingBeyondTwoMillimetres) {
  EXPECT_NE(ErrorOf(std::string(kTarget) + CubeAt(0.542)).find("lines 1 and 2: the objects overlap by 3.0 mm"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(std::string(kTarget) + CubeAt(0.5435)), "no error");  // 1.5 mm, as published scenes hold
}

TEST(ParseScenario, AcceptsFlushNeighboursAndSettledContacts) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + CubeAt(0.545)), "no error");   // touching
  EXPECT_EQ(ErrorOf(std::string(kTarget) + CubeAt(0.5445)), "no error");  // 0.5 mm in, as settled contacts are
}

// Published vft-simple testo09, lines 1 and 4: a cylinder on its side in the notch of a concave
// block on its side. Their footprints overlap by about 20 mm; their bodies do not.
TEST(ParseScenario, AcceptsABodyLyingInAnotherOnesNotch) {
  const std::string concave =
      "concave.urdf 0.30588235294117649 0.47450980392156861 0.65490196078431373 0.46507567 0.0039482727 "
      "0.023574693 1.5715634 -0.0098858932 3.1409664\n";
  const std::string cylinder =
      "cylinder.urdf 0.949 0.557 0.169 0.46505722 0.0024195355 0.049136464 1.5759375 0.012357125 -0.053515889\n";
  EXPECT_EQ(ErrorOf(concave + cylinder), "no error");
  EXPECT_NE(ErrorOf(concave + cylinder + cylinder).find("lines 2 and 3"), std::string::npos);
}

TEST(ParseScenario, AcceptsABlockRestingOnAnother) {
  EXPECT_EQ(ErrorOf(std::string(kTarget) + CubeAt(0.5, 0.0685)), "no error");
}

TEST(LoadScenario, MissingFileNamesThePath) {
  try {
    LoadScenario("/nonexistent/scene.txt");
    FAIL() << "expected an error";
  } catch (const ScenarioError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/scene.txt: cannot open scene file");
  }
}

TEST(Suites, PublishedScenesAreShipped) {
  EXPECT_EQ(SuiteFiles("vft-simple").size(), 10u);
  EXPECT_EQ(SuiteFiles("vft-hard").size(), 22u);
  EXPECT_EQ(SuiteFiles("pmbs-random-hard").size(), 100u);
  EXPECT_THROW(SuiteFiles("no-such-suite"), std::runtime_error);
  for (const auto& suite : {"vft-simple", "vft-hard", "pmbs-random-hard"}) {
    for (const auto& f : SuiteFiles(suite)) EXPECT_NO_THROW(LoadScenario(f)) << f;
  }
}

}  // namespace
}  // namespace foresight::sim_hil
