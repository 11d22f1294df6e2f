// Writes a sample MCAP file with rt::McapWriter and prints, as JSON on stdout, what a reader must
// find in it: every channel's topic, encoding, schema and message count, the metadata records.
// tests/mcap/check_mcap.mjs reads the file with @mcap/core and compares.
//   mcap_sample_writer OUT.mcap > OUT.json
#include "foresight/rt/mcap.hpp"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using foresight::rt::McapBytes;
using foresight::rt::McapWriter;

struct Expected {
  std::string topic;
  std::string message_encoding;
  std::string schema;  // "" for none
  int count = 0;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: mcap_sample_writer OUT.mcap > OUT.json\n");
    return 2;
  }
  try {
    McapWriter w(argv[1]);
    const std::uint16_t state_schema =
        w.AddSchema("foresight.RobotState", "jsonschema", McapBytes(R"({"type":"object"})"));
    const std::uint16_t state = w.AddChannel("/robot/state", "json", state_schema, {{"rate_hz", "250"}});
    const std::uint16_t camera = w.AddChannel("/camera/color", "x-foresight-png", 0);
    const std::uint16_t event = w.AddChannel("/mission/event", "json", state_schema, {{"source", "mission"}});
    std::vector<Expected> expected = {{"/robot/state", "json", "foresight.RobotState", 0},
                                      {"/camera/color", "x-foresight-png", "", 0},
                                      {"/mission/event", "json", "foresight.RobotState", 0}};
    w.WriteMetadata("run", {{"robot", "ur5e"}, {"scene", "sample"}});

    // 3.5 s at 250 Hz (4 ms): the state every cycle as {"seq":n}, a 20 kB camera frame every 25th
    // (byte i is (seq + i) mod 256), an event every 250th. Chunks close every second of log time.
    const std::uint64_t t0_ns = 1'700'000'000'000'000'000;
    for (std::uint32_t k = 0; k < 875; ++k) {
      const std::uint64_t t = t0_ns + std::uint64_t{k} * 4'000'000;
      const auto json = [](std::uint32_t seq) { return R"({"seq":)" + std::to_string(seq) + "}"; };
      w.Write(state, k, t, t, McapBytes(json(k)));
      ++expected[0].count;
      if (k % 25 == 0) {
        const std::uint32_t seq = k / 25;
        std::vector<std::uint8_t> frame(20'000);
        for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<std::uint8_t>(seq + i);
        w.Write(camera, seq, t, t - 2'000'000, frame);
        ++expected[1].count;
      }
      if (k % 250 == 125) {
        w.Write(event, k / 250, t, t, McapBytes(json(k / 250)));
        ++expected[2].count;
      }
    }
    w.WriteMetadata("end", {{"result", "success"}});
    w.Close();

    std::printf("{\"library\": \"foresight %s\", \"min_chunks\": 3,\n \"channels\": [", FORESIGHT_VERSION);
    for (std::size_t i = 0; i < expected.size(); ++i) {
      const Expected& e = expected[i];
      std::printf("%s\n  {\"topic\": \"%s\", \"message_encoding\": \"%s\", \"schema\": \"%s\", \"count\": %d}",
                  i == 0 ? "" : ",", e.topic.c_str(), e.message_encoding.c_str(), e.schema.c_str(), e.count);
    }
    std::printf(
        "],\n \"metadata\": [{\"name\": \"run\", \"metadata\": {\"robot\": \"ur5e\", \"scene\": \"sample\"}},\n"
        "  {\"name\": \"end\", \"metadata\": {\"result\": \"success\"}}]}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcap_sample_writer: %s\n", e.what());
    return 1;
  }
  return 0;
}
