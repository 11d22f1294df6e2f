#include "foresight/rt/mcap.hpp"

#include "mcap_format.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace foresight::rt {

using mcap_format::Crc32;
using mcap_format::Decoder;
using mcap_format::FieldOverrun;
using mcap_format::Hex;
using mcap_format::kMagic;
using mcap_format::kRecordPrefixBytes;
using mcap_format::Opcode;

namespace {

// A record read whole: where it starts, its opcode, its prefix and content bytes.
struct Record {
  std::uint64_t offset = 0;
  std::uint8_t opcode = 0;
  std::array<std::uint8_t, kRecordPrefixBytes> prefix{};
  std::vector<std::uint8_t> content;
};

// A fault inside a record: what is wrong, said after where the record is.
struct RecordFault {
  std::string what;
};

// "chunk at byte 5123", "channel record at byte 40", "record at byte 40 (opcode 0x90)".
std::string Where(std::uint8_t opcode, std::uint64_t offset) {
  if (opcode == static_cast<std::uint8_t>(Opcode::kChunk)) return "chunk at byte " + std::to_string(offset);
  const std::string name = mcap_format::OpcodeName(opcode);
  if (name.empty()) return "record at byte " + std::to_string(offset) + " (opcode " + Hex(opcode, 2) + ")";
  return name + " record at byte " + std::to_string(offset);
}

std::string Overrun(const FieldOverrun& e, std::size_t length) {
  return std::string("field '") + e.field + "' runs past the record's end (length " + std::to_string(length) + ")";
}

std::string HexBytes(std::span<const std::uint8_t> bytes) {
  std::string text;
  for (const std::uint8_t b : bytes) {
    char two[4];
    std::snprintf(two, sizeof two, "%02x", b);
    if (!text.empty()) text += ' ';
    text += two;
  }
  return text;
}

// One pass over the file, front to back.
class SequentialReader {
 public:
  SequentialReader(std::FILE* file, std::string name, std::uint64_t size)
      : file_(file), name_(std::move(name)), size_(size) {}

  McapContents Read() {
    ReadMagic();
    if (ReadDataSection()) ReadSummary();
    return std::move(out_);
  }

 private:
  enum class Next : std::uint8_t { kRecord, kEnd, kDamaged };

  // The first fault found is the one reported (a data section CRC mismatch before a cut summary).
  void Damage(std::uint64_t offset, const std::string& what) {
    if (!out_.damage) out_.damage = McapDamage{offset, name_ + ": " + what};
  }

  void ReadExactly(std::span<std::uint8_t> bytes) {
    if (std::fread(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
      throw McapError(name_ + ": read failed at byte " + std::to_string(offset_) + ": " +
                      (std::ferror(file_) ? std::strerror(errno) : "unexpected end of file"));
    }
    offset_ += bytes.size();
  }

  void ReadMagic() {
    std::array<std::uint8_t, kMagic.size()> magic{};
    const std::string expected = "expected the magic " + HexBytes(kMagic);
    if (size_ < magic.size()) {
      throw McapError(name_ + ": not an MCAP file: " + std::to_string(size_) + " bytes, " + expected);
    }
    ReadExactly(magic);
    if (magic != kMagic) {
      throw McapError(name_ + ": not an MCAP file: starts with " + HexBytes(magic) + ", " + expected);
    }
    crc_ = Crc32(0, magic);
  }

  // The next record, its length checked against what the file has left.
  Next NextRecord(Record& r) {
    r.offset = offset_;
    const std::uint64_t left = size_ - offset_;
    if (left == 0) return Next::kEnd;
    if (left < kRecordPrefixBytes) {
      Damage(r.offset, "truncated record at byte " + std::to_string(r.offset) + " (" + std::to_string(left) +
                           " bytes left, a record starts with 9)");
      return Next::kDamaged;
    }
    ReadExactly(r.prefix);
    r.opcode = r.prefix[0];
    const std::uint64_t length = Decoder(std::span(r.prefix).subspan(1)).U64("length");
    if (length > left - kRecordPrefixBytes) {
      Damage(r.offset, "truncated record at byte " + std::to_string(r.offset) + " (opcode " + Hex(r.opcode, 2) +
                           ", length " + std::to_string(length) + ", " + std::to_string(left - kRecordPrefixBytes) +
                           " bytes left)");
      return Next::kDamaged;
    }
    r.content.resize(length);
    ReadExactly(r.content);
    return Next::kRecord;
  }

  void Count(const Record& r) {
    crc_ = Crc32(crc_, r.prefix);
    crc_ = Crc32(crc_, r.content);
  }

  // Header first, then every record to Data End; true when it was reached and the summary
  // follows. A writer that leaves Data End out ends the data section with the Footer.
  bool ReadDataSection() {
    Record r;
    for (bool first = true;; first = false) {
      const Next next = NextRecord(r);
      if (next == Next::kDamaged) return false;
      if (next == Next::kEnd) {
        Damage(offset_, "ends at byte " + std::to_string(offset_) + " before its data end record");
        return false;
      }
      const auto opcode = static_cast<Opcode>(r.opcode);
      if (first && opcode != Opcode::kHeader) {
        Damage(r.offset, Where(r.opcode, r.offset) + ": expected the header record (opcode 0x01) first");
        return false;
      }
      if (opcode == Opcode::kDataEnd) return CheckDataEnd(r);
      if (opcode == Opcode::kFooter) {
        ReadFooter(r, /*summary_start=*/0);
        return false;
      }
      Count(r);
      try {
        ReadDataRecord(r);
      } catch (const FieldOverrun& e) {
        Damage(r.offset, Where(r.opcode, r.offset) + ": " + Overrun(e, r.content.size()));
        return false;
      } catch (const RecordFault& e) {
        Damage(r.offset, Where(r.opcode, r.offset) + ": " + e.what);
        return false;
      }
    }
  }

  void ReadDataRecord(const Record& r) {
    Decoder d(r.content);
    switch (static_cast<Opcode>(r.opcode)) {
      case Opcode::kHeader:
        if (r.offset != kMagic.size()) throw RecordFault{"a second header, expected one at byte 8"};
        out_.profile = d.String("profile");
        out_.library = d.String("library");
        break;
      case Opcode::kSchema:
      case Opcode::kChannel:
      case Opcode::kMessage:
        ReadChunkable(r.opcode, d);
        break;
      case Opcode::kChunk:
        ReadChunk(d);
        break;
      case Opcode::kMetadata: {
        McapMetadata m;
        m.name = d.String("name");
        m.metadata = d.Map("metadata");
        out_.metadata.push_back(std::move(m));
        break;
      }
      default:  // message indexes, attachments, records this reader does not know: skipped
        break;
    }
  }

  // Schema, Channel and Message records, in the data section or inside a chunk.
  void ReadChunkable(std::uint8_t opcode, Decoder& d) {
    switch (static_cast<Opcode>(opcode)) {
      case Opcode::kSchema: {
        McapSchema s;
        s.id = d.U16("id");
        s.name = d.String("name");
        s.encoding = d.String("encoding");
        const std::span<const std::uint8_t> data = d.Bytes(d.U32("data"), "data");
        s.data.assign(data.begin(), data.end());
        // Id 0 is invalid and ignored; a repeated id is the same schema again.
        if (s.id == 0 || known_schema_[s.id]) return;
        known_schema_[s.id] = true;
        out_.schemas.push_back(std::move(s));
        return;
      }
      case Opcode::kChannel: {
        McapChannel c;
        c.id = d.U16("id");
        c.schema_id = d.U16("schema_id");
        c.topic = d.String("topic");
        c.message_encoding = d.String("message_encoding");
        c.metadata = d.Map("metadata");
        if (c.schema_id != 0 && !known_schema_[c.schema_id]) {
          throw RecordFault{"channel " + std::to_string(c.id) + " ('" + c.topic + "') refers to schema " +
                            std::to_string(c.schema_id) + ", which has no schema record before it"};
        }
        if (known_channel_[c.id]) return;
        known_channel_[c.id] = true;
        out_.channels.push_back(std::move(c));
        return;
      }
      case Opcode::kMessage: {
        McapMessage m;
        m.channel_id = d.U16("channel_id");
        m.sequence = d.U32("sequence");
        m.log_time_ns = d.U64("log_time");
        m.publish_time_ns = d.U64("publish_time");
        const std::span<const std::uint8_t> data = d.Rest();
        if (!known_channel_[m.channel_id]) {
          throw RecordFault{"channel " + std::to_string(m.channel_id) + " has no channel record before it"};
        }
        m.data.assign(data.begin(), data.end());
        out_.messages.push_back(std::move(m));
        return;
      }
      default:  // anything else in a chunk (unknown records above all): skipped
        return;
    }
  }

  // A chunk counts whole or not at all: its CRC first, then its records; on a fault in them,
  // what they added is taken back.
  void ReadChunk(Decoder& d) {
    d.U64("message_start_time");
    d.U64("message_end_time");
    const std::uint64_t uncompressed_size = d.U64("uncompressed_size");
    const std::uint32_t stored_crc = d.U32("uncompressed_crc");
    const std::string compression = d.String("compression");
    const std::span<const std::uint8_t> records = d.Bytes(d.U64("records"), "records");
    if (!compression.empty()) {
      throw RecordFault{"compression '" + compression + "' is not supported, expected '' (uncompressed)"};
    }
    if (uncompressed_size != records.size()) {
      throw RecordFault{"uncompressed_size " + std::to_string(uncompressed_size) + ", expected " +
                        std::to_string(records.size()) + " (the length of its uncompressed records)"};
    }
    if (stored_crc != 0) {
      const std::uint32_t crc = Crc32(0, records);
      if (crc != stored_crc) throw RecordFault{"CRC " + Hex(crc, 8) + ", expected " + Hex(stored_crc, 8)};
    }

    const std::size_t schemas = out_.schemas.size();
    const std::size_t channels = out_.channels.size();
    const std::size_t messages = out_.messages.size();
    try {
      ReadChunkRecords(records);
    } catch (...) {
      for (std::size_t i = schemas; i < out_.schemas.size(); ++i) known_schema_[out_.schemas[i].id] = false;
      for (std::size_t i = channels; i < out_.channels.size(); ++i) known_channel_[out_.channels[i].id] = false;
      out_.schemas.resize(schemas);
      out_.channels.resize(channels);
      out_.messages.resize(messages);
      throw;
    }
  }

  void ReadChunkRecords(std::span<const std::uint8_t> records) {
    std::size_t at = 0;
    while (at < records.size()) {
      const std::string where = "record at offset " + std::to_string(at) + " of its records";
      const std::size_t left = records.size() - at;
      if (left < kRecordPrefixBytes) {
        throw RecordFault{"truncated " + where + " (" + std::to_string(left) + " bytes left, a record starts with 9)"};
      }
      Decoder prefix(records.subspan(at, kRecordPrefixBytes));
      const std::uint8_t opcode = prefix.U8("opcode");
      const std::uint64_t length = prefix.U64("length");
      if (length > left - kRecordPrefixBytes) {
        throw RecordFault{"truncated " + where + " (opcode " + Hex(opcode, 2) + ", length " + std::to_string(length) +
                          ", " + std::to_string(left - kRecordPrefixBytes) + " bytes left)"};
      }
      const std::span<const std::uint8_t> content = records.subspan(at + kRecordPrefixBytes, length);
      try {
        Decoder d(content);
        ReadChunkable(opcode, d);
      } catch (const FieldOverrun& e) {
        throw RecordFault{mcap_format::OpcodeName(opcode) + std::string(" ") + where + ": " + Overrun(e, length)};
      } catch (const RecordFault& e) {
        throw RecordFault{mcap_format::OpcodeName(opcode) + std::string(" ") + where + ": " + e.what};
      }
      at += kRecordPrefixBytes + length;
    }
  }

  // Data End's CRC covers every byte before it, magic and Header included (as @mcap/core writes it).
  bool CheckDataEnd(const Record& r) {
    try {
      const std::uint32_t stored = Decoder(r.content).U32("data_section_crc");
      if (stored != 0 && stored != crc_) {
        Damage(r.offset,
               Where(r.opcode, r.offset) + ": data section CRC " + Hex(crc_, 8) + ", expected " + Hex(stored, 8));
      }
    } catch (const FieldOverrun& e) {
      Damage(r.offset, Where(r.opcode, r.offset) + ": " + Overrun(e, r.content.size()));
      return false;
    }
    return true;
  }

  // Summary records to the Footer, their lengths checked and their bytes counted into its CRC.
  void ReadSummary() {
    const std::uint64_t summary_start = offset_;
    crc_ = 0;
    Record r;
    for (;;) {
      const Next next = NextRecord(r);
      if (next == Next::kDamaged) return;
      if (next == Next::kEnd) {
        Damage(offset_, "ends at byte " + std::to_string(offset_) + " before its footer record");
        return;
      }
      if (static_cast<Opcode>(r.opcode) == Opcode::kFooter) {
        ReadFooter(r, summary_start);
        return;
      }
      Count(r);
    }
  }

  // The Footer (its CRC covers the summary and the Footer up to that field), then the closing
  // magic, which must end the file. `summary_start` 0: no summary was read.
  void ReadFooter(const Record& r, std::uint64_t summary_start) {
    const std::string where = Where(r.opcode, r.offset);
    if (r.content.size() != mcap_format::kFooterContentBytes) {
      Damage(r.offset, where + ": length " + std::to_string(r.content.size()) + ", expected 20");
      return;
    }
    Decoder d(r.content);
    const std::uint64_t stored_start = d.U64("summary_start");
    d.U64("summary_offset_start");
    const std::uint32_t stored_crc = d.U32("summary_crc");
    if (summary_start != 0 && stored_start != 0 && stored_start != summary_start) {
      Damage(r.offset, where + ": summary_start " + std::to_string(stored_start) + ", expected " +
                           std::to_string(summary_start) + " (the byte after the data end record)");
      return;
    }
    const std::uint32_t crc = Crc32(Crc32(crc_, r.prefix), std::span(r.content).first(16));
    if (summary_start != 0 && stored_crc != 0 && stored_crc != crc) {
      Damage(r.offset, where + ": summary CRC " + Hex(crc, 8) + ", expected " + Hex(stored_crc, 8));
      return;
    }

    std::array<std::uint8_t, kMagic.size()> magic{};
    const std::uint64_t left = size_ - offset_;
    if (left != magic.size()) {
      Damage(offset_, "the footer record at byte " + std::to_string(r.offset) + " is followed by " +
                          std::to_string(left) + " bytes, expected the 8-byte closing magic");
      return;
    }
    ReadExactly(magic);
    if (magic != kMagic) {
      Damage(offset_ - magic.size(), "closing magic " + HexBytes(magic) + ", expected " + HexBytes(kMagic));
      return;
    }
    out_.complete = true;
  }

  std::FILE* file_;
  std::string name_;
  std::uint64_t size_;
  std::uint64_t offset_ = 0;  // the next byte to read
  std::uint32_t crc_ = 0;     // CRC-32 of the section being read: the data section, then the summary
  std::vector<bool> known_schema_ = std::vector<bool>(0x10000);
  std::vector<bool> known_channel_ = std::vector<bool>(0x10000);
  McapContents out_;
};

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

// The file opened for reading, and its size; McapError naming it otherwise.
File OpenForReading(const std::filesystem::path& path, std::uint64_t& size) {
  File file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (file == nullptr) throw McapError(path.string() + ": cannot open: " + std::strerror(errno));
  std::error_code error;
  size = std::filesystem::file_size(path, error);
  if (error) throw McapError(path.string() + ": cannot read its size: " + error.message());
  return file;
}

}  // namespace

McapContents ReadMcap(const std::filesystem::path& path) {
  std::uint64_t size = 0;
  const File file = OpenForReading(path, size);
  return SequentialReader(file.get(), path.string(), size).Read();
}

bool IsCompleteMcap(const std::filesystem::path& path) {
  std::uint64_t size = 0;
  const File file = OpenForReading(path, size);

  // Magic, Header prefix ... Footer (opcode 0x02, length 20, 20 bytes), closing magic.
  constexpr std::uint64_t kTail = kRecordPrefixBytes + mcap_format::kFooterContentBytes + kMagic.size();
  if (size < kMagic.size() + kRecordPrefixBytes + kTail) return false;
  std::array<std::uint8_t, kMagic.size()> head{};
  std::array<std::uint8_t, kTail> tail{};
  if (std::fread(head.data(), 1, head.size(), file.get()) != head.size()) return false;
  if (std::fseek(file.get(), static_cast<long>(size - kTail), SEEK_SET) != 0) return false;
  if (std::fread(tail.data(), 1, tail.size(), file.get()) != tail.size()) return false;
  Decoder d(tail);
  const std::uint8_t opcode = d.U8("opcode");
  const std::uint64_t length = d.U64("length");
  return head == kMagic && opcode == static_cast<std::uint8_t>(Opcode::kFooter) &&
         length == mcap_format::kFooterContentBytes &&
         std::equal(kMagic.begin(), kMagic.end(), tail.end() - kMagic.size());
}

}  // namespace foresight::rt
