#include "foresight/models/push_params.hpp"

#include <gtest/gtest.h>

namespace foresight::models {
namespace {

std::string ErrorOf(const std::string& yaml) {
  try {
    ParsePushParams(yaml, "p.yaml");
  } catch (const ParamsError& e) {
    return e.what();
  }
  return "no error";
}

std::string Valid() { return FormatPushParams(DefaultPushParams(), "test"); }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(PushParams, FormatAndParseRoundTrip) {
  PushParams p = DefaultPushParams();
  p.For(ShapeClass::kTriangle).cop_offset_m = {0.001, -0.002};
  p.object_object_friction = 0.3;
  const PushParams q = ParsePushParams(FormatPushParams(p, "header\nsecond line"), "round-trip");
  EXPECT_NEAR(q.For(ShapeClass::kTriangle).cop_offset_m.y(), -0.002, 1e-9);
  EXPECT_NEAR(q.object_object_friction, 0.3, 1e-9);
  EXPECT_NEAR(q.For(ShapeClass::kCube).torsion_radius_m, p.For(ShapeClass::kCube).torsion_radius_m, 1e-6);
}

TEST(PushParams, MissingKeyIsNamed) {
  EXPECT_EQ(ErrorOf(Replace(Valid(), "object_object_friction:", "object_friction:")),
            "p.yaml: object_object_friction: missing");
  EXPECT_EQ(ErrorOf(Replace(Valid(), "    torsion_radius_m:", "    radius:")),
            "p.yaml: shapes.cube.torsion_radius_m: missing");
}

TEST(PushParams, NonPositiveFrictionIsRejected) {
  std::string y = Valid();
  const std::size_t at = y.find("pusher_object_friction: ");
  y = y.substr(0, at) + "pusher_object_friction: -0.5\n" + y.substr(y.find('\n', at) + 1);
  EXPECT_EQ(ErrorOf(y), "p.yaml: pusher_object_friction: must be a positive number (got -0.5)");
}

TEST(PushParams, UnknownShapeIsRejected) {
  EXPECT_EQ(ErrorOf(Replace(Valid(), "  cube:", "  sphere:")),
            "p.yaml: shapes.sphere: unknown shape (expected one of cube, rect, half-cube, cylinder, half-cylinder, "
            "triangle, concave)");
}

TEST(PushParams, NonNumericValueIsRejected) {
  EXPECT_EQ(ErrorOf(Replace(Valid(), "post_push_slide_m: ", "post_push_slide_m: abc #")),
            "p.yaml: post_push_slide_m: must be a number (got 'abc')");
}

TEST(PushParams, BrokenYamlAndMissingFile) {
  EXPECT_NE(ErrorOf("shapes: [").find("p.yaml: not valid YAML"), std::string::npos);
  EXPECT_THROW(LoadPushParams("/nonexistent/params.yaml"), ParamsError);
}

TEST(PushParams, CommittedDefaultsLoad) {
  const PushParams p = LoadPushParams(FORESIGHT_CONFIG_DIR "/push_params.yaml");
  EXPECT_GT(p.pusher_object_friction, 0.0);
}

}  // namespace
}  // namespace foresight::models
