#include "fuzz_support.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <system_error>
#include <vector>

#ifndef FORESIGHT_FUZZ_CONFIG_DIR
#error "FORESIGHT_FUZZ_CONFIG_DIR must name the source tree's config/ folder (tests/fuzz/targets.cmake)"
#endif

namespace foresight::fuzz {
namespace {

// A folder removed with everything in it when the process exits normally.
struct ScratchFolder {
  std::filesystem::path path;
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

std::filesystem::path MakeScratchDir() {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/foresight-fuzz-XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  if (::mkdtemp(name.data()) == nullptr) {
    throw std::system_error(errno, std::generic_category(), "fuzz: cannot create a scratch folder " + pattern);
  }
  return std::filesystem::path(name.data());
}

}  // namespace

const std::filesystem::path& ScratchDir() {
  static const ScratchFolder folder{MakeScratchDir()};
  return folder.path;
}

std::filesystem::path ConfigDir() { return FORESIGHT_FUZZ_CONFIG_DIR; }

std::filesystem::path ScratchConfigDir(std::string_view folder_name,
                                       std::initializer_list<std::string_view> config_files) {
  std::filesystem::path dir = ScratchDir() / folder_name;
  if (std::filesystem::is_directory(dir)) return dir;
  std::filesystem::create_directories(dir);
  for (std::string_view file : config_files) {
    std::filesystem::copy_file(ConfigDir() / file, dir / file, std::filesystem::copy_options::overwrite_existing);
  }
  return dir;
}

MemoryFile::MemoryFile(const char* name) {
  fd_ = ::memfd_create(name, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), std::string("fuzz: memfd_create ") + name);
  path_ = "/proc/self/fd/" + std::to_string(fd_);
}

MemoryFile::~MemoryFile() { ::close(fd_); }

void MemoryFile::Assign(const std::uint8_t* data, std::size_t size) {
  if (::ftruncate(fd_, 0) != 0) Finding("fuzz: ftruncate of the memory file failed");
  std::size_t written = 0;
  while (written < size) {
    const ssize_t n = ::pwrite(fd_, data + written, size - written, static_cast<off_t>(written));
    if (n <= 0) Finding("fuzz: write to the memory file failed");
    written += static_cast<std::size_t>(n);
  }
}

void Finding(std::string_view what) {
  std::fprintf(stderr, "FUZZ FINDING: %.*s\n", static_cast<int>(what.size()), what.data());
  std::abort();
}

}  // namespace foresight::fuzz
