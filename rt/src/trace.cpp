#include "foresight/rt/trace.hpp"

#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace foresight::rt {

namespace {

std::size_t RingCapacity(std::size_t requested) {
  if (requested == 0 || requested > (std::size_t{1} << 30)) {
    throw std::invalid_argument("TraceRing: capacity is " + std::to_string(requested) + ", expected 1 to 2^30 records");
  }
  return std::bit_ceil(requested);
}

}  // namespace

std::int64_t CurrentThreadId() { return static_cast<std::int64_t>(syscall(SYS_gettid)); }

TraceRing::TraceRing(std::size_t capacity)
    : capacity_(RingCapacity(capacity)), mask_(capacity_ - 1), slots_(std::make_unique<TraceRecord[]>(capacity_)) {}

std::size_t TraceRing::DrainInto(std::vector<TraceRecord>& out) {
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  for (std::uint64_t p = tail; p != head; ++p) out.push_back(slots_[p & mask_]);
  tail_.store(head, std::memory_order_release);
  return static_cast<std::size_t>(head - tail);
}

struct TraceWriter::Thread {
  TraceRing* ring = nullptr;  // null once unregistered
  std::string name;
  std::int64_t tid = 0;
  std::vector<TraceRecord> records;
  std::uint64_t dropped_before = 0;  // the ring's count when it was unregistered
};

namespace {

// Streams JSON text through a buffer into a file; the first failure is kept.
class JsonOut {
 public:
  explicit JsonOut(const std::filesystem::path& path) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
    if (file_ == nullptr) {
      throw std::runtime_error(path.string() + ": cannot open for writing: " + std::strerror(errno));
    }
    buffer_.reserve(kFlushBytes + 1024);
  }
  ~JsonOut() {
    if (file_ != nullptr) std::fclose(file_);
  }
  JsonOut(const JsonOut&) = delete;
  JsonOut& operator=(const JsonOut&) = delete;

  void Raw(std::string_view s) {
    buffer_.append(s);
    if (buffer_.size() >= kFlushBytes) Flush();
  }
  void Int(std::int64_t v) {
    char text[24];
    const auto [end, ec] = std::to_chars(text, text + sizeof(text), v);
    buffer_.append(text, end);
  }
  // Nanoseconds as microseconds, exactly: integer part, then up to three decimals.
  void Micros(std::int64_t ns) {
    if (ns < 0) buffer_.push_back('-');
    const std::uint64_t magnitude = ns < 0 ? 0 - static_cast<std::uint64_t>(ns) : static_cast<std::uint64_t>(ns);
    char text[24];
    const auto [end, ec] = std::to_chars(text, text + sizeof(text), magnitude / 1000);
    buffer_.append(text, end);
    std::uint64_t frac = magnitude % 1000;
    if (frac == 0) return;
    char digits[4] = {static_cast<char>('0' + frac / 100), static_cast<char>('0' + frac / 10 % 10),
                      static_cast<char>('0' + frac % 10), 0};
    std::size_t n = 3;
    while (digits[n - 1] == '0') --n;
    buffer_.push_back('.');
    buffer_.append(digits, n);
  }
  // A JSON string with quotes, control characters and backslashes escaped (bytes >= 0x80 as is).
  void String(const char* s) {
    buffer_.push_back('"');
    for (const char* p = s == nullptr ? "" : s; *p != 0; ++p) {
      const auto c = static_cast<unsigned char>(*p);
      if (c == '"' || c == '\\') {
        buffer_.push_back('\\');
        buffer_.push_back(static_cast<char>(c));
      } else if (c < 0x20) {
        char escaped[8];
        std::snprintf(escaped, sizeof(escaped), "\\u%04x", c);
        buffer_.append(escaped);
      } else {
        buffer_.push_back(static_cast<char>(c));
      }
    }
    buffer_.push_back('"');
  }
  // Flushes and closes; throws naming the file on any write error.
  void Close() {
    Flush();
    const bool failed = failed_ || std::fclose(file_) != 0;
    file_ = nullptr;
    if (failed) throw std::runtime_error(path_.string() + ": write failed");
  }

 private:
  static constexpr std::size_t kFlushBytes = 1 << 20;
  void Flush() {
    if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) failed_ = true;
    buffer_.clear();
  }

  std::filesystem::path path_;
  std::FILE* file_;
  std::string buffer_;
  bool failed_ = false;
};

constexpr std::int64_t kPid = 1;

// The fields every event of a thread starts with.
void EventHead(JsonOut& out, bool& first, const char* name, const char* phase, std::int64_t ts_ns, std::int64_t tid) {
  out.Raw(first ? "\n" : ",\n");
  first = false;
  out.Raw("{\"name\":");
  out.String(name);
  out.Raw(",\"ph\":\"");
  out.Raw(phase);
  out.Raw("\",\"ts\":");
  out.Micros(ts_ns);
  out.Raw(",\"pid\":");
  out.Int(kPid);
  out.Raw(",\"tid\":");
  out.Int(tid);
}

void Args(JsonOut& out, const char* key, std::int64_t value) {
  out.Raw(",\"args\":{\"");
  out.Raw(key);
  out.Raw("\":");
  out.Int(value);
  out.Raw("}");
}

void MetadataEvent(JsonOut& out, bool& first, const char* name, std::int64_t tid, const char* key,
                   const std::string* text, std::int64_t number) {
  out.Raw(first ? "\n" : ",\n");
  first = false;
  out.Raw("{\"name\":\"");
  out.Raw(name);
  out.Raw("\",\"ph\":\"M\",\"pid\":");
  out.Int(kPid);
  out.Raw(",\"tid\":");
  out.Int(tid);
  out.Raw(",\"args\":{\"");
  out.Raw(key);
  out.Raw("\":");
  if (text != nullptr) {
    out.String(text->c_str());
  } else {
    out.Int(number);
  }
  out.Raw("}}");
}

// One thread's events in time order, B/E balanced as WriteChromeJson documents.
void WriteThread(JsonOut& out, bool& first, std::vector<TraceRecord>& records, std::int64_t tid) {
  std::stable_sort(records.begin(), records.end(),
                   [](const TraceRecord& a, const TraceRecord& b) { return a.ts_ns < b.ts_ns; });
  std::int64_t last_ns = records.empty() ? 0 : records.front().ts_ns;
  std::vector<const char*> open;
  for (const TraceRecord& r : records) {
    const std::int64_t dur_ns = std::max<std::int64_t>(r.dur_ns, 0);
    last_ns = std::max(last_ns, r.kind == TraceKind::kComplete ? r.ts_ns + dur_ns : r.ts_ns);
    switch (r.kind) {
      case TraceKind::kBegin:
        open.push_back(r.name);
        EventHead(out, first, r.name, "B", r.ts_ns, tid);
        if (r.arg != 0) Args(out, "arg", r.arg);
        break;
      case TraceKind::kEnd:
        if (open.empty()) continue;
        open.pop_back();
        EventHead(out, first, r.name, "E", r.ts_ns, tid);
        break;
      case TraceKind::kComplete:
        EventHead(out, first, r.name, "X", r.ts_ns, tid);
        out.Raw(",\"dur\":");
        out.Micros(dur_ns);
        if (r.arg != 0) Args(out, "arg", r.arg);
        break;
      case TraceKind::kInstant:
        EventHead(out, first, r.name, "i", r.ts_ns, tid);
        out.Raw(",\"s\":\"t\"");
        if (r.arg != 0) Args(out, "arg", r.arg);
        break;
      case TraceKind::kCounter:
        EventHead(out, first, r.name, "C", r.ts_ns, tid);
        Args(out, "value", r.arg);
        break;
    }
    out.Raw("}");
  }
  // Close what is still open, innermost first, at the thread's last timestamp.
  while (!open.empty()) {
    EventHead(out, first, open.back(), "E", last_ns, tid);
    out.Raw("}");
    open.pop_back();
  }
}

}  // namespace

TraceWriter::TraceWriter() = default;
TraceWriter::~TraceWriter() = default;

void TraceWriter::Register(TraceRing& ring, std::string thread_name, std::int64_t tid) {
  const std::lock_guard lock(mutex_);
  for (const auto& t : threads_) {
    if (t->ring == &ring) {
      throw std::invalid_argument("TraceWriter::Register: the ring of thread '" + t->name +
                                  "' is registered already (as '" + thread_name + "')");
    }
  }
  auto thread = std::make_unique<Thread>();
  thread->ring = &ring;
  thread->name = std::move(thread_name);
  thread->tid = tid;
  threads_.push_back(std::move(thread));
}

void TraceWriter::Unregister(TraceRing& ring) {
  const std::lock_guard lock(mutex_);
  for (const auto& t : threads_) {
    if (t->ring != &ring) continue;
    ring.DrainInto(t->records);
    t->dropped_before = ring.dropped();
    t->ring = nullptr;
    return;
  }
  throw std::invalid_argument("TraceWriter::Unregister: the ring is not registered");
}

std::size_t TraceWriter::Drain() {
  const std::lock_guard lock(mutex_);
  std::size_t moved = 0;
  for (const auto& t : threads_) {
    if (t->ring != nullptr) moved += t->ring->DrainInto(t->records);
  }
  return moved;
}

std::size_t TraceWriter::event_count() const {
  const std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& t : threads_) n += t->records.size();
  return n;
}

std::uint64_t TraceWriter::dropped() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& t : threads_) n += t->ring != nullptr ? t->ring->dropped() : t->dropped_before;
  return n;
}

void TraceWriter::WriteChromeJson(const std::filesystem::path& path) {
  Drain();
  const std::uint64_t dropped_records = dropped();
  const std::lock_guard lock(mutex_);
  JsonOut out(path);
  out.Raw("{\"traceEvents\":[");
  bool first = true;
  // Names first (Perfetto labels the tracks with them), then each thread's events.
  const std::string process = "foresight";
  MetadataEvent(out, first, "process_name", 0, "name", &process, 0);
  for (std::size_t i = 0; i < threads_.size(); ++i) {
    MetadataEvent(out, first, "thread_name", threads_[i]->tid, "name", &threads_[i]->name, 0);
    MetadataEvent(out, first, "thread_sort_index", threads_[i]->tid, "sort_index", nullptr,
                  static_cast<std::int64_t>(i));
  }
  for (const auto& t : threads_) WriteThread(out, first, t->records, t->tid);
  out.Raw("\n],\"displayTimeUnit\":\"ns\",\"otherData\":{\"dropped_records\":");
  out.Int(static_cast<std::int64_t>(dropped_records));
  out.Raw("}}\n");
  out.Close();
}

}  // namespace foresight::rt
