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

// The segment's layout (docs/camera-bridge.md): a 256-byte header, then two frame slots.
constexpr char kMagic[8] = {'F', 'S', 'C', 'A', 'M', '0', '1', '\0'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kSlots = 2;
constexpr std::uint32_t kHasRgb = 1u << 0;
constexpr std::size_t kSlotHeaderBytes = 64;
constexpr int kMaxSide_px = 8192;

struct Header {
  char magic[8];
  std::uint32_t version, header_bytes, width_px, height_px, slot_count, flags;
  double fx_px, fy_px, cx_px, cy_px, depth_unit_m;
  double X_WC[16];  // row-major
  std::uint64_t slot_bytes;
  std::uint64_t latest;  // the newest complete frame's number (0: none yet); atomic
  std::uint8_t reserved[40];
};
static_assert(sizeof(Header) == 256 && offsetof(Header, latest) == 208);

struct SlotHeader {
  std::uint64_t sequence;  // odd while the slot is written; atomic
  std::uint64_t frame;     // its frame number
  std::int64_t capture_ns;
  std::uint8_t reserved[40];
};
static_assert(sizeof(SlotHeader) == kSlotHeaderBytes);

std::size_t SlotBytes(int width_px, int height_px, bool rgb) {
  const std::size_t pixels = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  const std::size_t bytes = kSlotHeaderBytes + 2 * pixels + (rgb ? 3 * pixels : 0);
  return (bytes + 63) / 64 * 64;
}

std::atomic_ref<std::uint64_t> Atomic(std::uint64_t& v) { return std::atomic_ref<std::uint64_t>(v); }

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

std::int64_t MonotonicNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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

Header& HeaderOf(const ShmMapping& m) { return *reinterpret_cast<Header*>(m.data()); }
SlotHeader& SlotOf(const ShmMapping& m, std::uint64_t frame) {
  const Header& h = HeaderOf(m);
  return *reinterpret_cast<SlotHeader*>(m.data() + h.header_bytes + (frame % kSlots) * h.slot_bytes);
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

ShmCameraWriter::ShmCameraWriter(const std::string& name, const models::CameraModel& camera, bool with_rgb) : name_(name) {
  Message problem;
  if (!CheckCamera(camera, &problem)) throw CameraError(name + ": " + std::string(problem.view()));
  if (camera.width_px > kMaxSide_px || camera.height_px > kMaxSide_px) throw CameraError(name + ": image larger than 8192 px");
  const std::size_t slot = SlotBytes(camera.width_px, camera.height_px, with_rgb);
  const std::size_t bytes = sizeof(Header) + kSlots * slot;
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
  Header& h = HeaderOf(map_);
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.version = kVersion;
  h.header_bytes = sizeof(Header);
  h.width_px = static_cast<std::uint32_t>(camera.width_px);
  h.height_px = static_cast<std::uint32_t>(camera.height_px);
  h.slot_count = kSlots;
  h.flags = with_rgb ? kHasRgb : 0;
  h.fx_px = camera.fx_px, h.fy_px = camera.fy_px, h.cx_px = camera.cx_px, h.cy_px = camera.cy_px;
  h.depth_unit_m = camera.depth_unit_m;
  const Eigen::Matrix4d X = camera.X_WC.matrix();
  for (int k = 0; k < 16; ++k) h.X_WC[k] = X(k / 4, k % 4);
  h.slot_bytes = slot;
  Atomic(h.latest).store(0, std::memory_order_release);
}

ShmCameraWriter::~ShmCameraWriter() { shm_unlink(name_.c_str()); }

void ShmCameraWriter::StartOverwritingNewestForTest() {
  Atomic(SlotOf(map_, frames_).sequence).fetch_add(1, std::memory_order_acq_rel);
}

void ShmCameraWriter::Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns) {
  const Header& h = HeaderOf(map_);
  const int w = static_cast<int>(h.width_px), ht = static_cast<int>(h.height_px);
  if (depth.type() != CV_16UC1 || depth.cols != w || depth.rows != ht || !depth.isContinuous()) {
    throw CameraError(name_ + ": depth must be a continuous CV_16UC1 image of " + std::to_string(w) + "x" + std::to_string(ht));
  }
  const bool has_rgb = (h.flags & kHasRgb) != 0;
  if (has_rgb && (rgb.type() != CV_8UC3 || rgb.cols != w || rgb.rows != ht || !rgb.isContinuous())) {
    throw CameraError(name_ + ": rgb must be a continuous CV_8UC3 image of " + std::to_string(w) + "x" + std::to_string(ht));
  }
  // Seqlock: odd while the pixels change, even (and the frame named newest) when they are whole.
  const std::uint64_t number = frames_ + 1;
  SlotHeader& slot = SlotOf(map_, number);
  auto sequence = Atomic(slot.sequence);
  if ((sequence.load(std::memory_order_relaxed) & 1u) == 0) sequence.fetch_add(1, std::memory_order_acq_rel);
  std::atomic_thread_fence(std::memory_order_release);
  std::byte* pixels = reinterpret_cast<std::byte*>(&slot) + kSlotHeaderBytes;
  const std::size_t depth_bytes = depth.total() * depth.elemSize();
  std::memcpy(pixels, depth.data, depth_bytes);
  if (has_rgb) std::memcpy(pixels + depth_bytes, rgb.data, rgb.total() * rgb.elemSize());
  slot.frame = number;
  slot.capture_ns = capture_ns;
  sequence.fetch_add(1, std::memory_order_release);
  Atomic(HeaderOf(map_).latest).store(number, std::memory_order_release);
  frames_ = number;
}

ShmCameraSource::ShmCameraSource(const std::string& segment) : segment_(segment), name_("shm:" + segment) { Map(); }

void ShmCameraSource::Map() {
  const int fd = shm_open(segment_.c_str(), O_RDONLY, 0);
  if (fd < 0) throw CameraError(Errno(name_ + ": shm_open (is the camera bridge running?)"));
  ShmMapping map = MapDescriptor(fd, false, name_);
  const Header& h = HeaderOf(map);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0) throw CameraError(name_ + ": not a Foresight camera segment (magic)");
  if (h.version != kVersion) {
    throw CameraError(name_ + ": layout version " + std::to_string(h.version) + ", expected " + std::to_string(kVersion));
  }
  if (h.header_bytes != sizeof(Header) || h.slot_count != kSlots) throw CameraError(name_ + ": header size or slot count is not 256 / 2");
  if (h.width_px == 0 || h.height_px == 0 || h.width_px > kMaxSide_px || h.height_px > kMaxSide_px) {
    throw CameraError(name_ + ": image size " + std::to_string(h.width_px) + "x" + std::to_string(h.height_px) + " out of range");
  }
  const bool rgb = (h.flags & kHasRgb) != 0;
  const std::size_t slot = SlotBytes(static_cast<int>(h.width_px), static_cast<int>(h.height_px), rgb);
  if (h.slot_bytes < slot || map.bytes() < sizeof(Header) + kSlots * h.slot_bytes) {
    throw CameraError(name_ + ": the segment is " + std::to_string(map.bytes()) + " bytes, too small for two " +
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
  camera_ = camera;
  with_rgb_ = rgb;
  map_ = std::move(map);
  last_ = 0;
}

bool ShmCameraSource::CopyFrame(std::uint64_t number, CameraFrame* frame) {
  SlotHeader& slot = SlotOf(map_, number);
  auto sequence = Atomic(slot.sequence);
  const std::uint64_t before = sequence.load(std::memory_order_acquire);
  if ((before & 1u) != 0) return false;
  const int w = camera_.width_px, h = camera_.height_px;
  frame->input.depth.create(h, w, CV_16UC1);  // no allocation once the size is known
  const std::byte* pixels = reinterpret_cast<const std::byte*>(&slot) + kSlotHeaderBytes;
  const std::size_t depth_bytes = frame->input.depth.total() * frame->input.depth.elemSize();
  std::memcpy(frame->input.depth.data, pixels, depth_bytes);
  if (with_rgb_) {
    frame->input.rgb.create(h, w, CV_8UC3);
    std::memcpy(frame->input.rgb.data, pixels + depth_bytes, frame->input.rgb.total() * frame->input.rgb.elemSize());
  } else {
    frame->input.rgb.release();
  }
  const std::uint64_t copied_frame = slot.frame;
  const std::int64_t capture_ns = slot.capture_ns;
  std::atomic_thread_fence(std::memory_order_acquire);
  if (sequence.load(std::memory_order_relaxed) != before || copied_frame != number) return false;
  frame->input.camera = camera_;
  frame->capture_ns = capture_ns;
  frame->sequence = number;
  return true;
}

bool ShmCameraSource::Grab(CameraFrame* frame) {
  // The newest frame; one the writer overwrote meanwhile is dropped for the newer one.
  for (int attempt = 0; attempt < 4; ++attempt) {
    const std::uint64_t newest = Atomic(HeaderOf(map_).latest).load(std::memory_order_acquire);
    if (newest == 0 || newest == last_) {
      ReopenIfReplaced();
      return false;
    }
    if (CopyFrame(newest, frame)) {
      if (last_ != 0 && newest > last_ + 1) skipped_ += newest - last_ - 1;
      last_ = newest;
      return true;
    }
    ++torn_;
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
  const bool replaced = fstat(fd, &st) == 0 && static_cast<std::uint64_t>(st.st_ino) != map_.inode();
  close(fd);
  if (replaced) Map();
}

}  // namespace foresight::perception
