#include "foresight/rt/system_check.hpp"

// <net/if.h> before the kernel headers: glibc and linux/if.h then agree on IFF_*.
#include <net/if.h>

#include <linux/can/netlink.h>
#include <linux/if_arp.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/utsname.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace foresight::rt {
namespace {

// The first line of a file, without its newline; "" when unreadable.
std::string FirstLine(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

std::optional<std::int64_t> NumberIn(const std::filesystem::path& path) {
  const std::string text = FirstLine(path);
  if (text.empty()) return std::nullopt;
  try {
    return std::stoll(text);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Asks SCHED_FIFO at `priority` on a short-lived thread, so the caller's own policy is untouched.
int ProbeFifo(int priority) {
  int err = 0;
  std::thread probe([&] {
    sched_param p{};
    p.sched_priority = priority;
    err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  });
  probe.join();
  return err;
}

// Locks this process's pages once and unlocks them: whether mlockall is granted here at all
// (a container or seccomp profile may refuse it whatever the limits say).
int ProbeMlockall() {
  if (mlockall(MCL_CURRENT) != 0) return errno;
  munlockall();
  return 0;
}

// Effective capability bit `bit` from /proc/self/status's CapEff.
bool HasCapability(int bit) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    const std::uint64_t mask = std::stoull(line.substr(7), nullptr, 16);
    return ((mask >> bit) & 1U) != 0;
  }
  return false;
}

std::pair<std::uint64_t, std::uint64_t> Limit(int resource) {
  rlimit r{};
  if (getrlimit(resource, &r) != 0) return {0, 0};
  auto value = [](rlim_t v) { return v == RLIM_INFINITY ? kUnlimited : static_cast<std::uint64_t>(v); };
  return {value(r.rlim_cur), value(r.rlim_max)};
}

// CONFIG_RT_GROUP_SCHED from /proc/config.gz or /boot/config-<release>; none when neither is readable.
std::optional<bool> RtGroupSched(const std::string& release) {
  std::string text;
  if (gzFile gz = gzopen("/proc/config.gz", "rb"); gz != nullptr) {
    std::array<char, 65536> buffer{};
    for (int n; (n = gzread(gz, buffer.data(), static_cast<unsigned>(buffer.size()))) > 0;)
      text.append(buffer.data(), static_cast<std::size_t>(n));
    gzclose(gz);
  }
  if (text.empty()) {
    std::ifstream in("/boot/config-" + release);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  if (text.empty()) return std::nullopt;
  return text.find("\nCONFIG_RT_GROUP_SCHED=y") != std::string::npos;
}

constexpr std::size_t Align4(std::size_t n) { return (n + 3) & ~std::size_t{3}; }

// Walks the rtattrs in [data, data + length), calling f(type, payload, payload_length).
template <class F>
void ForEachAttribute(const char* data, std::size_t length, F&& f) {
  while (length >= sizeof(rtattr)) {
    rtattr a{};
    std::memcpy(&a, data, sizeof a);
    if (a.rta_len < sizeof(rtattr) || a.rta_len > length) return;
    const std::size_t header = Align4(sizeof(rtattr));
    f(a.rta_type, data + header, a.rta_len - header);
    const std::size_t step = std::min(length, Align4(a.rta_len));
    data += step;
    length -= step;
  }
}

// One RTM_GETLINK reply for interface `index` into `reply`; its length, or 0.
std::size_t AskRtnetlink(unsigned int index, std::array<char, 16384>* reply) {
  const int fd = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return 0;
  struct {
    nlmsghdr header;
    ifinfomsg info;
  } request{};
  request.header.nlmsg_len = sizeof request;
  request.header.nlmsg_type = RTM_GETLINK;
  request.header.nlmsg_flags = NLM_F_REQUEST;
  request.info.ifi_family = AF_UNSPEC;
  request.info.ifi_index = static_cast<int>(index);
  const bool sent = send(fd, &request, sizeof request, 0) == static_cast<ssize_t>(sizeof request);
  const ssize_t n = sent ? recv(fd, reply->data(), reply->size(), 0) : -1;
  close(fd);
  return n > 0 ? static_cast<std::size_t>(n) : 0;
}

// The link kind, state and bit timing of one interface, asked of rtnetlink.
void AskLink(CanInterfaceFacts* can) {
  const unsigned int index = if_nametoindex(can->name.c_str());
  std::array<char, 16384> reply{};
  const std::size_t n = index == 0 ? 0 : AskRtnetlink(index, &reply);
  const std::size_t header_size = Align4(sizeof(nlmsghdr)), info_size = Align4(sizeof(ifinfomsg));
  if (n < header_size + info_size) return;
  nlmsghdr header{};
  ifinfomsg info{};
  std::memcpy(&header, reply.data(), sizeof header);
  std::memcpy(&info, reply.data() + header_size, sizeof info);
  if (header.nlmsg_type != RTM_NEWLINK || header.nlmsg_len > n) return;
  can->up = (info.ifi_flags & IFF_UP) != 0;
  const char* attributes = reply.data() + header_size + info_size;
  ForEachAttribute(attributes, header.nlmsg_len - header_size - info_size,
                   [&](unsigned short type, const char* p, std::size_t len) {
                     if (type != IFLA_LINKINFO) return;
                     ForEachAttribute(p, len, [&](unsigned short t, const char* q, std::size_t l) {
                       if (t == IFLA_INFO_KIND) can->kind.assign(q, strnlen(q, l));
                       if (t != IFLA_INFO_DATA) return;
                       ForEachAttribute(q, l, [&](unsigned short c, const char* r, std::size_t rl) {
                         if (c != IFLA_CAN_BITTIMING || rl < sizeof(can_bittiming)) return;
                         can_bittiming timing{};
                         std::memcpy(&timing, r, sizeof timing);
                         if (timing.bitrate != 0) can->bitrate_bit_s = timing.bitrate;
                       });
                     });
                   });
}

// Every interface whose ARP type is CAN (280), sorted by name.
std::vector<CanInterfaceFacts> CanInterfaces() {
  std::vector<CanInterfaceFacts> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/sys/class/net", ec)) {
    if (NumberIn(entry.path() / "type") != ARPHRD_CAN) continue;
    CanInterfaceFacts can;
    can.name = entry.path().filename().string();
    AskLink(&can);
    found.push_back(can);
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return found;
}

}  // namespace

SystemFacts GatherSystemFacts(int fifo_priority) {
  SystemFacts f;
  f.fifo_probe_errno = fifo_priority > 0 ? ProbeFifo(fifo_priority) : 0;
  std::tie(f.rtprio_soft, f.rtprio_hard) = Limit(RLIMIT_RTPRIO);
  std::tie(f.memlock_soft_bytes, f.memlock_hard_bytes) = Limit(RLIMIT_MEMLOCK);
  f.mlockall_probe_errno = ProbeMlockall();
  f.cap_sys_nice = HasCapability(23);  // CAP_SYS_NICE
  f.cap_ipc_lock = HasCapability(14);  // CAP_IPC_LOCK
  f.rt_runtime_us = NumberIn("/proc/sys/kernel/sched_rt_runtime_us");
  f.rt_period_us = NumberIn("/proc/sys/kernel/sched_rt_period_us");
  utsname u{};
  if (uname(&u) == 0) {
    f.kernel_version = std::string(u.release) + " " + u.version;
    f.rt_group_sched = RtGroupSched(u.release);
  }
  f.kernel_realtime = FirstLine("/sys/kernel/realtime") == "1";
  f.preempt_mode = FirstLine("/sys/kernel/debug/sched/preempt");
  f.online_cpus = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  f.allowed_cpus = AllowedCpus();
  f.isolated_cpus = FirstLine("/sys/devices/system/cpu/isolated");
  f.nohz_full_cpus = FirstLine("/sys/devices/system/cpu/nohz_full");
  f.clocksource = FirstLine("/sys/devices/system/clocksource/clocksource0/current_clocksource");
  f.available_clocksources = FirstLine("/sys/devices/system/clocksource/clocksource0/available_clocksource");
  while (!f.available_clocksources.empty() && f.available_clocksources.back() == ' ')
    f.available_clocksources.pop_back();
  f.can_interfaces = CanInterfaces();
  return f;
}

}  // namespace foresight::rt
