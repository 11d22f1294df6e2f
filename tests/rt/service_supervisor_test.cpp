#include "foresight/rt/service_supervisor.hpp"

#include "test_files.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace foresight::rt {
namespace {

// A stand-in for systemd's notify socket: a bound datagram socket and $NOTIFY_SOCKET naming it.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& watchdog_usec) {
    path_ = (testing::TempDir("notify") / "notify.sock").string();
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.copy(a.sun_path, sizeof a.sun_path - 1);
    EXPECT_EQ(bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    if (watchdog_usec.empty()) {
      unsetenv("WATCHDOG_USEC");
    } else {
      setenv("WATCHDOG_USEC", watchdog_usec.c_str(), 1);
    }
    unsetenv("WATCHDOG_PID");
  }
  ~NotifySocket() {
    close(fd_);
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
  }
  // Every datagram received so far.
  std::vector<std::string> Received() {
    std::vector<std::string> got;
    char buffer[256];
    for (ssize_t n; (n = recv(fd_, buffer, sizeof buffer, 0)) > 0;)
      got.emplace_back(buffer, static_cast<std::size_t>(n));
    return got;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

TEST(ServiceNotifier, WithoutNotifySocketItIsDisabledAndSendsNothing) {
  unsetenv("NOTIFY_SOCKET");
  const ServiceNotifier n;
  EXPECT_FALSE(n.enabled());
  EXPECT_FALSE(n.Send("READY=1"));
}

TEST(ServiceNotifier, ReadsTheWatchdogIntervalAndSendsDatagrams) {
  NotifySocket systemd("2000000");
  const ServiceNotifier n;
  ASSERT_TRUE(n.enabled());
  EXPECT_EQ(n.watchdog_ns(), 2'000'000'000);
  EXPECT_TRUE(n.Send("STATUS=hello"));
  EXPECT_EQ(systemd.Received(), std::vector<std::string>{"STATUS=hello"});
}

TEST(ServiceSupervisor, ReadyOnceTheCycleRunsAndPetsOnlyWhileItProgresses) {
  NotifySocket systemd("1000000");
  const ServiceNotifier n;
  std::int64_t cycles = 0;
  ServiceSupervisor s(n, [&cycles] { return cycles; });
  s.Tick();  // not running yet: nothing
  EXPECT_TRUE(systemd.Received().empty());
  cycles = 10;
  s.Tick();
  EXPECT_TRUE(s.ready());
  EXPECT_EQ(systemd.Received(), std::vector<std::string>{"READY=1\nSTATUS=cycle running"});
  cycles = 20;
  s.Tick();
  EXPECT_EQ(systemd.Received(), std::vector<std::string>{"WATCHDOG=1"});
  s.Tick();  // stuck cycle: the watchdog is not petted, systemd will restart the unit
  s.Tick();
  EXPECT_TRUE(systemd.Received().empty());
  EXPECT_EQ(s.pets(), 1);
}

TEST(ServiceSupervisor, TheThreadTellsReadyAndStopping) {
  NotifySocket systemd("");
  const ServiceNotifier n;
  std::atomic<std::int64_t> cycles{5};
  {
    ServiceSupervisor s(n, [&cycles] { return cycles.load(); });
    s.Start();
    for (int i = 0; i < 200 && !s.ready(); ++i) usleep(10'000);
  }
  const std::vector<std::string> got = systemd.Received();
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got.front(), "READY=1\nSTATUS=cycle running");
  EXPECT_EQ(got.back(), "STOPPING=1");
}

}  // namespace
}  // namespace foresight::rt
