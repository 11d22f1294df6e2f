#include "foresight/sim_hil/block_meshes.hpp"

#include "foresight/sim_hil/suites.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace foresight::sim_hil {
namespace {

constexpr std::uintmax_t kMaxObjBytes = 16u << 20;

std::string Where(std::string_view source, int line) {
  return std::string(source) + ": line " + std::to_string(line) + ": ";
}

// The whitespace-separated tokens of one line.
std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

double Coordinate(std::string_view token, std::string_view source, int line) {
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || !std::isfinite(value)) {
    throw MeshError(Where(source, line) + "vertex coordinate '" + std::string(token) + "' is not a finite number");
  }
  return value;
}

// The vertex index of one face corner ("7", "7/2", "7//3", "-1/..."), 0-based into `count` vertices.
std::size_t CornerIndex(std::string_view token, std::size_t count, std::string_view source, int line) {
  const std::string_view index = token.substr(0, token.find('/'));
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(index.data(), index.data() + index.size(), value);
  if (ec != std::errc() || ptr != index.data() + index.size() || value == 0) {
    throw MeshError(Where(source, line) + "face corner '" + std::string(token) + "' has no valid vertex index");
  }
  const long long resolved = value > 0 ? value - 1 : static_cast<long long>(count) + value;
  if (resolved < 0 || resolved >= static_cast<long long>(count)) {
    throw MeshError(Where(source, line) + "face corner '" + std::string(token) + "' names vertex " +
                    std::to_string(value) + " of " + std::to_string(count) + " defined so far");
  }
  return static_cast<std::size_t>(resolved);
}

}  // namespace

TriangleMesh ParseObj(std::string_view text, std::string_view source) {
  TriangleMesh mesh;
  mesh.source = source;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::size_t> corners;
  int line_number = 0;
  for (std::size_t begin = 0; begin < text.size();) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    const std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    const std::vector<std::string_view> t = Tokens(line);
    if (t.empty()) continue;
    if (t[0] == "v") {
      // x y z, and an optional w or colour that the renderer does not use.
      if (t.size() < 4) throw MeshError(Where(source, line_number) + "a vertex needs x, y and z");
      vertices.emplace_back(Coordinate(t[1], source, line_number), Coordinate(t[2], source, line_number),
                            Coordinate(t[3], source, line_number));
    } else if (t[0] == "f") {
      if (t.size() < 4) throw MeshError(Where(source, line_number) + "a face needs at least 3 vertices");
      corners.clear();
      for (std::size_t i = 1; i < t.size(); ++i)
        corners.push_back(CornerIndex(t[i], vertices.size(), source, line_number));
      for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
        mesh.triangles_B.push_back({vertices[corners[0]], vertices[corners[i]], vertices[corners[i + 1]]});
      }
    }
  }
  if (mesh.triangles_B.empty()) throw MeshError(std::string(source) + ": no faces (no 'f' records)");
  return mesh;
}

TriangleMesh LoadObj(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw MeshError(path.string() + ": cannot read mesh: " + ec.message());
  if (size > kMaxObjBytes) {
    throw MeshError(path.string() + ": mesh file of " + std::to_string(size) + " bytes, more than the 16 MiB allowed");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw MeshError(path.string() + ": cannot read mesh");
  return ParseObj(text.str(), path.string());
}

BlockMeshes BlockMeshes::LoadPublished() { return Load(ScenarioRoot() / "vft" / "blocks"); }

BlockMeshes BlockMeshes::Load(const std::filesystem::path& dir) {
  BlockMeshes out;
  for (const models::ShapeDef& shape : models::BuiltinShapes()) {
    out.meshes_[static_cast<std::size_t>(shape.shape_class)] = LoadObj(dir / (std::string(shape.name) + ".obj"));
  }
  return out;
}

const TriangleMesh& BlockMeshes::Of(models::ShapeClass shape) const {
  if (shape == models::ShapeClass::kUnknown)
    throw std::invalid_argument("BlockMeshes::Of: no mesh for an unknown shape");
  return meshes_[static_cast<std::size_t>(shape)];
}

}  // namespace foresight::sim_hil
