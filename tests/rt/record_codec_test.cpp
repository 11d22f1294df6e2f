#include "foresight/rt/record_codec.hpp"

#include "planar_worlds.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace foresight::rt {
namespace {

using models::ShapeClass;

// Bit-for-bit equality of doubles (NaN included).
bool SameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

Observation SomeObservation() {
  Observation o;
  o.world = testing::MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.1}, {ShapeClass::kConcave, 0.53, 0.047, -2.9}});
  // A measured two-part outline and values without a short decimal form.
  models::Footprint f(models::ConvexPolygon::Box({0.0, 0.0}, 0.02, 0.01));
  f.AddPart(models::ConvexPolygon::Box({0.03, 0.0}, 0.01, 1.0 / 3.0 * 0.03));
  o.world.scene.objects.push_back(models::MakeUnknownObjectModel(f, 0.0451234567890123));
  o.world.state.pose(o.world.state.num_objects++) = {0.1 + 0.2, std::nextafter(0.05, 1.0), 1e-300};
  o.world.state.flags[1] = models::kOutOfWorkspace;
  o.world.scene.target = 1;
  o.capture_ns = 123456789012345;
  o.target_found = true;
  o.problem = "two \"pieces\"";
  o.object_ids = {4, -1, 7};
  return o;
}

TEST(RecordCodec, AnObservationReadsBackBitForBit) {
  const Observation o = SomeObservation();
  const Observation r = ObservationFromJson(nlohmann::json::parse(ObservationJson(o).dump()));
  ASSERT_EQ(r.world.state.num_objects, o.world.state.num_objects);
  ASSERT_EQ(r.world.scene.objects.size(), o.world.scene.objects.size());
  for (int i = 0; i < o.world.state.num_objects; ++i) {
    EXPECT_TRUE(SameBits(r.world.state.pose(i).x_m, o.world.state.pose(i).x_m)) << i;
    EXPECT_TRUE(SameBits(r.world.state.pose(i).y_m, o.world.state.pose(i).y_m)) << i;
    EXPECT_TRUE(SameBits(r.world.state.pose(i).yaw_rad, o.world.state.pose(i).yaw_rad)) << i;
    EXPECT_EQ(r.world.state.flags[static_cast<std::size_t>(i)], o.world.state.flags[static_cast<std::size_t>(i)]);
    const models::ObjectModel& a = o.world.scene.objects[static_cast<std::size_t>(i)];
    const models::ObjectModel& b = r.world.scene.objects[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.shape_class, b.shape_class);
    EXPECT_TRUE(SameBits(a.height_m, b.height_m));
    ASSERT_EQ(a.footprint_B.num_parts(), b.footprint_B.num_parts());
    for (int p = 0; p < a.footprint_B.num_parts(); ++p) {
      ASSERT_EQ(a.footprint_B.part(p).size(), b.footprint_B.part(p).size());
      for (int v = 0; v < a.footprint_B.part(p).size(); ++v) {
        EXPECT_TRUE(SameBits(a.footprint_B.part(p)[v].x(), b.footprint_B.part(p)[v].x()));
        EXPECT_TRUE(SameBits(a.footprint_B.part(p)[v].y(), b.footprint_B.part(p)[v].y()));
      }
    }
  }
  EXPECT_EQ(r.capture_ns, o.capture_ns);
  EXPECT_EQ(r.world.scene.target, 1);
  EXPECT_EQ(r.problem, o.problem);
  EXPECT_EQ(r.object_ids, o.object_ids);
  EXPECT_TRUE(r.target_found);
  EXPECT_EQ(ObservationJson(r).dump(), ObservationJson(o).dump());
}

TEST(RecordCodec, APlanWithNonFiniteValuesReadsBackBitForBit) {
  anytime_mcts::Plan p;
  p.kind = anytime_mcts::Plan::Kind::kPush;
  p.grasp.clearance_m = -std::numeric_limits<double>::infinity();
  p.grasp.score = std::numeric_limits<double>::quiet_NaN();
  p.pushes[0].start_W = {0.4 + 1e-17, -0.1};
  p.pushes[1].direction_rad = 3.0;
  p.num_pushes = 2;
  p.alternatives[0].length_m = 0.05;
  p.num_alternatives = 1;
  p.has_fallback = true;
  p.expected_value = 0.64;
  p.stats.threads = 2;
  p.stats.per_thread_iterations[0] = 300;
  p.stats.per_thread_iterations[1] = 299;
  const anytime_mcts::Plan r = PlanFromJson(nlohmann::json::parse(PlanJson(p).dump()));
  EXPECT_EQ(r.kind, p.kind);
  EXPECT_TRUE(std::isinf(r.grasp.clearance_m) && r.grasp.clearance_m < 0);
  EXPECT_TRUE(std::isnan(r.grasp.score));
  EXPECT_TRUE(SameBits(r.pushes[0].start_W.x(), p.pushes[0].start_W.x()));
  EXPECT_EQ(r.num_pushes, 2);
  EXPECT_EQ(r.num_alternatives, 1);
  EXPECT_EQ(r.stats.per_thread_iterations[1], 299);
  EXPECT_EQ(PlanJson(r).dump(), PlanJson(p).dump());
}

TEST(RecordCodec, ACanFrameReadsBackWithItsTimestamp) {
  drivers::CanFrame f = drivers::MakeFrame(0x181, {0x00, 0xff, 0x7a});
  f.timestamp_ns = 42;
  const drivers::CanFrame r = CanFrameFromJson(CanFrameJson(f));
  EXPECT_EQ(r, f);
  EXPECT_EQ(r.timestamp_ns, 42);
  EXPECT_EQ(CanFrameJson(f)["data"], "00ff7a");
}

TEST(RecordCodec, AMalformedMessageIsAnErrorNamingTheKey) {
  nlohmann::json j = ObservationJson(SomeObservation());
  j.erase("poses_W");
  try {
    ObservationFromJson(j);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run log: missing key 'poses_W'");
  }
  nlohmann::json frame = CanFrameJson(drivers::MakeFrame(0x80, {1, 2}));
  frame["data"] = "01";
  try {
    CanFrameFromJson(frame);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run log: a CAN frame's 'dlc' 2 does not match its data '01'");
  }
  nlohmann::json plan = PlanJson(anytime_mcts::Plan{});
  plan["expected_value"] = "lots";
  try {
    PlanFromJson(plan);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run log: key 'expected_value' is not a number");
  }
}

}  // namespace
}  // namespace foresight::rt
