#include "foresight/rt/mcap.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace foresight::rt {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr std::uint64_t kT0 = 1'000'000'000;   // the first message's log time
constexpr std::uint64_t kTickNs = 10'000'000;  // the robot state's period

// A fresh directory under the test's temporary folder.
fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("foresight-mcap-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Bytes Load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void Save(const fs::path& path, const Bytes& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

Bytes Of(std::string_view text) { return {text.begin(), text.end()}; }

std::uint64_t Little(const Bytes& b, std::uint64_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t{b[at + static_cast<std::uint64_t>(i)]} << (8 * i);
  return v;
}

std::string Hex8(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

std::uint32_t Crc(const Bytes& b, std::uint64_t from, std::uint64_t to) {
  return static_cast<std::uint32_t>(crc32_z(0, b.data() + from, to - from));
}

// A data-section record found by walking lengths alone, independent of the reader.
struct RawRecord {
  std::uint64_t offset;
  std::uint8_t opcode;
  std::uint64_t length;
  // A chunk's fields: its records start at offset + 49 (uncompressed, compression "").
  std::uint64_t chunk_start_ns(const Bytes& b) const { return Little(b, offset + 9, 8); }
  std::uint64_t records_at() const { return offset + 9 + 8 + 8 + 8 + 4 + 4 + 8; }
};

std::vector<RawRecord> DataRecords(const Bytes& b) {
  std::vector<RawRecord> records;
  for (std::uint64_t at = 8; at + 9 <= b.size();) {
    records.push_back({at, b[at], Little(b, at + 1, 8)});
    if (b[at] == 0x0F) break;
    at += 9 + records.back().length;
  }
  return records;
}

std::vector<RawRecord> Chunks(const Bytes& b) {
  std::vector<RawRecord> chunks;
  for (const RawRecord& r : DataRecords(b)) {
    if (r.opcode == 0x06) chunks.push_back(r);
  }
  return chunks;
}

// What a run wrote, as the reader should give it back.
struct Written {
  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  std::vector<McapMessage> messages;
  std::vector<McapMetadata> metadata;
};

std::vector<McapMessage> Before(const std::vector<McapMessage>& messages, std::uint64_t log_time_ns) {
  std::vector<McapMessage> before;
  std::copy_if(messages.begin(), messages.end(), std::back_inserter(before),
               [&](const McapMessage& m) { return m.log_time_ns < log_time_ns; });
  return before;
}

// `ticks` of 10 ms: the robot state every tick, a camera frame every 10th, a mission event every
// 100th; metadata at the start and halfway. `after_ticks` runs once that many ticks were written.
template <class AfterTicks>
Written WriteRun(const fs::path& path, int ticks, const McapWriterOptions& options, int after, AfterTicks after_ticks) {
  McapWriter w(path, options);
  Written run;
  auto schema = [&](const std::string& name, const std::string& encoding, const std::string& text) {
    run.schemas.push_back({w.AddSchema(name, encoding, McapBytes(text)), name, encoding, Of(text)});
    return run.schemas.back().id;
  };
  auto channel = [&](const std::string& topic, const std::string& encoding, std::uint16_t schema_id,
                     const McapMap& metadata) {
    run.channels.push_back({w.AddChannel(topic, encoding, schema_id, metadata), schema_id, topic, encoding, metadata});
    return run.channels.back().id;
  };
  auto metadata = [&](const std::string& name, const McapMap& entries) {
    w.WriteMetadata(name, entries);
    run.metadata.push_back({name, entries});
  };
  auto write = [&](std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t t, Bytes data) {
    w.Write(channel_id, sequence, t, t - 1000, data);
    run.messages.push_back({channel_id, sequence, t, t - 1000, std::move(data)});
  };

  const std::uint16_t state_schema = schema("foresight.RobotState", "jsonschema", R"({"type":"object"})");
  const std::uint16_t event_schema = schema("foresight.MissionEvent", "jsonschema", R"({"type":"string"})");
  const std::uint16_t state = channel("/robot/state", "json", state_schema, {{"rate_hz", "100"}});
  const std::uint16_t camera = channel("/camera/color", "x-foresight-png", 0, {});
  const std::uint16_t event = channel("/mission/event", "json", event_schema, {{"source", "mission"}, {"v", "1"}});
  metadata("run", {{"robot", "ur5e"}, {"scene", "dense-dev-07"}});
  for (int k = 0; k < ticks; ++k) {
    if (k == after) after_ticks(w);
    const std::uint64_t t = kT0 + static_cast<std::uint64_t>(k) * kTickNs;
    const auto n = static_cast<std::uint32_t>(k);
    write(state, n, t, Of(R"({"q":[)" + std::to_string(k) + "]}"));
    if (k % 10 == 0) {
      Bytes frame(3000);
      for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<std::uint8_t>(i * 7 + n);
      write(camera, n / 10, t, frame);
    }
    if (k % 100 == 50) write(event, n / 100, t, Of(R"("step )" + std::to_string(k) + R"(")"));
    if (k == ticks / 2) metadata("calibration", {{"push_params", "config/push_params.yaml"}});
  }
  w.Close();
  return run;
}

Written WriteRun(const fs::path& path, int ticks, const McapWriterOptions& options = {}) {
  return WriteRun(path, ticks, options, -1, [](McapWriter&) {});
}

void ExpectRun(const McapContents& c, const Written& run) {
  EXPECT_EQ(c.schemas, run.schemas);
  EXPECT_EQ(c.channels, run.channels);
  EXPECT_EQ(c.metadata, run.metadata);
  ASSERT_EQ(c.messages.size(), run.messages.size());
  EXPECT_TRUE(c.messages == run.messages);
}

TEST(Mcap, RoundTripsSchemasChannelsMetadataAndMessagesAcrossChunks) {
  const fs::path file = TempDir("round-trip") / "run.mcap";
  const Written run = WriteRun(file, 500);  // 5 s of log time
  const McapContents c = ReadMcap(file);
  EXPECT_FALSE(c.damage.has_value()) << c.damage->message;
  EXPECT_TRUE(c.complete);
  EXPECT_TRUE(IsCompleteMcap(file));
  EXPECT_EQ(c.profile, "");
  EXPECT_EQ(c.library.rfind("foresight ", 0), 0u) << c.library;
  ExpectRun(c, run);
  EXPECT_EQ(run.messages.size(), 500u + 50u + 5u);

  // Chunks closed by time: each spans at most 1 s of log time, and 5 s need at least five.
  const Bytes b = Load(file);
  const std::vector<RawRecord> chunks = Chunks(b);
  EXPECT_GE(chunks.size(), 5u);
  for (const RawRecord& chunk : chunks) {
    EXPECT_LE(Little(b, chunk.offset + 17, 8) - chunk.chunk_start_ns(b), 1'000'000'000u) << chunk.offset;
  }
}

TEST(Mcap, AChunkClosesOnceItsRecordsReachTheSizeLimit) {
  const fs::path file = TempDir("size") / "run.mcap";
  McapWriterOptions options;
  options.chunk_size_bytes = 10'000;  // about three camera frames
  const Written run = WriteRun(file, 300, options);
  const Bytes b = Load(file);
  // Closed after the message that reached the limit: under it by less than one camera frame's record.
  for (const RawRecord& chunk : Chunks(b)) EXPECT_LT(Little(b, chunk.offset + 25, 8), 10'000u + 3031u);
  EXPECT_GE(Chunks(b).size(), 9u);
  ExpectRun(ReadMcap(file), run);
}

TEST(Mcap, AFileCutInItsLastChunkReadsBackExactlyItsCompleteChunks) {
  const fs::path dir = TempDir("cut");
  const Written run = WriteRun(dir / "run.mcap", 500);
  const Bytes whole = Load(dir / "run.mcap");
  const RawRecord last = Chunks(whole).back();

  // Cut in the middle of the chunk's records.
  const std::uint64_t cut = last.offset + 9 + last.length / 2;
  Save(dir / "cut.mcap", Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut)));
  const McapContents c = ReadMcap(dir / "cut.mcap");
  ASSERT_TRUE(c.damage.has_value());
  EXPECT_EQ(c.damage->offset, last.offset);
  EXPECT_EQ(c.damage->message, (dir / "cut.mcap").string() + ": truncated record at byte " +
                                   std::to_string(last.offset) + " (opcode 0x06, length " +
                                   std::to_string(last.length) + ", " + std::to_string(cut - last.offset - 9) +
                                   " bytes left)");
  EXPECT_FALSE(c.complete);
  EXPECT_FALSE(IsCompleteMcap(dir / "cut.mcap"));
  EXPECT_EQ(c.schemas, run.schemas);
  EXPECT_EQ(c.channels, run.channels);
  EXPECT_EQ(c.metadata, run.metadata);
  const std::vector<McapMessage> expected = Before(run.messages, last.chunk_start_ns(whole));
  EXPECT_GT(expected.size(), 400u);
  EXPECT_TRUE(c.messages == expected);

  // Cut inside the record's prefix.
  Save(dir / "prefix.mcap", Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(last.offset + 4)));
  const McapContents p = ReadMcap(dir / "prefix.mcap");
  ASSERT_TRUE(p.damage.has_value());
  EXPECT_EQ(p.damage->message, (dir / "prefix.mcap").string() + ": truncated record at byte " +
                                   std::to_string(last.offset) + " (4 bytes left, a record starts with 9)");
  EXPECT_TRUE(p.messages == expected);
}

TEST(Mcap, AFileCutInItsSummaryKeepsAllItsMessages) {
  const fs::path dir = TempDir("cut-summary");
  const Written run = WriteRun(dir / "run.mcap", 300);
  const Bytes whole = Load(dir / "run.mcap");
  const RawRecord data_end = DataRecords(whole).back();
  ASSERT_EQ(data_end.opcode, 0x0F);
  const std::uint64_t summary_start = data_end.offset + 9 + data_end.length;

  // The cut falls inside the summary's first record (the first schema's copy).
  Save(dir / "cut.mcap", Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(summary_start + 20)));
  const McapContents c = ReadMcap(dir / "cut.mcap");
  ASSERT_TRUE(c.damage.has_value());
  EXPECT_EQ(c.damage->offset, summary_start);
  EXPECT_EQ(c.damage->message, (dir / "cut.mcap").string() + ": truncated record at byte " +
                                   std::to_string(summary_start) + " (opcode 0x03, length " +
                                   std::to_string(Little(whole, summary_start + 1, 8)) + ", 11 bytes left)");
  EXPECT_FALSE(c.complete);
  ExpectRun(c, run);
}

TEST(Mcap, WhatWasFlushedReadsBackAsACrashWouldLeaveIt) {
  const fs::path dir = TempDir("crash");
  // The file as it stands after 2.5 s and a Flush, while the writer is still open.
  const Written run = WriteRun(dir / "run.mcap", 600, {}, 250, [&](McapWriter& w) {
    w.Flush();
    fs::copy_file(dir / "run.mcap", dir / "crashed.mcap");
  });
  const std::uint64_t size = fs::file_size(dir / "crashed.mcap");
  const McapContents c = ReadMcap(dir / "crashed.mcap");
  ASSERT_TRUE(c.damage.has_value());
  EXPECT_EQ(c.damage->offset, size);
  EXPECT_EQ(c.damage->message,
            (dir / "crashed.mcap").string() + ": ends at byte " + std::to_string(size) + " before its data end record");
  EXPECT_FALSE(c.complete);
  EXPECT_TRUE(c.messages == Before(run.messages, kT0 + 250 * kTickNs));
  EXPECT_EQ(c.metadata.size(), 1u);
}

TEST(Mcap, AFlippedByteInAChunksMessageIsReportedAtThatChunk) {
  const fs::path file = TempDir("flip") / "run.mcap";
  const Written run = WriteRun(file, 500);
  Bytes b = Load(file);
  const RawRecord chunk = Chunks(b).at(2);

  // One bit of the first message's data (its record: 9 bytes of prefix, 22 of fields).
  const std::uint64_t records = chunk.records_at();
  ASSERT_EQ(b[records], 0x05);
  const std::uint32_t stored = static_cast<std::uint32_t>(Little(b, chunk.offset + 9 + 24, 4));
  b[records + 9 + 22 + 3] ^= 0x10;
  Save(file, b);
  const std::uint32_t crc = Crc(b, records, chunk.offset + 9 + chunk.length);

  const McapContents c = ReadMcap(file);
  ASSERT_TRUE(c.damage.has_value());
  EXPECT_EQ(c.damage->offset, chunk.offset);
  EXPECT_EQ(c.damage->message, file.string() + ": chunk at byte " + std::to_string(chunk.offset) + ": CRC " +
                                   Hex8(crc) + ", expected " + Hex8(stored));
  EXPECT_FALSE(c.complete);
  EXPECT_TRUE(c.messages == Before(run.messages, chunk.chunk_start_ns(b)));
  EXPECT_GT(c.messages.size(), 200u);
}

TEST(Mcap, ADamagedRecordOutsideTheChunksIsCaughtByTheDataSectionCrc) {
  const fs::path file = TempDir("data-crc") / "run.mcap";
  const Written run = WriteRun(file, 300);
  Bytes b = Load(file);
  const std::vector<RawRecord> records = DataRecords(b);
  const auto index = std::find_if(records.begin(), records.end(), [](const RawRecord& r) { return r.opcode == 0x07; });
  ASSERT_NE(index, records.end());
  const RawRecord& data_end = records.back();
  ASSERT_EQ(data_end.opcode, 0x0F);

  // A Message Index the sequential reader skips: only the Data End CRC sees it.
  b[index->offset + 9 + index->length - 1] ^= 0x01;
  Save(file, b);
  const McapContents c = ReadMcap(file);
  ASSERT_TRUE(c.damage.has_value());
  EXPECT_EQ(c.damage->offset, data_end.offset);
  EXPECT_EQ(c.damage->message, file.string() + ": data end record at byte " + std::to_string(data_end.offset) +
                                   ": data section CRC " + Hex8(Crc(b, 0, data_end.offset)) + ", expected " +
                                   Hex8(static_cast<std::uint32_t>(Little(b, data_end.offset + 9, 4))));
  EXPECT_TRUE(c.complete);
  ExpectRun(c, run);
}

TEST(Mcap, AFileWithoutTheMagicIsAnErrorNamingIt) {
  const fs::path dir = TempDir("magic");
  auto error_of = [](const fs::path& path) -> std::string {
    try {
      ReadMcap(path);
    } catch (const McapError& e) {
      return e.what();
    }
    return "(no error)";
  };
  Save(dir / "zip.mcap", {'P', 'K', 3, 4, 20, 0, 0, 0, 8, 0});
  EXPECT_EQ(error_of(dir / "zip.mcap"), (dir / "zip.mcap").string() +
                                            ": not an MCAP file: starts with 50 4b 03 04 14 00 00 00, expected the "
                                            "magic 89 4d 43 41 50 30 0d 0a");
  Save(dir / "short.mcap", {0x89, 'M', 'C'});
  EXPECT_EQ(error_of(dir / "short.mcap"),
            (dir / "short.mcap").string() + ": not an MCAP file: 3 bytes, expected the magic 89 4d 43 41 50 30 0d 0a");
  EXPECT_EQ(error_of(dir / "absent.mcap"), (dir / "absent.mcap").string() + ": cannot open: No such file or directory");
  EXPECT_FALSE(IsCompleteMcap(dir / "zip.mcap"));
}

// Builds MCAP files byte by byte, as another writer might.
struct Builder {
  Bytes out;
  Builder& U8(std::uint8_t v) { return Put(v, 1); }
  Builder& U16(std::uint16_t v) { return Put(v, 2); }
  Builder& U32(std::uint32_t v) { return Put(v, 4); }
  Builder& U64(std::uint64_t v) { return Put(v, 8); }
  Builder& Str(std::string_view s) {
    U32(static_cast<std::uint32_t>(s.size()));
    out.insert(out.end(), s.begin(), s.end());
    return *this;
  }
  Builder& Raw(const Bytes& b) {
    out.insert(out.end(), b.begin(), b.end());
    return *this;
  }
  Builder& Record(std::uint8_t opcode, const Builder& content) {
    return U8(opcode).U64(content.out.size()).Raw(content.out);
  }
  Builder& Magic() { return Raw({0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'}); }
  Builder& Put(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
};

Builder Message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t t, std::string_view data) {
  return Builder().U16(channel).U32(sequence).U64(t).U64(t).Raw(Of(data));
}

Builder Header() { return Builder().Str("").Str("another writer"); }

TEST(Mcap, UnknownRecordsAndUnknownTrailingFieldsAreSkipped) {
  const fs::path file = TempDir("unknown") / "other.mcap";
  // A chunk without a CRC holding an unknown record between its messages.
  const Builder chunk_records = Builder()
                                    .Record(0x05, Message(1, 1, 20, "b"))
                                    .Record(0xA5, Builder().U32(7))
                                    .Record(0x05, Message(1, 2, 30, "c"));
  const Builder chunk = Builder()
                            .U64(20)
                            .U64(30)
                            .U64(chunk_records.out.size())
                            .U32(0)
                            .Str("")
                            .U64(chunk_records.out.size())
                            .Raw(chunk_records.out);
  const Builder b = Builder()
                        .Magic()
                        .Record(0x01, Header())
                        .Record(0x80, Builder().Str("an application's own record"))
                        .Record(0x04, Builder().U16(1).U16(0).Str("/a").Str("json").U32(0).U8(9).U8(9).U8(9))
                        .Record(0x05, Message(1, 0, 10, "a"))
                        .Record(0x06, chunk)
                        .Record(0x40, Builder())  // a future record of the specification
                        .Record(0x0F, Builder().U32(0))
                        .Record(0x02, Builder().U64(0).U64(0).U32(0))
                        .Magic();
  Save(file, b.out);
  const McapContents c = ReadMcap(file);
  EXPECT_FALSE(c.damage.has_value()) << c.damage->message;
  EXPECT_TRUE(c.complete);
  EXPECT_EQ(c.library, "another writer");
  ASSERT_EQ(c.channels.size(), 1u);
  EXPECT_EQ(c.channels[0], (McapChannel{1, 0, "/a", "json", {}}));
  ASSERT_EQ(c.messages.size(), 3u);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(c.messages[i], (McapMessage{1, i, 10 + 10 * i, 10 + 10 * i, {static_cast<std::uint8_t>('a' + i)}}));
  }

  // A writer that leaves Data End out: the Footer ends the data section.
  const fs::path bare = file.parent_path() / "bare.mcap";
  Save(bare, Builder()
                 .Magic()
                 .Record(0x01, Header())
                 .Record(0x04, Builder().U16(1).U16(0).Str("/a").Str("json").U32(0))
                 .Record(0x05, Message(1, 0, 10, "a"))
                 .Record(0x02, Builder().U64(0).U64(0).U32(0))
                 .Magic()
                 .out);
  const McapContents without = ReadMcap(bare);
  EXPECT_FALSE(without.damage.has_value()) << without.damage->message;
  EXPECT_TRUE(without.complete);
  EXPECT_EQ(without.messages.size(), 1u);
}

TEST(Mcap, MalformedRecordsAreNamedByOffsetAndField) {
  const fs::path dir = TempDir("malformed");
  const std::uint64_t after_header = 8 + 9 + Header().out.size();
  auto read = [&](const std::string& name, const Builder& records) {
    Save(dir / name, Builder().Magic().Record(0x01, Header()).Raw(records.out).out);
    return ReadMcap(dir / name);
  };

  const McapContents orphan = read("orphan.mcap", Builder().Record(0x05, Message(3, 0, 10, "a")));
  ASSERT_TRUE(orphan.damage.has_value());
  EXPECT_EQ(orphan.damage->message, (dir / "orphan.mcap").string() + ": message record at byte " +
                                        std::to_string(after_header) + ": channel 3 has no channel record before it");

  // A topic longer than the record holding it.
  const McapContents overrun = read("overrun.mcap", Builder().Record(0x04, Builder().U16(1).U16(0).U32(50).U8('x')));
  ASSERT_TRUE(overrun.damage.has_value());
  EXPECT_EQ(overrun.damage->offset, after_header);
  EXPECT_EQ(overrun.damage->message, (dir / "overrun.mcap").string() + ": channel record at byte " +
                                         std::to_string(after_header) +
                                         ": field 'topic' runs past the record's end (length 9)");

  // Inside a chunk: the chunk's offset, then the record's offset among its records; the chunk's
  // messages before the fault are not returned.
  const Builder records = Builder()
                              .Record(0x04, Builder().U16(1).U16(0).Str("/a").Str("json").U32(0))
                              .Record(0x05, Message(1, 0, 10, "a"))
                              .Record(0x05, Message(2, 0, 10, "a"));
  const Builder chunk =
      Builder().U64(10).U64(10).U64(records.out.size()).U32(0).Str("").U64(records.out.size()).Raw(records.out);
  const McapContents inner = read("inner.mcap", Builder().Record(0x06, chunk));
  ASSERT_TRUE(inner.damage.has_value());
  EXPECT_EQ(inner.damage->message, (dir / "inner.mcap").string() + ": chunk at byte " + std::to_string(after_header) +
                                       ": message record at offset 63 of its records: channel 2 has no channel "
                                       "record before it");
  EXPECT_TRUE(inner.messages.empty());
  EXPECT_TRUE(inner.channels.empty());

  // Compressed chunks are refused by name.
  const Builder zstd = Builder().U64(10).U64(10).U64(0).U32(0).Str("zstd").U64(0);
  const McapContents compressed = read("zstd.mcap", Builder().Record(0x06, zstd));
  ASSERT_TRUE(compressed.damage.has_value());
  EXPECT_EQ(compressed.damage->message, (dir / "zstd.mcap").string() + ": chunk at byte " +
                                            std::to_string(after_header) +
                                            ": compression 'zstd' is not supported, expected '' (uncompressed)");
}

TEST(Mcap, CloseIsIdempotentAndTheWriterRefusesWorkAfterIt) {
  const fs::path file = TempDir("close") / "run.mcap";
  McapWriter w(file);
  const std::uint16_t channel = w.AddChannel("/a", "json", 0);
  w.Write(channel, 0, 10, 10, McapBytes("{}"));
  w.Close();
  const Bytes once = Load(file);
  w.Close();
  EXPECT_TRUE(w.closed());
  EXPECT_EQ(Load(file), once);
  try {
    w.Write(channel, 1, 20, 20, McapBytes("{}"));
    ADD_FAILURE() << "Write after Close did not throw";
  } catch (const McapError& e) {
    EXPECT_EQ(std::string(e.what()), file.string() + ": Write after Close");
  }
  const McapContents c = ReadMcap(file);
  EXPECT_TRUE(c.complete);
  EXPECT_EQ(c.messages.size(), 1u);
}

TEST(Mcap, WriterErrorsNameTheFileAndWhatWasExpected) {
  const fs::path dir = TempDir("writer-errors");
  auto error_of = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const McapError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error_of([&] { McapWriter writer(dir / "absent" / "run.mcap"); }),
            (dir / "absent" / "run.mcap").string() + ": cannot open for writing: No such file or directory");
  McapWriter w(dir / "run.mcap");
  const std::string name = (dir / "run.mcap").string();
  const std::uint16_t schema = w.AddSchema("s", "jsonschema", McapBytes("{}"));
  EXPECT_EQ(error_of([&] { w.AddChannel("/a", "json", 2); }),
            name + ": AddChannel('/a'): unknown schema id 2, expected 0 (none) or 1..1");
  const std::uint16_t channel = w.AddChannel("/a", "json", schema);
  EXPECT_EQ(error_of([&] { w.Write(static_cast<std::uint16_t>(channel + 1), 0, 0, 0, {}); }),
            name + ": Write: unknown channel id 2, expected 1..1");
}

}  // namespace
}  // namespace foresight::rt
