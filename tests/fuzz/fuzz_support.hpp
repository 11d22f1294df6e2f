// Helpers shared by the fuzz bodies: the input as text or as a stream of small fields, a scratch
// folder of the process's own (removed at exit), an in-memory file for readers that take a path,
// and the stop for a broken invariant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>

namespace foresight::fuzz {

// The input bytes as text (no copy).
inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Reads an input front to back in small fields; past the end every read gives zeros, so any
// input is a valid stream.
class ByteStream {
 public:
  ByteStream(const std::uint8_t* data, std::size_t size) : bytes_(data, size) {}

  bool empty() const { return offset_ >= bytes_.size(); }
  std::size_t remaining() const { return empty() ? 0 : bytes_.size() - offset_; }
  std::uint8_t U8() { return empty() ? std::uint8_t{0} : bytes_[offset_++]; }
  std::uint16_t U16() {  // little-endian; two statements fix the order of the reads
    const std::uint8_t low = U8();
    return static_cast<std::uint16_t>(low | (U8() << 8));
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
};

// This process's scratch folder ($TMPDIR or /tmp), created on first use, removed at exit.
const std::filesystem::path& ScratchDir();

// The source tree's config/ folder, compiled in (not the data search path: fuzzing must not
// depend on the environment).
std::filesystem::path ConfigDir();

// A scratch folder holding copies of the given files of config/ (created once per name set).
std::filesystem::path ScratchConfigDir(std::string_view folder_name,
                                       std::initializer_list<std::string_view> config_files);

// One file in memory (memfd) whose contents are replaced per input, for readers that take a path.
class MemoryFile {
 public:
  explicit MemoryFile(const char* name);
  ~MemoryFile();
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  // Replaces the contents; the path then reads exactly these bytes.
  void Assign(const std::uint8_t* data, std::size_t size);
  const std::filesystem::path& path() const { return path_; }

 private:
  int fd_ = -1;
  std::filesystem::path path_;
};

// A broken invariant (a round trip that does not hold, a result out of its documented range):
// prints what and aborts, which libFuzzer and ctest both report as a failure.
[[noreturn]] void Finding(std::string_view what);

}  // namespace foresight::fuzz
