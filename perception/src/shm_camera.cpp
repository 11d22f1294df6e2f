#include "foresight/perception/shm_camera.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <utility>

namespace foresight::perception {
namespace {

// The segment's layout (docs/camera-bridge.md): a 256-byte header, then a ring of frame slots.
constexpr char kMagic[8] = {'F', 'S', 'C', 'A', 'M', '0', '1', '\0'};
constexpr std::uint32_t kVersion = 2;
constexpr std::uint32_t kHasRgb = 1u << 0;
constexpr std::size_t kSlotHeaderBytes = 64;
constexpr int kMaxSide_px = 8192;
constexpr int kReadAttempts = 4;  // a reader lapped this often in one call gives up until the next

struct Header {
  char magic[8];
  std::uint32_t version, header_bytes, width_px, height_px, slot_count, flags;
  double fx_px, fy_px, cx_px, cy_px, depth_unit_m;
  double X_WC[16];  // row-major
  std::uint64_t slot_bytes;
  std::uint64_t latest;  // the newest complete write's number w (0: none yet); atomic
  std::uint8_t reserved[40];
};
static_assert(sizeof(Header) == 256 && offsetof(Header, slot_count) == 24 && offsetof(Header, latest) == 208);

// Write w (from 1) goes to slot w mod slot_count; its sequence is 2w - 1 while it is written and
// 2w when it is whole, so a reader knows both that the slot is whole and which write it holds.
struct SlotHeader {
  std::uint64_t sequence;   // atomic
  std::uint64_t frame;      // its frame number; atomic
  std::int64_t capture_ns;  // atomic
  std::uint8_t reserved[40];
};
static_assert(sizeof(SlotHeader) == kSlotHeaderBytes);

std::size_t SlotBytes(int width_px, int height_px, bool rgb) {
  const std::size_t pixels = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  const std::size_t bytes = kSlotHeaderBytes + 2 * pixels + (rgb ? 3 * pixels : 0);
  return (bytes + 63) / 64 * 64;
}

template <typename T>
std::atomic_ref<T> Atomic(T& v) {
  return std::atomic_ref<T>(v);
}

// The pixels cross with relaxed atomic word accesses on the shared side: together with the
// seqlock's fences this is race-free under the C++ memory model (and under TSan), where the
// usual compromise, a plain memcpy between the fences, is formally a data race. x86-64 and arm64
// compile a relaxed load or store to a plain one, so the cost is a copy that is not vectorised.
void CopyToShared(std::byte* shared, const void* source, std::size_t n) {
  const auto* from = static_cast<const std::byte*>(source);
  std::size_t i = 0;
  for (; i < n && reinterpret_cast<std::uintptr_t>(shared + i) % 8 != 0; ++i) {
    Atomic(shared[i]).store(from[i], std::memory_order_relaxed);
  }
  for (; i + 8 <= n; i += 8) {
    std::uint64_t word;
    std::memcpy(&word, from + i, 8);
    Atomic(*reinterpret_cast<std::uint64_t*>(shared + i)).store(word, std::memory_order_relaxed);
  }
  for (; i < n; ++i) Atomic(shared[i]).store(from[i], std::memory_order_relaxed);
}

void CopyFromShared(void* target, std::byte* shared, std::size_t n) {
  auto* to = static_cast<std::byte*>(target);
  std::size_t i = 0;
  for (; i < n && reinterpret_cast<std::uintptr_t>(shared + i) % 8 != 0; ++i) {
    to[i] = Atomic(shared[i]).load(std::memory_order_relaxed);
  }
  for (; i + 8 <= n; i += 8) {
    const std::uint64_t word = Atomic(*reinterpret_cast<std::uint64_t*>(shared + i)).load(std::memory_order_relaxed);
    std::memcpy(to + i, &word, 8);
  }
  for (; i < n; ++i) to[i] = Atomic(shared[i]).load(std::memory_order_relaxed);
}

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

std::int64_t MonotonicNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string SlotRange() { return std::to_string(kShmMinSlots) + ".." + std::to_string(kShmMaxSlots); }

// Maps the whole of an open descriptor; closes it.
ShmMapping MapDescriptor(int fd, bool writable, const std::string& name) {
  struct stat st {};
  if (fstat(fd, &st) != 0) {
    const std::string e = Errno(name);
    close(fd);
    throw CameraError(e);
  }
  const auto bytes = static_cast<std::size_t>(st.st_size);
  if (bytes < sizeof(Header)) {
    close(fd);
    throw CameraError(name + ": the segment is " + std::to_string(bytes) + " bytes, smaller than its header (256)");
  }
  void* base = mmap(nullptr, bytes, writable ? PROT_READ | PROT_WRITE : PROT_READ, MAP_SHARED, fd, 0);
  const int mmap_errno = errno;
  close(fd);
  errno = mmap_errno;
  if (base == MAP_FAILED) throw CameraError(Errno(name + ": mmap"));
  return ShmMapping(base, bytes, static_cast<std::uint64_t>(st.st_ino));
}

Header& HeaderOf(std::byte* base) { return *reinterpret_cast<Header*>(base); }
SlotHeader& SlotOf(std::byte* base, std::size_t slot_bytes, int slots, std::uint64_t write) {
  return *reinterpret_cast<SlotHeader*>(base + sizeof(Header) +
                                        (write % static_cast<std::uint64_t>(slots)) * slot_bytes);
}
std::byte* PixelsOf(SlotHeader& slot) { return reinterpret_cast<std::byte*>(&slot) + kSlotHeaderBytes; }

// A slot's header read under its seqlock: whole and holding `write`, else false.
bool ReadSlotHeader(SlotHeader& slot, std::uint64_t write, std::uint64_t* frame, std::int64_t* capture_ns) {
  auto sequence = Atomic(slot.sequence);
  const std::uint64_t before = sequence.load(std::memory_order_acquire);
  if (before != 2 * write) return false;
  *frame = Atomic(slot.frame).load(std::memory_order_relaxed);
  *capture_ns = Atomic(slot.capture_ns).load(std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_acquire);
  return sequence.load(std::memory_order_relaxed) == before;
}

}  // namespace

ShmMapping::ShmMapping(ShmMapping&& other) noexcept
    : base_(std::exchange(other.base_, nullptr)), bytes_(std::exchange(other.bytes_, 0)), inode_(other.inode_) {}

ShmMapping& ShmMapping::operator=(ShmMapping&& other) noexcept {
  if (this != &other) {
    if (base_ != nullptr) munmap(base_, bytes_);
    base_ = std::exchange(other.base_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
    inode_ = other.inode_;
  }
  return *this;
}

ShmMapping::~ShmMapping() {
  if (base_ != nullptr) munmap(base_, bytes_);
}

ShmCameraWriter::ShmCameraWriter(const std::string& name, const models::CameraModel& camera, bool with_rgb, int slots)
    : name_(name), slots_(slots) {
  if (slots < kShmMinSlots || slots > kShmMaxSlots) {
    throw CameraError(name + ": slot count " + std::to_string(slots) + " is out of range " + SlotRange());
  }
  Message problem;
  if (!CheckCamera(camera, &problem)) throw CameraError(name + ": " + std::string(problem.view()));
  if (camera.width_px > kMaxSide_px || camera.height_px > kMaxSide_px)
    throw CameraError(name + ": image larger than 8192 px");
  slot_bytes_ = SlotBytes(camera.width_px, camera.height_px, with_rgb);
  const std::size_t bytes = sizeof(Header) + static_cast<std::size_t>(slots) * slot_bytes_;
  // A new segment under the name: a reader of an old one sees it replaced and maps this one.
  shm_unlink(name.c_str());
  const int fd = shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR, 0660);
  if (fd < 0) throw CameraError(Errno(name + ": shm_open"));
  if (ftruncate(fd, static_cast<off_t>(bytes)) != 0) {
    const std::string e = Errno(name + ": ftruncate");
    close(fd);
    shm_unlink(name.c_str());
    throw CameraError(e);
  }
  map_ = MapDescriptor(fd, true, name);
  Header& h = HeaderOf(map_.data());
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.version = kVersion;
  h.header_bytes = sizeof(Header);
  h.width_px = static_cast<std::uint32_t>(camera.width_px);
  h.height_px = static_cast<std::uint32_t>(camera.height_px);
  h.slot_count = static_cast<std::uint32_t>(slots);
  h.flags = with_rgb ? kHasRgb : 0;
  h.fx_px = camera.fx_px, h.fy_px = camera.fy_px, h.cx_px = camera.cx_px, h.cy_px = camera.cy_px;
  h.depth_unit_m = camera.depth_unit_m;
  const Eigen::Matrix4d X = camera.X_WC.matrix();
  for (int k = 0; k < 16; ++k) h.X_WC[k] = X(k / 4, k % 4);
  h.slot_bytes = slot_bytes_;
  Atomic(h.latest).store(0, std::memory_order_release);
}

ShmCameraWriter::~ShmCameraWriter() { shm_unlink(name_.c_str()); }

void ShmCameraWriter::StartOverwritingNewestForTest() {
  Atomic(SlotOf(map_.data(), slot_bytes_, slots_, writes_).sequence).fetch_add(1, std::memory_order_acq_rel);
}

void ShmCameraWriter::Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns) {
  Write(depth, rgb, capture_ns, last_frame_ + 1);
}

void ShmCameraWriter::Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns, std::uint64_t sequence) {
  Header& h = HeaderOf(map_.data());
  const int w = static_cast<int>(h.width_px), ht = static_cast<int>(h.height_px);
  if (depth.type() != CV_16UC1 || depth.cols != w || depth.rows != ht || !depth.isContinuous()) {
    throw CameraError(name_ + ": depth must be a continuous CV_16UC1 image of " + std::to_string(w) + "x" +
                      std::to_string(ht));
  }
  const bool has_rgb = (h.flags & kHasRgb) != 0;
  if (has_rgb && (rgb.type() != CV_8UC3 || rgb.cols != w || rgb.rows != ht || !rgb.isContinuous())) {
    throw CameraError(name_ + ": rgb must be a continuous CV_8UC3 image of " + std::to_string(w) + "x" +
                      std::to_string(ht));
  }
  if (sequence == 0 || sequence < last_frame_) {
    throw CameraError(name_ + ": frame number " + std::to_string(sequence) + " after " + std::to_string(last_frame_) +
                      " (numbers start at 1 and never go back)");
  }
  // Seqlock: odd while the slot changes, even (and the write named newest) when it is whole. The
  // release fence keeps every payload store after the odd count (a reader's acquire fence pairs).
  const std::uint64_t write = writes_ + 1;
  SlotHeader& slot = SlotOf(map_.data(), slot_bytes_, slots_, write);
  auto slot_sequence = Atomic(slot.sequence);
  slot_sequence.store(2 * write - 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  std::byte* pixels = PixelsOf(slot);
  const std::size_t depth_bytes = depth.total() * depth.elemSize();
  CopyToShared(pixels, depth.data, depth_bytes);
  if (has_rgb) CopyToShared(pixels + depth_bytes, rgb.data, rgb.total() * rgb.elemSize());
  Atomic(slot.frame).store(sequence, std::memory_order_relaxed);
  Atomic(slot.capture_ns).store(capture_ns, std::memory_order_relaxed);
  slot_sequence.store(2 * write, std::memory_order_release);
  Atomic(h.latest).store(write, std::memory_order_release);
  writes_ = write;
  last_frame_ = sequence;
}

ShmCameraSource::ShmCameraSource(const std::string& segment) : segment_(segment), name_("shm:" + segment) { Map(); }

void ShmCameraSource::Map() {
  const int fd = shm_open(segment_.c_str(), O_RDONLY, 0);
  if (fd < 0) throw CameraError(Errno(name_ + ": shm_open (is the camera bridge running?)"));
  auto mapped = std::make_unique<Mapped>();
  mapped->map = MapDescriptor(fd, false, name_);
  const ShmMapping& map = mapped->map;
  const Header& h = HeaderOf(map.data());
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
    throw CameraError(name_ + ": not a Foresight camera segment (magic)");
  if (h.version != kVersion) {
    throw CameraError(name_ + ": segment layout version " + std::to_string(h.version) + ", this reader reads version " +
                      std::to_string(kVersion) + " (is the camera bridge from another Foresight release?)");
  }
  if (h.header_bytes != sizeof(Header)) {
    throw CameraError(name_ + ": header size " + std::to_string(h.header_bytes) + ", expected 256");
  }
  if (h.slot_count < static_cast<std::uint32_t>(kShmMinSlots) ||
      h.slot_count > static_cast<std::uint32_t>(kShmMaxSlots)) {
    throw CameraError(name_ + ": slot count " + std::to_string(h.slot_count) + " is out of range " + SlotRange());
  }
  if (h.width_px == 0 || h.height_px == 0 || h.width_px > kMaxSide_px || h.height_px > kMaxSide_px) {
    throw CameraError(name_ + ": image size " + std::to_string(h.width_px) + "x" + std::to_string(h.height_px) +
                      " out of range");
  }
  const bool rgb = (h.flags & kHasRgb) != 0;
  const std::size_t slot = SlotBytes(static_cast<int>(h.width_px), static_cast<int>(h.height_px), rgb);
  if (h.slot_bytes < slot || h.slot_bytes % 64 != 0 || h.slot_bytes > (map.bytes() - sizeof(Header)) / h.slot_count) {
    throw CameraError(name_ + ": the segment is " + std::to_string(map.bytes()) + " bytes with slots of " +
                      std::to_string(h.slot_bytes) + ", too small for " + std::to_string(h.slot_count) + " " +
                      std::to_string(h.width_px) + "x" + std::to_string(h.height_px) + " frames");
  }
  models::CameraModel camera;
  camera.width_px = static_cast<int>(h.width_px);
  camera.height_px = static_cast<int>(h.height_px);
  camera.fx_px = h.fx_px, camera.fy_px = h.fy_px, camera.cx_px = h.cx_px, camera.cy_px = h.cy_px;
  camera.depth_unit_m = h.depth_unit_m;
  Eigen::Matrix4d X;
  for (int k = 0; k < 16; ++k) X(k / 4, k % 4) = h.X_WC[k];
  camera.X_WC.matrix() = X;
  Message problem;
  if (!CheckCamera(camera, &problem)) throw CameraError(name_ + ": " + std::string(problem.view()));
  // The layout is read once: a writer that changed it later could not make the reader stray.
  mapped->slots = h.slot_count;
  mapped->slot_bytes = static_cast<std::size_t>(h.slot_bytes);
  camera_ = camera;
  with_rgb_ = rgb;
  // A replaced segment stays mapped (kept in mapped_), so a Peek on another thread that still
  // reads it reads mapped memory.
  mapped_.push_back(std::move(mapped));
  current_.store(mapped_.back().get(), std::memory_order_release);
  last_write_ = 0;
  last_frame_ = 0;
}

ShmCameraSource::Copy ShmCameraSource::CopyFrame(const Mapped& m, std::uint64_t write, CameraFrame* frame) {
  SlotHeader& slot = SlotOf(m.map.data(), m.slot_bytes, static_cast<int>(m.slots), write);
  std::uint64_t number = 0;
  std::int64_t capture_ns = 0;
  if (!ReadSlotHeader(slot, write, &number, &capture_ns)) return Copy::kTorn;
  if (number <= last_frame_) return Copy::kNotNew;  // a re-sent frame: nothing to copy
  const int w = camera_.width_px, h = camera_.height_px;
  frame->input.depth.create(h, w, CV_16UC1);  // no allocation once the size is known
  std::byte* pixels = PixelsOf(slot);
  const std::size_t depth_bytes = frame->input.depth.total() * frame->input.depth.elemSize();
  CopyFromShared(frame->input.depth.data, pixels, depth_bytes);
  if (with_rgb_) {
    frame->input.rgb.create(h, w, CV_8UC3);
    CopyFromShared(frame->input.rgb.data, pixels + depth_bytes, frame->input.rgb.total() * frame->input.rgb.elemSize());
  } else {
    frame->input.rgb.release();
  }
  // Seqlock check: a payload word from a later write would make the count differ here.
  std::atomic_thread_fence(std::memory_order_acquire);
  if (Atomic(slot.sequence).load(std::memory_order_relaxed) != 2 * write) return Copy::kTorn;
  frame->input.camera = camera_;
  frame->capture_ns = capture_ns;
  frame->sequence = number;
  return Copy::kTaken;
}

bool ShmCameraSource::Grab(CameraFrame* frame) {
  // The newest write; one the writer overwrote meanwhile is dropped for a newer one.
  for (int attempt = 0; attempt < kReadAttempts; ++attempt) {
    const Mapped& m = *current_.load(std::memory_order_relaxed);  // only this thread stores it
    const std::uint64_t newest = Atomic(HeaderOf(m.map.data()).latest).load(std::memory_order_acquire);
    if (newest == 0 || newest == last_write_) {
      ReopenIfReplaced();
      return false;
    }
    const std::uint64_t last_frame = last_frame_;
    switch (CopyFrame(m, newest, frame)) {
      case Copy::kTaken:
        skipped_ += frame->sequence - last_frame - 1;
        last_frame_ = frame->sequence;
        last_write_ = newest;
        return true;
      case Copy::kNotNew:
        last_write_ = newest;
        return false;
      case Copy::kTorn:
        ++torn_;
        break;
    }
  }
  return false;
}

bool ShmCameraSource::Peek(std::int64_t* capture_ns, std::uint64_t* sequence) const {
  const Mapped& m = *current_.load(std::memory_order_acquire);
  for (int attempt = 0; attempt < kReadAttempts; ++attempt) {
    const std::uint64_t newest = Atomic(HeaderOf(m.map.data()).latest).load(std::memory_order_acquire);
    if (newest == 0) return false;
    std::uint64_t number = 0;
    std::int64_t captured_ns = 0;
    SlotHeader& slot = SlotOf(m.map.data(), m.slot_bytes, static_cast<int>(m.slots), newest);
    if (ReadSlotHeader(slot, newest, &number, &captured_ns)) {
      if (capture_ns != nullptr) *capture_ns = captured_ns;
      if (sequence != nullptr) *sequence = number;
      return true;
    }
  }
  return false;
}

void ShmCameraSource::ReopenIfReplaced() {
  // At most once a second: a bridge that restarted made a new segment under the same name.
  const std::int64_t now_ns = MonotonicNowNs();
  if (now_ns - last_reopen_check_ns_ < 1'000'000'000) return;
  last_reopen_check_ns_ = now_ns;
  const int fd = shm_open(segment_.c_str(), O_RDONLY, 0);
  if (fd < 0) return;  // gone: no frames, which the watchdog reports
  struct stat st {};
  const bool replaced = fstat(fd, &st) == 0 &&
                        static_cast<std::uint64_t>(st.st_ino) != current_.load(std::memory_order_relaxed)->map.inode();
  close(fd);
  if (replaced) Map();
}

}  // namespace foresight::perception
