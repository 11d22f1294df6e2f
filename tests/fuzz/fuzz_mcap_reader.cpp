// Recorded run logs (rt/mcap.hpp, run_replay.hpp, record_codec.hpp): any bytes as an MCAP file
// are read to their first damage (named by an offset inside the file) or refused with an
// McapError; every message is then decoded as a run-log record, whose malformed JSON is refused
// with std::runtime_error; and ReadRunLog reads the whole log or throws std::runtime_error.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/rt/mcap.hpp"
#include "foresight/rt/record_codec.hpp"
#include "foresight/rt/run_replay.hpp"

#include <nlohmann/json.hpp>

#include <stdexcept>

namespace foresight::fuzz {
namespace {

using nlohmann::json;

// Runs one record decoder; its documented rejection is std::runtime_error.
template <class Decode>
void Try(Decode&& decode) {
  try {
    decode();
  } catch (const std::runtime_error&) {
  }
}

// Each record decoder on the message and on the member a run-log message wraps it in.
void DecodeRecords(const json& j) {
  Try([&] { (void)rt::CanFrameFromJson(j); });
  Try([&] { (void)rt::ObservationFromJson(j); });
  Try([&] { (void)rt::PlanFromJson(j); });
  if (!j.is_object()) return;
  if (j.contains("frame")) Try([&] { (void)rt::CanFrameJson(rt::CanFrameFromJson(j["frame"])); });
  if (j.contains("observation")) Try([&] { (void)rt::ObservationJson(rt::ObservationFromJson(j["observation"])); });
  if (j.contains("plan")) Try([&] { (void)rt::PlanJson(rt::PlanFromJson(j["plan"])); });
}

// What the reader returns stays inside the file it read.
void CheckContents(const rt::McapContents& contents, std::size_t size) {
  if (contents.damage && contents.damage->offset > size) Finding("mcap: damage offset past the end of the file");
  std::size_t bytes = 0;
  for (const rt::McapMessage& m : contents.messages) bytes += m.data.size();
  if (bytes > size) Finding("mcap: more message bytes than the file holds");
}

}  // namespace

int FuzzMcapReader(const std::uint8_t* data, std::size_t size) {
  static MemoryFile file("fuzz.mcap");
  file.Assign(data, size);
  rt::McapContents contents;
  try {
    contents = rt::ReadMcap(file.path());
  } catch (const rt::McapError&) {
    return 0;  // not MCAP: refused with the documented error
  }
  CheckContents(contents, size);
  for (const rt::McapMessage& m : contents.messages) {
    const json j = json::parse(m.data.begin(), m.data.end(), nullptr, /*allow_exceptions=*/false);
    if (!j.is_discarded()) DecodeRecords(j);
  }
  try {
    (void)rt::ReadRunLog(file.path());
  } catch (const std::runtime_error&) {
    // McapError or a malformed message, both documented
  }
  return 0;
}

}  // namespace foresight::fuzz
