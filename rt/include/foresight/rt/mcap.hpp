// MCAP recording (the log container of ROS 2 and Foxglove, https://mcap.dev/spec): the
// controller's run logs. McapWriter puts messages in uncompressed chunks and writes and flushes
// each chunk whole, so a file cut short by a crash reads back up to its last complete chunk.
// ReadMcap reads the data section front to back without the summary (a cut file has none), checks
// every length, chunk CRC and the data section CRC, and says where and why it stopped.
// Target foresight::mcap: the standard library and zlib's crc32 only. Not for the cycle thread:
// both sides allocate, do file I/O and throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::rt {

// A file that cannot be opened or written, a writer used wrongly, a file that is not MCAP.
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using McapMap = std::map<std::string, std::string>;

// A text (schema source, a JSON message) as the bytes the writer takes.
inline std::span<const std::uint8_t> McapBytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

struct McapSchema {
  std::uint16_t id = 0;  // 1.. (0 means "no schema" and is never a record)
  std::string name;      // e.g. "foresight.RobotState"
  std::string encoding;  // e.g. "jsonschema", "ros2msg", "protobuf"; "" with empty data: none
  std::vector<std::uint8_t> data;
  friend bool operator==(const McapSchema&, const McapSchema&) = default;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // e.g. "json", "cdr", "protobuf"; custom ones start with "x-"
  McapMap metadata;
  friend bool operator==(const McapChannel&, const McapChannel&) = default;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;      // when it was recorded
  std::uint64_t publish_time_ns = 0;  // when it was published (the log time if unknown)
  std::vector<std::uint8_t> data;
  friend bool operator==(const McapMessage&, const McapMessage&) = default;
};

struct McapMetadata {
  std::string name;
  McapMap metadata;
  friend bool operator==(const McapMetadata&, const McapMetadata&) = default;
};

struct McapWriterOptions {
  std::string profile;  // the Header's profile: "" or a well-known one such as "ros2"
  // The open chunk is closed before a message that would make it span more log time than this,
  // and after the message that brings its records to `chunk_size_bytes` or more.
  std::uint64_t chunk_span_ns = 1'000'000'000;
  std::size_t chunk_size_bytes = std::size_t{4} << 20;
};

// Writes one MCAP file: magic and Header at construction; schemas, channels and metadata straight
// into the data section (before any message that needs them); messages into the open chunk; at
// Close the Data End record, the summary (schemas, channels, statistics with per-channel message
// counts, chunk and metadata indexes), the summary offsets, the Footer and the closing magic.
// One thread at a time; every method but the destructor throws McapError naming the file
// (cannot open or write, an unknown id, a call after Close).
class McapWriter {
 public:
  explicit McapWriter(const std::filesystem::path& path, McapWriterOptions options = {});
  // Closes the file if Close was not called; never throws (a failure is one line on stderr).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids count from 1 in the order added.
  std::uint16_t AddSchema(std::string_view name, std::string_view encoding, std::span<const std::uint8_t> data);
  // `schema_id`: one AddSchema returned, or 0 for none.
  std::uint16_t AddChannel(std::string_view topic, std::string_view message_encoding, std::uint16_t schema_id,
                           const McapMap& metadata = {});
  // `channel_id`: one AddChannel returned. Log times need not increase.
  void Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::uint8_t> data);
  void WriteMetadata(std::string_view name, const McapMap& metadata);
  // Closes the open chunk (the Chunk record with its CRC, then its Message Index records) and
  // flushes the FILE. What was flushed survives a crash of the process.
  void Flush();
  // Finishes the file. A second call does nothing; a failed Close is not retried.
  void Close();

  const std::filesystem::path& path() const;
  bool closed() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Where reading stopped and why: "run.mcap: chunk at byte 5123: CRC 0x1234abcd, expected
// 0x89abcdef"; "run.mcap: truncated record at byte 9000 (opcode 0x06, length 4000, 812 bytes
// left)"; "run.mcap: ends at byte 9000 before its data end record".
struct McapDamage {
  std::uint64_t offset = 0;  // the damaged record's first byte (its opcode); a chunk's, for all within it
  std::string message;       // the file as named to ReadMcap first
};

struct McapContents {
  std::string profile;
  std::string library;
  // The data section's, in file order; an id seen again (a later chunk's copy) is not repeated.
  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  std::vector<McapMessage> messages;
  std::vector<McapMetadata> metadata;
  // Empty when the whole file was read and found sound. Otherwise everything before the damaged
  // record is above (a chunk counts whole or not at all); a fault found after the data section
  // (its CRC, a cut or damaged summary) leaves all of it above. The first fault found is reported.
  std::optional<McapDamage> damage;
  bool complete = false;  // the Footer and the closing magic end the file
};

// Reads the data section in order (unknown records skipped, as the specification asks), then
// walks the summary to the Footer. Throws McapError naming the file when it cannot be opened or
// read, or does not start with the MCAP magic; every other fault is `damage`.
McapContents ReadMcap(const std::filesystem::path& path);

// True when the file starts with the magic and ends with a Footer record and the closing magic
// (a closed writer's file; a crashed run's file has neither). Reads only those bytes. Throws
// McapError naming the file when it cannot be opened.
bool IsCompleteMcap(const std::filesystem::path& path);

}  // namespace foresight::rt
