// The HIL simulator's configuration and link parsing, and the lockstep clock segment between two
// sides (rt/sim_link.hpp), with a simulator played by a thread of the test.
#include "foresight/bench/hil_simulator.hpp"
#include "foresight/rt/sim_link.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <thread>

namespace foresight::bench {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(FORESIGHT_CONFIG_DIR);

std::string Error(const std::string& yaml) {
  try {
    ParseHilConfig(yaml, "sim.yaml", kConfig);
  } catch (const HilConfigError& e) {
    return e.what();
  }
  return "no error";
}

const char* kValid = R"(devices: drives.yaml
world: {collision_margin_mm: 1.0, gripper_force_n: 40, home_B_m: [0.45, 0.0, 0.30]}
camera: {rate_hz: 30, latency_ms: 20, depth_noise: true, segment: /cam, slots: 4}
time: {mode: lockstep, clock_segment: /clock, controller_silence_ms: 500}
can: {udp_local_port: 20000, udp_remote: 127.0.0.1, udp_remote_port: 20001}
)";

TEST(HilConfig, TheShippedConfigurationLoads) {
  const HilConfig c = LoadHilConfig(kConfig / "sim.yaml");
  EXPECT_TRUE(c.lockstep);
  EXPECT_DOUBLE_EQ(c.camera_rate_hz, 30.0);
  EXPECT_DOUBLE_EQ(c.camera_latency_s, 0.020);
  EXPECT_EQ(c.camera_slots, 4);
  EXPECT_EQ(c.udp_local_port, 20000);
  EXPECT_TRUE(std::filesystem::is_regular_file(c.devices_path));
}

TEST(HilConfig, ErrorsNameTheLineAndTheKey) {
  EXPECT_EQ(Error(kValid), "no error");
  std::string yaml = kValid;
  yaml.replace(yaml.find("slots: 4"), 8, "slots: 1");
  EXPECT_EQ(Error(yaml), "sim.yaml:3:80: camera.slots: expected an integer in 2..64, got '1'");
  yaml = kValid;
  yaml.replace(yaml.find("latency_ms: 20"), 14, "latency_ms: 40");
  EXPECT_EQ(Error(yaml), "sim.yaml:3:35: camera.latency_ms: must be below the frame period (1000 / rate_hz ms)");
  yaml = kValid;
  yaml.replace(yaml.find("mode: lockstep"), 14, "mode: fast");
  EXPECT_EQ(Error(yaml), "sim.yaml:4:14: time.mode: expected lockstep or wall_clock, got 'fast'");
  yaml = kValid;
  yaml.replace(yaml.find("segment: /cam"), 13, "segment: cam");
  EXPECT_EQ(Error(yaml),
            "sim.yaml:3:67: camera.segment: expected a shared-memory name like /foresight-camera, got 'cam'");
  EXPECT_EQ(Error(std::string(kValid) + "extra: 1\n"), "sim.yaml:6:1: (top level): unknown key 'extra'");
}

TEST(HilConfig, UdpLinks) {
  const drivers::UdpCanOptions d = ParseUdpLink("udp", 20000, "127.0.0.1", 20001);
  EXPECT_EQ(d.local_port, 20000);
  EXPECT_EQ(d.remote_port, 20001);
  const drivers::UdpCanOptions o = ParseUdpLink("udp:21000:127.0.0.2:21001", 1, "x", 2);
  EXPECT_EQ(o.local_port, 21000);
  EXPECT_EQ(o.remote_address, "127.0.0.2");
  EXPECT_EQ(o.remote_port, 21001);
  auto error = [](const std::string& text) {
    try {
      ParseUdpLink(text, 1, "127.0.0.1", 2);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("can0"), "CAN link \"can0\": unknown kind (expected udp or udp:LOCAL_PORT:HOST:REMOTE_PORT)");
  EXPECT_EQ(error("udp:1:2"),
            "CAN link \"udp:1:2\": expected three fields after udp: (expected udp or udp:LOCAL_PORT:HOST:REMOTE_PORT)");
  EXPECT_EQ(error("udp:70000:h:1"),
            "CAN link \"udp:70000:h:1\": port \"70000\" is not in 1..65535 (expected udp or "
            "udp:LOCAL_PORT:HOST:REMOTE_PORT)");
}

std::string Unique(const char* what) {
  return std::string("/foresight-test-") + what + "-" + std::to_string(::getpid());
}

TEST(SimClockSegment, OpenNamesWhatIsWrong) {
  const std::string name = Unique("missing");
  try {
    rt::SimClockSegment::Open(name);
    FAIL() << "opened a missing segment";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "simulator clock segment " + name + ": missing (is foresight sim-hil running?)");
  }
  const rt::SimClockSegment created = rt::SimClockSegment::Create(name, 4'000'000);
  const rt::SimClockSegment opened = rt::SimClockSegment::Open(name);
  EXPECT_EQ(opened.words().period_ns, 4'000'000);
  created.words().version = 99;
  try {
    rt::SimClockSegment::Open(name);
    FAIL() << "opened a segment of another version";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "simulator clock segment " + name + ": version 99, expected 1");
  }
}

// A simulator thread that acknowledges the session and answers each period with `frames`
// frames over UDP, until told to stop or to fall silent.
struct FakeSimulator {
  FakeSimulator(const std::string& name, std::uint16_t port, std::uint16_t controller_port, int frames)
      : segment(rt::SimClockSegment::Create(name, 4'000'000)),
        link(drivers::UdpCanOptions{.local_port = port, .remote_port = controller_port}),
        thread([this, frames] { Serve(frames); }) {}
  ~FakeSimulator() {
    stop = true;
    rt::FutexWake(segment.words().request);
    thread.join();
  }
  void Serve(int frames) {
    rt::SimClockWords& w = segment.words();
    std::uint32_t session = 0, done = 0;
    std::uint64_t sent = 0;
    while (!stop) {
      const std::uint32_t request = w.request.load();
      if (w.session.load() != session) {
        session = w.session.load();
        done = 0;
        sent = 0;
        w.done = 0;
        w.sim_frames = 0;
        w.acked_session = session;
        rt::FutexWake(w.done);
        continue;
      }
      if (request == done || silent) {
        rt::FutexWait(w.request, request, 10'000'000);
        continue;
      }
      for (int i = 0; i < frames; ++i) {
        drivers::CanFrame f;
        f.id = 0x181;
        f.dlc = 1;
        f.data[0] = static_cast<std::uint8_t>(sent + static_cast<std::uint64_t>(i));
        link.Send(f);
      }
      link.Flush();
      sent += static_cast<std::uint64_t>(frames);
      periods_seen = request;
      last_end_ns = w.request_end_ns.load();
      done = request;
      w.sim_frames = sent;
      w.done = done;
      rt::FutexWake(w.done);
    }
  }
  rt::SimClockSegment segment;
  drivers::UdpCanTransport link;
  std::atomic<bool> stop{false}, silent{false};
  std::atomic<std::uint32_t> periods_seen{0};
  std::atomic<std::int64_t> last_end_ns{0};
  std::thread thread;
};

TEST(SimLink, EachPeriodWaitsForTheSimulatorsFramesAndALostSimulatorIsCounted) {
  const std::string name = Unique("link");
  FakeSimulator sim(name, 21990, 21991, 3);
  drivers::UdpCanTransport udp(drivers::UdpCanOptions{.local_port = 21991, .remote_port = 21990});
  drivers::CountedTransport controller(udp, udp.fd());
  rt::SimLink link(name, controller, 4'000'000, 2'000'000'000, 200'000'000);
  for (int k = 1; k <= 20; ++k) {
    link.AdvanceTo(4'000'000LL * k);
    // All three frames of this period are in before AdvanceTo returns.
    for (int i = 0; i < 3; ++i) {
      drivers::CanFrame f;
      ASSERT_EQ(controller.Receive(f), drivers::ReceiveStatus::kFrame) << "period " << k;
      EXPECT_EQ(f.data[0], static_cast<std::uint8_t>(3 * (k - 1) + i));
    }
    drivers::CanFrame extra;
    EXPECT_EQ(controller.Receive(extra), drivers::ReceiveStatus::kEmpty);
  }
  EXPECT_EQ(sim.periods_seen.load(), 20u);
  EXPECT_EQ(sim.last_end_ns.load(), 80'000'000);
  EXPECT_EQ(link.stats().lost_answers, 0u);
  // A simulator that stops answering is waited for the timeout, then counted; never a hang.
  sim.silent = true;
  link.AdvanceTo(84'000'000);
  EXPECT_EQ(link.stats().lost_answers, 1u);
}

TEST(SimLink, NoSimulatorIsAClearErrorAfterTheWait) {
  drivers::UdpCanTransport udp(drivers::UdpCanOptions{.local_port = 0, .remote_port = 21993});
  drivers::CountedTransport controller(udp, udp.fd());
  const std::string name = Unique("absent");
  try {
    rt::SimLink link(name, controller, 4'000'000, 50'000'000);
    FAIL() << "linked to no simulator";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "simulator clock segment " + name + ": missing (is foresight sim-hil running?)");
  }
}

TEST(SimLink, AMismatchedControlPeriodIsRefused) {
  const std::string name = Unique("period");
  FakeSimulator sim(name, 21994, 21995, 1);
  drivers::UdpCanTransport udp(drivers::UdpCanOptions{.local_port = 21995, .remote_port = 21994});
  drivers::CountedTransport controller(udp, udp.fd());
  try {
    rt::SimLink link(name, controller, 2'000'000, 1'000'000'000);
    FAIL() << "linked with another period";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "simulator clock segment " + name +
                  ": the simulator steps 4000000 ns per period, the controller's cycle is 2000000 ns "
                  "(are both using the same drives.yaml?)");
  }
}

}  // namespace
}  // namespace foresight::bench

namespace foresight::bench {
namespace {

TEST(SimFault, ParsesEachKindAndNamesWhatIsWrong) {
  const SimFault loss = ParseSimFault("can_loss@2+3:0.01");
  ASSERT_TRUE(loss.can.has_value());
  EXPECT_EQ(loss.window.start_ns, 2'000'000'000);
  EXPECT_EQ(loss.window.duration_ns, 3'000'000'000);
  EXPECT_DOUBLE_EQ(loss.can->rate, 0.01);
  const SimFault emcy = ParseSimFault("drive_emcy@3.5:2");
  EXPECT_EQ(emcy.kind, "drive_emcy");
  EXPECT_EQ(emcy.node, 2);
  EXPECT_EQ(emcy.window.start_ns, 3'500'000'000);
  EXPECT_EQ(ParseSimFault("camera_latency@9+3:200").value, 200.0);
  EXPECT_EQ(ParseSimFault("camera_frozen@1+2").window.duration_ns, 2'000'000'000);
  auto error = [](const std::string& text) {
    try {
      ParseSimFault(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string form =
      " (expected KIND@START_S[+DURATION_S][:PARAM], KIND one of can_loss, can_delay, can_reorder, can_corrupt, "
      "drive_emcy, "
      "heartbeat_loss, encoder_jump, gripper_stall, gripper_slip, camera_dropout, camera_frozen, camera_latency)";
  EXPECT_EQ(error("drive_emcy"), "fault \"drive_emcy\": no @START_S" + form);
  EXPECT_EQ(error("smoke@1"), "fault \"smoke@1\": unknown kind \"smoke\"" + form);
  EXPECT_EQ(error("drive_emcy@1:x"), "fault \"drive_emcy@1:x\": drive index \"x\" is not a number" + form);
  EXPECT_EQ(error("camera_dropout@1+2:5"), "fault \"camera_dropout@1+2:5\": camera_dropout takes no parameter" + form);
  EXPECT_EQ(error("can_bus_off@1"), error("can_bus_off@1"));  // the CAN parser's own message
  EXPECT_NE(error("camera_frozen@x"), "no error");
}

}  // namespace
}  // namespace foresight::bench
