#include "foresight/rt/mcap.hpp"

#include "mcap_format.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

namespace foresight::rt {

using mcap_format::Crc32;
using mcap_format::Encoder;
using mcap_format::kMagic;
using mcap_format::Opcode;

namespace {

constexpr const char* kLibrary = "foresight " FORESIGHT_VERSION;

// One Message Index entry: a message's log time and its offset in the chunk's records.
struct IndexEntry {
  std::uint64_t log_time_ns;
  std::uint64_t offset;
};

}  // namespace

struct McapWriter::State {
  std::filesystem::path path;
  std::string name;  // the path as given, first in every message
  McapWriterOptions options;
  std::FILE* file = nullptr;
  bool closed = false;
  std::uint64_t position = 0;  // bytes written so far
  std::uint32_t crc = 0;       // CRC-32 of the section being written: the data section, then the summary

  // What the summary repeats: the Schema and Channel records as written, the index records.
  std::vector<std::uint8_t> schema_records;
  std::vector<std::uint8_t> channel_records;
  std::vector<std::uint8_t> chunk_index_records;
  std::vector<std::uint8_t> metadata_index_records;
  std::uint16_t schema_count = 0;
  std::vector<std::uint64_t> channel_message_counts;  // [channel id - 1]

  // Statistics.
  std::uint64_t message_count = 0;
  std::uint64_t message_start_ns = 0;
  std::uint64_t message_end_ns = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;

  // The open chunk: its records, their time span, a Message Index per channel in it.
  std::vector<std::uint8_t> chunk_records;
  std::uint64_t chunk_start_ns = 0;
  std::uint64_t chunk_end_ns = 0;
  std::map<std::uint16_t, std::vector<IndexEntry>> chunk_index;

  [[noreturn]] void Fail(const std::string& what) const { throw McapError(name + ": " + what); }

  // Writes bytes at the end of the file, counted into `position` and `crc`.
  void Emit(std::span<const std::uint8_t> bytes) {
    if (bytes.empty()) return;
    if (std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size()) {
      Fail("write failed at byte " + std::to_string(position) + ": " + std::strerror(errno));
    }
    position += bytes.size();
    crc = Crc32(crc, bytes);
  }

  void FlushFile() {
    if (std::fflush(file) != 0) Fail("flush failed at byte " + std::to_string(position) + ": " + std::strerror(errno));
  }

  State& Usable(const char* call) {
    if (closed) Fail(std::string(call) + " after Close");
    return *this;
  }

  // Writes the open chunk, its Message Index records, keeps its Chunk Index; flushes the FILE.
  void CloseChunk();
};

void McapWriter::State::CloseChunk() {
  if (chunk_records.empty()) {
    FlushFile();
    return;
  }

  // The Chunk record: its fixed fields, then the records (uncompressed) written from the buffer.
  const std::uint64_t chunk_offset = position;
  const std::uint64_t records_bytes = chunk_records.size();
  std::vector<std::uint8_t> fields;
  Encoder e(fields);
  e.U8(static_cast<std::uint8_t>(Opcode::kChunk));
  e.U64(8 + 8 + 8 + 4 + 4 + 8 + records_bytes);
  e.U64(chunk_start_ns);
  e.U64(chunk_end_ns);
  e.U64(records_bytes);  // uncompressed_size
  e.U32(Crc32(0, chunk_records));
  e.String("");  // compression: none
  e.U64(records_bytes);
  Emit(fields);
  Emit(chunk_records);
  const std::uint64_t chunk_length = position - chunk_offset;

  // One Message Index record per channel in the chunk, right after it.
  const std::uint64_t indexes_offset = position;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
  for (const auto& [channel_id, entries] : chunk_index) {
    std::vector<std::uint8_t> record;
    Encoder m(record);
    const std::size_t at = m.BeginRecord(Opcode::kMessageIndex);
    m.U16(channel_id);
    m.U32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const IndexEntry& entry : entries) {
      m.U64(entry.log_time_ns);
      m.U64(entry.offset);
    }
    m.EndRecord(at);
    index_offsets.emplace_back(channel_id, position);
    Emit(record);
  }

  // Its Chunk Index record, for the summary.
  Encoder c(chunk_index_records);
  const std::size_t at = c.BeginRecord(Opcode::kChunkIndex);
  c.U64(chunk_start_ns);
  c.U64(chunk_end_ns);
  c.U64(chunk_offset);
  c.U64(chunk_length);
  c.U32(static_cast<std::uint32_t>(index_offsets.size() * 10));
  for (const auto& [channel_id, offset] : index_offsets) {
    c.U16(channel_id);
    c.U64(offset);
  }
  c.U64(position - indexes_offset);
  c.String("");
  c.U64(records_bytes);  // compressed_size
  c.U64(records_bytes);  // uncompressed_size
  c.EndRecord(at);
  ++chunk_count;

  chunk_records.clear();
  chunk_index.clear();
  FlushFile();
}

McapWriter::McapWriter(const std::filesystem::path& path, McapWriterOptions options)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.name = path.string();
  s.options = std::move(options);
  s.file = std::fopen(path.c_str(), "wb");
  if (s.file == nullptr) s.Fail(std::string("cannot open for writing: ") + std::strerror(errno));

  // Magic and Header, flushed: even a run that crashes at once leaves a file that says what it is.
  std::vector<std::uint8_t> bytes(kMagic.begin(), kMagic.end());
  Encoder e(bytes);
  const std::size_t header = e.BeginRecord(Opcode::kHeader);
  e.String(s.options.profile);
  e.String(kLibrary);
  e.EndRecord(header);
  try {
    s.Emit(bytes);
    s.FlushFile();
  } catch (...) {
    std::fclose(s.file);
    throw;
  }
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "McapWriter: %s\n", e.what());
  }
}

const std::filesystem::path& McapWriter::path() const { return state_->path; }
bool McapWriter::closed() const { return state_->closed; }

std::uint16_t McapWriter::AddSchema(std::string_view name, std::string_view encoding,
                                    std::span<const std::uint8_t> data) {
  State& s = state_->Usable("AddSchema");
  if (s.schema_count == 0xFFFF) s.Fail("AddSchema('" + std::string(name) + "'): 65535 schemas already");
  const std::uint16_t id = static_cast<std::uint16_t>(s.schema_count + 1);

  // The record goes straight into the data section (before any channel that uses it) and is kept
  // for the summary.
  std::vector<std::uint8_t> record;
  Encoder e(record);
  const std::size_t at = e.BeginRecord(Opcode::kSchema);
  e.U16(id);
  e.String(name);
  e.String(encoding);
  e.U32(static_cast<std::uint32_t>(data.size()));
  e.Bytes(data);
  e.EndRecord(at);
  s.Emit(record);
  s.schema_records.insert(s.schema_records.end(), record.begin(), record.end());
  s.schema_count = id;
  return id;
}

std::uint16_t McapWriter::AddChannel(std::string_view topic, std::string_view message_encoding, std::uint16_t schema_id,
                                     const McapMap& metadata) {
  State& s = state_->Usable("AddChannel");
  const std::string call = "AddChannel('" + std::string(topic) + "')";
  if (schema_id > s.schema_count) {
    s.Fail(call + ": unknown schema id " + std::to_string(schema_id) + ", expected 0 (none) or 1.." +
           std::to_string(s.schema_count));
  }
  if (s.channel_message_counts.size() == 0xFFFF) s.Fail(call + ": 65535 channels already");
  const auto id = static_cast<std::uint16_t>(s.channel_message_counts.size() + 1);

  // As a schema: into the data section now, before any message on it, and kept for the summary.
  std::vector<std::uint8_t> record;
  Encoder e(record);
  const std::size_t at = e.BeginRecord(Opcode::kChannel);
  e.U16(id);
  e.U16(schema_id);
  e.String(topic);
  e.String(message_encoding);
  e.Map(metadata);
  e.EndRecord(at);
  s.Emit(record);
  s.channel_records.insert(s.channel_records.end(), record.begin(), record.end());
  s.channel_message_counts.push_back(0);
  return id;
}

void McapWriter::Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  State& s = state_->Usable("Write");
  if (channel_id == 0 || channel_id > s.channel_message_counts.size()) {
    s.Fail("Write: unknown channel id " + std::to_string(channel_id) + ", expected 1.." +
           std::to_string(s.channel_message_counts.size()));
  }

  // A message that would stretch the open chunk over more log time than allowed starts a new one.
  if (!s.chunk_records.empty()) {
    const std::uint64_t start = std::min(s.chunk_start_ns, log_time_ns);
    const std::uint64_t end = std::max(s.chunk_end_ns, log_time_ns);
    if (end - start > s.options.chunk_span_ns) s.CloseChunk();
  }

  // The Message record into the open chunk, indexed by its offset there.
  const std::uint64_t offset = s.chunk_records.size();
  Encoder e(s.chunk_records);
  const std::size_t at = e.BeginRecord(Opcode::kMessage);
  e.U16(channel_id);
  e.U32(sequence);
  e.U64(log_time_ns);
  e.U64(publish_time_ns);
  e.Bytes(data);
  e.EndRecord(at);
  s.chunk_index[channel_id].push_back({log_time_ns, offset});
  s.chunk_start_ns = offset == 0 ? log_time_ns : std::min(s.chunk_start_ns, log_time_ns);
  s.chunk_end_ns = offset == 0 ? log_time_ns : std::max(s.chunk_end_ns, log_time_ns);

  // Statistics.
  s.message_start_ns = s.message_count == 0 ? log_time_ns : std::min(s.message_start_ns, log_time_ns);
  s.message_end_ns = s.message_count == 0 ? log_time_ns : std::max(s.message_end_ns, log_time_ns);
  ++s.message_count;
  ++s.channel_message_counts[channel_id - 1];

  if (s.chunk_records.size() >= s.options.chunk_size_bytes) s.CloseChunk();
}

void McapWriter::WriteMetadata(std::string_view name, const McapMap& metadata) {
  State& s = state_->Usable("WriteMetadata");
  // Metadata records may not sit inside a chunk: into the data section, indexed for the summary.
  std::vector<std::uint8_t> record;
  Encoder e(record);
  const std::size_t at = e.BeginRecord(Opcode::kMetadata);
  e.String(name);
  e.Map(metadata);
  e.EndRecord(at);
  const std::uint64_t offset = s.position;
  s.Emit(record);
  ++s.metadata_count;

  Encoder index(s.metadata_index_records);
  const std::size_t index_at = index.BeginRecord(Opcode::kMetadataIndex);
  index.U64(offset);
  index.U64(record.size());
  index.String(name);
  index.EndRecord(index_at);
}

void McapWriter::Flush() { state_->Usable("Flush").CloseChunk(); }

void McapWriter::Close() {
  State& s = *state_;
  if (s.closed) return;
  s.closed = true;
  // The file is closed however this ends; an error is reported once, not retried.
  struct FileCloser {
    std::FILE*& file;
    ~FileCloser() {
      if (file != nullptr) std::fclose(file);
    }
  } closer{s.file};
  s.CloseChunk();

  // Data End: the CRC of every byte before it, magic and Header included (as @mcap/core writes it).
  std::vector<std::uint8_t> bytes;
  Encoder e(bytes);
  const std::size_t data_end = e.BeginRecord(Opcode::kDataEnd);
  e.U32(s.crc);
  e.EndRecord(data_end);
  s.Emit(bytes);

  // The summary, grouped by opcode; channels before the statistics that count their messages.
  const std::uint64_t summary_start = s.position;
  s.crc = 0;
  std::vector<std::uint8_t> statistics;
  Encoder t(statistics);
  const std::size_t stats_at = t.BeginRecord(Opcode::kStatistics);
  t.U64(s.message_count);
  t.U16(s.schema_count);
  t.U32(static_cast<std::uint32_t>(s.channel_message_counts.size()));
  t.U32(0);  // attachments
  t.U32(s.metadata_count);
  t.U32(s.chunk_count);
  t.U64(s.message_start_ns);
  t.U64(s.message_end_ns);
  t.U32(static_cast<std::uint32_t>(s.channel_message_counts.size() * 10));
  for (std::size_t i = 0; i < s.channel_message_counts.size(); ++i) {
    t.U16(static_cast<std::uint16_t>(i + 1));
    t.U64(s.channel_message_counts[i]);
  }
  t.EndRecord(stats_at);
  const std::pair<Opcode, const std::vector<std::uint8_t>*> groups[] = {
      {Opcode::kSchema, &s.schema_records},
      {Opcode::kChannel, &s.channel_records},
      {Opcode::kStatistics, &statistics},
      {Opcode::kChunkIndex, &s.chunk_index_records},
      {Opcode::kMetadataIndex, &s.metadata_index_records}};
  std::vector<std::uint8_t> offsets;
  Encoder o(offsets);
  for (const auto& [opcode, records] : groups) {
    if (records->empty()) continue;
    const std::size_t at = o.BeginRecord(Opcode::kSummaryOffset);
    o.U8(static_cast<std::uint8_t>(opcode));
    o.U64(s.position);
    o.U64(records->size());
    o.EndRecord(at);
    s.Emit(*records);
  }

  // Summary offsets, the Footer (its CRC covers the summary up to the CRC field), closing magic.
  const std::uint64_t summary_offset_start = s.position;
  s.Emit(offsets);
  std::vector<std::uint8_t> footer;
  Encoder f(footer);
  f.U8(static_cast<std::uint8_t>(Opcode::kFooter));
  f.U64(mcap_format::kFooterContentBytes);
  f.U64(summary_start);
  f.U64(summary_offset_start);
  s.Emit(footer);
  footer.clear();
  f.U32(s.crc);
  f.Bytes(kMagic);
  s.Emit(footer);

  std::FILE* file = std::exchange(s.file, nullptr);
  if (std::fclose(file) != 0) s.Fail("close failed: " + std::string(std::strerror(errno)));
}

}  // namespace foresight::rt
