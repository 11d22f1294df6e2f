// Triangle meshes for the simulated camera: a Wavefront OBJ reader (vertices and faces only) and
// the published block meshes (scenarios/vft/blocks/, copied from the VFT repository; SOURCES.md),
// which the renderer can draw instead of the library's exact prisms.
#pragma once

#include "foresight/models/shapes.hpp"

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::sim_hil {

// A bad OBJ file; the message names the file and line.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Triangles in the body frame B (m); polygons of the file are split into fans.
struct TriangleMesh {
  std::vector<std::array<Eigen::Vector3d, 3>> triangles_B;
  std::string source;  // file name, for messages
};

// Reads the `v` and `f` records of OBJ text (`f` indices 1-based or negative = relative, with
// optional /vt/vn parts); every other record is skipped. Throws MeshError naming `source` and the
// line for a malformed number, an index out of range, a face of fewer than 3 vertices, a
// non-finite coordinate or a file without faces.
TriangleMesh ParseObj(std::string_view text, std::string_view source);
// The same from a file (at most 16 MiB); throws MeshError when it cannot be read.
TriangleMesh LoadObj(const std::filesystem::path& path);

// One mesh per built-in shape, read from `dir`/<shape name>.obj (cube.obj, rect.obj, ...).
class BlockMeshes {
 public:
  // The shipped published meshes: ScenarioRoot()/vft/blocks.
  static BlockMeshes LoadPublished();
  static BlockMeshes Load(const std::filesystem::path& dir);

  const TriangleMesh& Of(models::ShapeClass shape) const;

 private:
  std::array<TriangleMesh, models::kNumBuiltinShapes> meshes_;
};

}  // namespace foresight::sim_hil
