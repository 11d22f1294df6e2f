#include "foresight/sim_hil/block_meshes.hpp"

#include "foresight/sim_hil/rgbd_camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace foresight::sim_hil {
namespace {

// The message of the MeshError that parsing `text` throws ("" when it parses).
std::string ParseError(const std::string& text) {
  try {
    ParseObj(text, "test.obj");
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseObj, SplitsPolygonsIntoFansAndResolvesRelativeIndices) {
  const TriangleMesh mesh = ParseObj(
      "# a unit square and a triangle\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\nv 0 0 1\nf -1 1//1 2\n",
      "test.obj");
  ASSERT_EQ(mesh.triangles_B.size(), 3u);
  EXPECT_EQ(mesh.triangles_B[1][2], Eigen::Vector3d(0, 1, 0));  // the fan's second triangle: 1 3 4
  EXPECT_EQ(mesh.triangles_B[2][0], Eigen::Vector3d(0, 0, 1));  // -1: the last vertex so far
  EXPECT_EQ(mesh.source, "test.obj");
}

TEST(ParseObj, BadRecordsAreRefusedNamingFileAndLine) {
  EXPECT_EQ(ParseError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "");
  EXPECT_NE(ParseError("v 0 0 0\nv 1 zero 0\n").find("test.obj: line 2: vertex coordinate 'zero'"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 nan\n").find("line 1"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0\n").find("needs x, y and z"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 0\nv 1 0 0\nf 1 2\n").find("line 3: a face needs at least 3"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").find("names vertex 4 of 3"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n").find("names vertex -4"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 0\nf 0 1 1\n").find("no valid vertex index"), std::string::npos);
  EXPECT_NE(ParseError("v 0 0 0\n").find("no faces"), std::string::npos);
  EXPECT_THROW(LoadObj("/nonexistent/cube.obj"), MeshError);
}

// The published meshes have the library shapes' extents: the cross-section's bounding box in x
// and y, and the height along z, centred on the body origin.
TEST(BlockMeshes, PublishedMeshesMatchTheLibraryShapes) {
  const BlockMeshes meshes = BlockMeshes::LoadPublished();
  for (const models::ShapeDef& shape : models::BuiltinShapes()) {
    SCOPED_TRACE(std::string(shape.name));
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1.0), hi = -lo;
    for (const auto& t : meshes.Of(shape.shape_class).triangles_B) {
      for (const Eigen::Vector3d& p : t) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    models::Vec2 box_lo = models::Vec2::Constant(1.0), box_hi = -box_lo;
    for (const models::ConvexPolygon& part : shape.cross_section_B.parts()) {
      for (const models::Vec2& v : part.vertices()) box_lo = box_lo.cwiseMin(v), box_hi = box_hi.cwiseMax(v);
    }
    EXPECT_NEAR(lo.x(), box_lo.x(), 0.0006);
    EXPECT_NEAR(hi.x(), box_hi.x(), 0.0006);
    EXPECT_NEAR(lo.y(), box_lo.y(), 0.0006);
    EXPECT_NEAR(hi.y(), box_hi.y(), 0.0006);
    EXPECT_NEAR(hi.z() - lo.z(), shape.height_m, 0.0002);
    EXPECT_NEAR(hi.z() + lo.z(), 0.0, 0.0002);
  }
  EXPECT_THROW(meshes.Of(models::ShapeClass::kUnknown), std::invalid_argument);
}

RenderBody Block(models::ShapeClass shape, const TriangleMesh* mesh) {
  const models::ShapeDef& def = models::GetShape(shape);
  RenderBody b;
  b.cross_section_B = def.cross_section_B;
  b.height_m = def.height_m;
  b.X_WB.translation() = Eigen::Vector3d(0.52, -0.03, 0.5 * def.height_m);
  b.X_WB.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.mesh = mesh;
  return b;
}

// A box drawn from its mesh covers the same pixels at the same depth as its exact prism.
TEST(BlockMeshes, ACubeMeshRendersAsItsPrism) {
  const BlockMeshes meshes = BlockMeshes::LoadPublished();
  SceneRenderer renderer;
  const std::vector<RenderBody> prism = {Block(models::ShapeClass::kCube, nullptr)};
  const std::vector<RenderBody> mesh = {Block(models::ShapeClass::kCube, &meshes.Of(models::ShapeClass::kCube))};
  const cv::Mat a = renderer.RenderRgbd(prism).depth.clone(), b = renderer.RenderRgbd(mesh).depth;
  const cv::Mat differs = a != b;
  EXPECT_LE(cv::countNonZero(differs), 40);  // pixels on an edge may fall either way
  EXPECT_GT(cv::countNonZero(a < renderer.RenderRgbd({}).depth), 1000);
}

// A concave block drawn from its mesh shows the notch the library's compound prism has.
TEST(BlockMeshes, TheConcaveMeshHasItsNotch) {
  const BlockMeshes meshes = BlockMeshes::LoadPublished();
  SceneRenderer renderer;
  const std::vector<RenderBody> mesh = {Block(models::ShapeClass::kConcave, &meshes.Of(models::ShapeClass::kConcave))};
  const RgbdFrame frame = renderer.RenderRgbd(mesh);
  const RenderBody& body = mesh[0];
  auto depth_at = [&](double x_B, double y_B) {
    const Eigen::Vector3d p_C = renderer.camera().model.X_WC.inverse() * (body.X_WB * Eigen::Vector3d(x_B, y_B, 0.0));
    const models::CameraModel& k = renderer.camera().model;
    const int u = static_cast<int>(std::lround(k.fx_px * p_C.x() / p_C.z() + k.cx_px));
    const int v = static_cast<int>(std::lround(k.fy_px * p_C.y() / p_C.z() + k.cy_px));
    return frame.depth.at<std::uint16_t>(v, u) * k.depth_unit_m;
  };
  const double table_m = renderer.camera().model.X_WC.translation().z();
  EXPECT_NEAR(depth_at(0.0, 0.015), table_m, 0.002);            // inside the notch: the table
  EXPECT_NEAR(depth_at(0.035, 0.015), table_m - 0.045, 0.002);  // beside it: the block's top
  EXPECT_NEAR(depth_at(0.0, -0.015), table_m - 0.045, 0.002);   // below it
}

TEST(ColourNoise, IsDeterministicDarkensTheCornersAndLeavesDepthAlone) {
  CameraConfig clean;
  CameraConfig noisy;
  noisy.colour_noise.enabled = true;
  noisy.colour_noise.seed = 9;
  const std::vector<RenderBody> none;
  const RgbdFrame a = SceneRenderer(clean).RenderRgbd(none);
  const RgbdFrame b = SceneRenderer(noisy).RenderRgbd(none), c = SceneRenderer(noisy).RenderRgbd(none);
  EXPECT_EQ(cv::countNonZero(b.rgb.reshape(1) != c.rgb.reshape(1)), 0);
  EXPECT_EQ(cv::countNonZero(a.depth != b.depth), 0);
  const cv::Rect centre(300, 220, 40, 40), corner(0, 0, 40, 40);
  const double centre_clean = cv::mean(a.rgb(centre))[0], centre_noisy = cv::mean(b.rgb(centre))[0];
  const double corner_noisy = cv::mean(b.rgb(corner))[0];
  EXPECT_NEAR(centre_noisy, centre_clean, 1.0);
  EXPECT_LT(corner_noisy, 0.85 * centre_clean);
  EXPECT_GT(corner_noisy, 0.75 * centre_clean);
  // Noise of about sigma_counts per channel in a patch of one colour.
  cv::Mat red;
  cv::extractChannel(b.rgb(centre), red, 0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(red, mean, stddev);
  EXPECT_NEAR(stddev[0], noisy.colour_noise.sigma_counts, 1.0);
  noisy.colour_noise.seed = 10;
  const RgbdFrame d = SceneRenderer(noisy).RenderRgbd(none);
  EXPECT_GT(cv::countNonZero(b.rgb.reshape(1) != d.rgb.reshape(1)), 100000);
}

}  // namespace
}  // namespace foresight::sim_hil
