#include "foresight/rt/camera_observer.hpp"

#include <chrono>
#include <cstdio>

namespace foresight::rt {
namespace {

perception::PerceptionConfig ForSource(perception::PerceptionConfig config, const perception::CameraSource& source) {
  config.camera = source.camera();
  return config;
}

}  // namespace

CameraObserver::CameraObserver(perception::CameraSource& source, const CameraObserverConfig& config)
    : source_(source),
      config_(config),
      pipeline_(ForSource(config.perception, source)),
      latest_(Estimate{pipeline_.AllocateObservation(), -1, 0, {}}) {
  thread_ = std::thread([this] { Loop(); });
}

CameraObserver::~CameraObserver() {
  stop_.store(true, std::memory_order_release);
  thread_.join();
}

bool CameraObserver::PerceiveOne(perception::CameraFrame* frame, perception::PerceptionContext* context) {
  Estimate& e = latest_.Back();
  e.source_error.Clear();
  try {
    const std::int64_t wanted = wanted_ns_.load(std::memory_order_acquire);
    if (wanted >= 0) source_.Want(wanted);
    if (!source_.Grab(frame)) return false;
  } catch (const std::exception& error) {
    // A broken source: say so in the next answer, and keep trying (a bridge may come back).
    e.source_error.Set("%s", error.what());
    e.capture_ns = -1;
    errors_.fetch_add(1, std::memory_order_relaxed);
    latest_.Publish();
    return false;
  }
  // Perceive straight into the slot the reader gets next: no copy of the estimate.
  const std::int64_t grabbed_ns = TraceNowNs();
  pipeline_.Perceive(frame->input, perception::TargetRequest::ByColour(), context, &e.observation);
  e.capture_ns = frame->capture_ns;
  e.sequence = frame->sequence;
  // How old the frame was when taken, where its stamp is on a clock this observer reads.
  if (config_.clock != nullptr || capture_on_monotonic_clock_.load(std::memory_order_relaxed)) {
    const std::int64_t age_ns = NowNs() - frame->capture_ns;
    if (age_ns > config_.max_age_ns) old_.fetch_add(1, std::memory_order_relaxed);
    if (age_ns > oldest_ns_.load(std::memory_order_relaxed)) oldest_ns_.store(age_ns, std::memory_order_relaxed);
  }
  if (e.observation.status == perception::FrameStatus::kInvalidInput) invalid_.fetch_add(1, std::memory_order_relaxed);
  frames_.fetch_add(1, std::memory_order_relaxed);
  latest_.Publish();
  if (FrameTap* tap = tap_.load(std::memory_order_acquire)) tap->OnFrame(*frame);
  // From the capture when the frame's stamp is on this machine's monotonic clock, else the grab.
  if (ControllerProfile* p = profile_.load(std::memory_order_acquire)) {
    const std::int64_t published_ns = TraceNowNs();
    const bool from_capture = capture_on_monotonic_clock_.load(std::memory_order_relaxed);
    p->perception.Record(published_ns - (from_capture ? frame->capture_ns : grabbed_ns));
    if (p->perception_ring)
      p->perception_ring->Complete("perceive", grabbed_ns, published_ns - grabbed_ns,
                                   static_cast<std::int64_t>(frame->sequence));
  }
  return true;
}

void CameraObserver::Loop() {
  perception::PerceptionContext context = pipeline_.AllocateContext();
  perception::CameraFrame frame;
  while (!stop_.load(std::memory_order_acquire)) {
    if (!PerceiveOne(&frame, &context)) std::this_thread::sleep_for(std::chrono::nanoseconds(config_.poll_period_ns));
  }
}

Observation CameraObserver::ToObservation(const Estimate& e, bool stale, std::int64_t waited_ns) const {
  Observation o;
  const perception::Observation& p = e.observation;
  o.capture_ns = e.capture_ns;
  if (e.capture_ns >= 0) {
    o.world = p.world;
    // Perception's track ids say which object is which from frame to frame.
    for (int i = 0; i < p.num_objects; ++i) o.object_ids.push_back(p.objects[static_cast<std::size_t>(i)].track_id);
  }
  if (config_.object_margin_m > 0.0) {
    for (models::ObjectModel& object : o.world.scene.objects)
      object = models::WithCollisionMargin(object, config_.object_margin_m);
  }
  const int target = p.world.scene.target;
  o.target_found = e.capture_ns >= 0 && p.target_status == perception::TargetStatus::kFound && target >= 0 &&
                   target < p.world.state.num_objects;
  // Held: the target's colour seen lifted, even where the fingers cut it into pieces (then no
  // single instance is the target, but every piece is high above the table).
  for (int i = 0; e.capture_ns >= 0 && i < p.num_objects; ++i) {
    const bool target_colour =
        p.objects[static_cast<std::size_t>(i)].target_score >= config_.perception.target.min_fraction;
    if (target_colour && p.world.scene.objects[static_cast<std::size_t>(i)].height_m >= config_.held_min_top_m)
      o.target_held = true;
  }
  if (!e.source_error.empty()) {
    o.problem = std::string(e.source_error.view());
  } else if (stale) {
    char line[200];
    std::snprintf(line, sizeof line, "no new frame from %s for %.0f ms", source_.name().c_str(),
                  1e-6 * static_cast<double>(waited_ns));
    o.problem = line;
  } else if (!p.message.empty()) {
    o.problem = std::string(p.message.view());
  }
  return o;
}

std::int64_t CameraObserver::NowNs() const {
  return config_.clock != nullptr ? config_.clock->Now().time_since_epoch().count()
                                  : std::chrono::steady_clock::now().time_since_epoch().count();
}

Observation CameraObserver::Observe(std::int64_t not_before_ns) {
  wanted_ns_.store(not_before_ns, std::memory_order_release);
  const std::int64_t start = NowNs(), deadline = start + config_.max_wait_ns;
  for (;;) {
    latest_.Update();
    const Estimate& e = latest_.Front();
    if (e.capture_ns >= not_before_ns) return ToObservation(e, false, 0);
    const std::int64_t now = NowNs();
    // A broken source is reported at once; silence only when the watchdog runs out.
    if (now >= deadline || !e.source_error.empty()) {
      ++stale_;
      return ToObservation(e, true, now - start);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

CameraObserverStats CameraObserver::stats() const {
  return {frames_.load(std::memory_order_relaxed), invalid_.load(std::memory_order_relaxed),
          errors_.load(std::memory_order_relaxed), stale_,
          old_.load(std::memory_order_relaxed),    oldest_ns_.load(std::memory_order_relaxed)};
}

}  // namespace foresight::rt
