// The MCAP byte layout shared by mcap_writer.cpp and mcap_reader.cpp (https://mcap.dev/spec):
// opcodes, little-endian encoding and decoding of the field types, CRC-32 (zlib's).
#pragma once

#include "foresight/rt/mcap.hpp"

#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::rt::mcap_format {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::size_t kRecordPrefixBytes = 9;      // opcode u8, content length u64
inline constexpr std::uint64_t kFooterContentBytes = 20;  // summary_start, summary_offset_start, summary_crc

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// The specification's name of a record ("message index"), or "" for an opcode it does not define.
inline const char* OpcodeName(std::uint8_t opcode) {
  static constexpr const char* kNames[] = {
      "",         "header",         "footer",         "schema",     "channel",          "message",
      "chunk",    "message index",  "chunk index",    "attachment", "attachment index", "statistics",
      "metadata", "metadata index", "summary offset", "data end"};
  return opcode < std::size(kNames) ? kNames[opcode] : "";
}

// "0x06": opcodes and CRCs are written in hex in every message.
inline std::string Hex(std::uint64_t value, int digits) {
  char text[24];
  std::snprintf(text, sizeof text, "0x%0*llx", digits, static_cast<unsigned long long>(value));
  return text;
}

// CRC-32 (ISO-HDLC, as the specification and zlib define it) of `bytes` continued from `crc`
// (0 to start).
inline std::uint32_t Crc32(std::uint32_t crc, std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(crc32_z(crc, bytes.data(), bytes.size()));
}

// Appends little-endian fields to a byte buffer; BeginRecord/EndRecord frame one record.
class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}

  void U8(std::uint8_t v) { out_.push_back(v); }
  void U16(std::uint16_t v) { Little(v, 2); }
  void U32(std::uint32_t v) { Little(v, 4); }
  void U64(std::uint64_t v) { Little(v, 8); }
  void Bytes(std::span<const std::uint8_t> bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }
  // String: u32 byte length, then the bytes.
  void String(std::string_view s) {
    U32(static_cast<std::uint32_t>(s.size()));
    Bytes(McapBytes(s));
  }
  // Map<string, string>: u32 byte length of the entries, then key, value, key, value ...
  void Map(const McapMap& map) {
    const std::size_t length_at = out_.size();
    U32(0);
    for (const auto& [key, value] : map) {
      String(key);
      String(value);
    }
    Patch(length_at, out_.size() - length_at - 4, 4);
  }
  // Opcode and a content length that EndRecord fills in; returns where the record starts.
  std::size_t BeginRecord(Opcode opcode) {
    const std::size_t at = out_.size();
    U8(static_cast<std::uint8_t>(opcode));
    U64(0);
    return at;
  }
  void EndRecord(std::size_t record_at) { Patch(record_at + 1, out_.size() - record_at - kRecordPrefixBytes, 8); }

 private:
  void Little(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void Patch(std::size_t at, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::vector<std::uint8_t>& out_;
};

// A field that runs past the end of its record's content: which one.
struct FieldOverrun {
  const char* field;
};

// Reads little-endian fields from one record's content; a field that does not fit throws
// FieldOverrun naming it. Bytes past the last known field are left alone (records may grow).
class Decoder {
 public:
  explicit Decoder(std::span<const std::uint8_t> content) : content_(content) {}

  std::uint8_t U8(const char* field) { return static_cast<std::uint8_t>(Little(1, field)); }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Little(2, field)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Little(4, field)); }
  std::uint64_t U64(const char* field) { return Little(8, field); }
  std::span<const std::uint8_t> Bytes(std::uint64_t count, const char* field) {
    if (count > remaining()) throw FieldOverrun{field};
    const std::span<const std::uint8_t> bytes = content_.subspan(offset_, count);
    offset_ += count;
    return bytes;
  }
  std::string String(const char* field) {
    const std::span<const std::uint8_t> bytes = Bytes(U32(field), field);
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
  }
  McapMap Map(const char* field) {
    Decoder entries(Bytes(U32(field), field));
    McapMap map;
    while (entries.remaining() > 0) {
      std::string key = entries.String(field);
      map[std::move(key)] = entries.String(field);
    }
    return map;
  }
  std::span<const std::uint8_t> Rest() { return Bytes(remaining(), "data"); }
  std::size_t remaining() const { return content_.size() - offset_; }

 private:
  std::uint64_t Little(int bytes, const char* field) {
    if (static_cast<std::size_t>(bytes) > remaining()) throw FieldOverrun{field};
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= std::uint64_t{content_[offset_ + static_cast<std::size_t>(i)]} << (8 * i);
    offset_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::span<const std::uint8_t> content_;
  std::size_t offset_ = 0;
};

}  // namespace foresight::rt::mcap_format
