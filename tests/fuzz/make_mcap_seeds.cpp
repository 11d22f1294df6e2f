// Writes fuzz_mcap_reader's generated seeds with the project's own writers (run once; the output
// is committed under tests/fuzz/corpus/fuzz_mcap_reader/):
//   run_log.mcap        a short run as foresight run --record writes it (rt::RunRecorder): CAN
//                       rx/tx, an observation of two objects, a decision, a log line, the summary;
//   run_log_nocrc.mcap  the same with every CRC field 0 ("not computed"), so mutated chunks are
//                       still read;
//   run_log_cut.mcap    the same cut in the middle (a crashed run);
//   chunks.mcap         rt::McapWriter with small chunks, a schema-less channel and metadata.
//   fuzz_make_mcap_seeds OUT_DIR
#include "foresight/drivers/can_frame.hpp"
#include "foresight/models/world_state.hpp"
#include "foresight/rt/mcap.hpp"
#include "foresight/rt/run_recorder.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace foresight {
namespace {

rt::Observation TwoObjects() {
  rt::Observation o;
  o.world.scene.objects.push_back(
      models::MakeObjectModel(models::ShapeClass::kCube, Eigen::Matrix3d::Identity(), nullptr));
  o.world.scene.objects.push_back(
      models::MakeObjectModel(models::ShapeClass::kConcave, Eigen::Matrix3d::Identity(), nullptr));
  o.world.state.pose(o.world.state.num_objects++) = {0.5, 0.0, 0.1};
  o.world.state.pose(o.world.state.num_objects++) = {0.53, 0.047, -2.9};
  o.world.scene.target = 0;
  o.capture_ns = 4'000'000;
  o.target_found = true;
  o.object_ids = {1, 2};
  return o;
}

anytime_mcts::Plan OnePush() {
  anytime_mcts::Plan p;
  p.kind = anytime_mcts::Plan::Kind::kPush;
  p.pushes[0].start_W = {0.45, -0.02};
  p.pushes[0].direction_rad = 0.5;
  p.pushes[0].length_m = 0.05;
  p.num_pushes = 1;
  p.expected_value = 0.7;
  p.stats.threads = 2;
  p.stats.iterations = 100;
  return p;
}

void WriteRunLog(const std::filesystem::path& path) {
  rt::RunRecorder recorder(path);
  recorder.WriteMetadata("foresight", {{"version", "0.1.0"}, {"command", "foresight run --sim"}});
  recorder.WriteMetadata("config", {{"robot.yaml", "planner:\n  kind: mcts\n"}});
  rt::CanLogEntry rx;
  rx.kind = rt::CanLogEntry::Kind::kReceived;
  rx.frame = drivers::MakeFrame(0x181, {0x37, 0x06, 0x10, 0x27, 0x00, 0x00});
  rx.t_ns = 1'000'000;
  recorder.OnCan(rx);
  rt::CanLogEntry nothing;
  nothing.t_ns = 2'000'000;
  recorder.OnCan(nothing);
  rt::CanLogEntry tx;
  tx.kind = rt::CanLogEntry::Kind::kSent;
  tx.frame = drivers::MakeFrame(0x080, {});
  tx.t_ns = 3'000'000;
  recorder.OnCan(tx);
  recorder.OnObservation(4'000'000, 5'000'000, TwoObjects());
  recorder.OnDecision({6'000'000, 12.5, OnePush()});
  recorder.OnLog(7'000'000, "push 1 of 1");
  recorder.Finish(nlohmann::json{{"actions", 1}});
}

void WriteChunks(const std::filesystem::path& path) {
  rt::McapWriter w(path, rt::McapWriterOptions{.profile = "", .chunk_span_ns = 1000, .chunk_size_bytes = 64});
  const std::uint16_t schema = w.AddSchema("foresight.Json", "jsonschema", rt::McapBytes(R"({"type":"object"})"));
  const std::uint16_t state = w.AddChannel("/robot/state", "json", schema, {{"rate_hz", "250"}});
  const std::uint16_t raw = w.AddChannel("/raw", "x-bytes", 0);
  w.WriteMetadata("run", {{"robot", "ur5e"}});
  for (std::uint32_t k = 0; k < 6; ++k) {
    const std::uint64_t t_ns = 1000u * k;
    w.Write(state, k, t_ns, t_ns, rt::McapBytes("{\"seq\":" + std::to_string(k) + "}"));
    w.Write(raw, k, t_ns, t_ns + 1, rt::McapBytes(std::string(k, 'x')));
  }
  w.Close();
}

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// Zeroes a little-endian u32 field inside a record's content.
void ZeroU32(std::vector<std::uint8_t>& file, std::size_t at) {
  for (std::size_t i = 0; i < 4 && at + i < file.size(); ++i) file[at + i] = 0;
}

// The same file with its chunk, data section and summary CRCs 0 (MCAP: "not computed").
std::vector<std::uint8_t> WithoutCrcs(std::vector<std::uint8_t> file) {
  constexpr std::size_t kMagicBytes = 8, kPrefixBytes = 9;
  std::size_t at = kMagicBytes;
  while (at + kPrefixBytes <= file.size()) {
    const std::uint8_t opcode = file[at];
    std::uint64_t length = 0;
    for (int b = 7; b >= 0; --b) length = length << 8 | file[at + 1 + static_cast<std::size_t>(b)];
    const std::size_t content = at + kPrefixBytes;
    if (opcode == 0x06) ZeroU32(file, content + 24);  // Chunk: start, end, uncompressed size, then the CRC
    if (opcode == 0x0F) ZeroU32(file, content);       // Data End: data_section_crc
    if (opcode == 0x02) ZeroU32(file, content + 16);  // Footer: summary start, offset start, then the CRC
    at = content + static_cast<std::size_t>(length);
  }
  return file;
}

void WriteMcapSeeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  WriteRunLog(dir / "run_log.mcap");
  WriteChunks(dir / "chunks.mcap");
  const std::vector<std::uint8_t> log = ReadBytes(dir / "run_log.mcap");
  WriteBytes(dir / "run_log_nocrc.mcap", WithoutCrcs(log));
  WriteBytes(dir / "run_log_cut.mcap",
             std::vector<std::uint8_t>(log.begin(), log.begin() + static_cast<std::ptrdiff_t>(log.size() / 2)));
}

}  // namespace
}  // namespace foresight

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_mcap_seeds OUT_DIR\n");
    return 2;
  }
  try {
    foresight::WriteMcapSeeds(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_mcap_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
