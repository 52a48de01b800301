// retarget_netns_delay_hub: a userspace Ethernet switch that delays every frame, for kernels
// without sch_netem (this machine's and CI's). Test tool of netns.multihost (issue 11).
//
// It opens one AF_PACKET socket per port (interfaces of the namespace it runs in, each the
// bridge-side end of a host's veth, taken off the kernel bridge first) and forwards every frame
// received on one port to the others: to the port its destination MAC was last seen on, or to
// all others for broadcast, multicast and unknown destinations (a learning switch). Each frame
// is held for delay +- jitter, drawn once per frame from a uniform distribution, and sent when
// due, so frames whose draws differ by more than their spacing are reordered (as netem's
// `delay D J` without a rate reorders). A frame thus crosses one delay per link between two
// hosts, like netem on each host's egress. Optional uniform loss (--loss-percent) per frame.
//
// Checksums and GSO: the sockets use PACKET_VNET_HDR, so a frame whose checksum the sender left
// to "hardware" (veth offloads it: CHECKSUM_PARTIAL) is sent on with the same virtio-net header
// and the kernel completes it, and a GSO frame is sent on as one and segmented if needed;
// without that, every UDP datagram would arrive with a bad checksum.
//
// Limits: one thread; frames wait in a heap bounded by --max-queue (beyond it they are dropped
// and counted); timing is as good as this process is scheduled (on a loaded machine a frame can
// leave late, never early: see the "late" figure printed on exit); no rate limit, no
// duplication or corruption; IPv4 and IPv6 alike (it does not look past the Ethernet header).
//
// Usage: retarget_netns_delay_hub --port IF [--port IF ...] [--delay-ms 20] [--jitter-ms 5]
//          [--loss-percent 0] [--seed N] [--duration S] [--max-queue 100000] [--realtime PRIORITY]
// Prints "delay_hub: ready" once every socket is bound, and its counters on exit (SIGTERM,
// SIGINT or --duration).
#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// struct virtio_net_hdr of <linux/virtio_net.h> (that header does not compile as C++): what
// PACKET_VNET_HDR puts before each frame received and expects before each frame sent.
struct VnetHeader {
  std::uint8_t flags;
  std::uint8_t gso_type;
  std::uint16_t hdr_len, gso_size, csum_start, csum_offset;
};
static_assert(sizeof(VnetHeader) == 10, "virtio_net_hdr is 10 bytes");

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct Port {
  std::string name;
  int ifindex = 0;
  int fd = -1;
};

struct Frame {
  Clock::time_point due;
  std::uint64_t sequence = 0;  // arrival order, for the reorder count and as a tie-break
  int in_port = 0;
  int out_port = -1;           // -1: every port but in_port
  std::vector<std::uint8_t> bytes;  // VnetHeader + Ethernet frame
};
struct Later {
  bool operator()(const Frame& a, const Frame& b) const {
    return a.due != b.due ? a.due > b.due : a.sequence > b.sequence;
  }
};

struct Counters {
  std::uint64_t received = 0, sent = 0, lost = 0, overflow = 0, send_errors = 0, reordered = 0;
  std::uint64_t late_over_1ms = 0;
  double max_late_ms = 0.0;
  std::size_t max_queue = 0;
};

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "delay_hub: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(1);
}

[[noreturn]] void Usage(const char* problem) {
  std::fprintf(stderr,
               "delay_hub: %s\nusage: retarget_netns_delay_hub --port IF [--port IF ...] [--delay-ms 20] "
               "[--jitter-ms 5] [--loss-percent 0] [--seed N] [--duration S] [--max-queue 100000] [--realtime PRIORITY]\n",
               problem);
  std::exit(2);
}

double Number(const char* flag, const char* text, double low, double high) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(value >= low && value <= high)) {
    Usage((std::string(flag) + ": expected a number in [" + std::to_string(low) + ", " + std::to_string(high) +
           "], got '" + text + "'").c_str());
  }
  return value;
}

Port OpenPort(const std::string& name) {
  Port port;
  port.name = name;
  port.ifindex = static_cast<int>(if_nametoindex(name.c_str()));
  if (port.ifindex == 0) Die("no interface " + name);
  port.fd = socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, htons(ETH_P_ALL));
  if (port.fd < 0) Die("socket(AF_PACKET) for " + name + " (needs CAP_NET_RAW)");
  const int one = 1;
  if (setsockopt(port.fd, SOL_PACKET, PACKET_VNET_HDR, &one, sizeof one) != 0) Die("PACKET_VNET_HDR on " + name);
  // Our own transmissions on this port are not input (Linux >= 4.20; checked below as well).
  setsockopt(port.fd, SOL_PACKET, PACKET_IGNORE_OUTGOING, &one, sizeof one);
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(ETH_P_ALL);
  address.sll_ifindex = port.ifindex;
  if (bind(port.fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) Die("bind to " + name);
  packet_mreq promiscuous{};
  promiscuous.mr_ifindex = port.ifindex;
  promiscuous.mr_type = PACKET_MR_PROMISC;
  if (setsockopt(port.fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promiscuous, sizeof promiscuous) != 0) {
    Die("promiscuous mode on " + name);
  }
  if (setsockopt(port.fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) Die("SO_TIMESTAMPNS on " + name);
  const int buffer = 4 << 20;
  setsockopt(port.fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  setsockopt(port.fd, SOL_SOCKET, SO_SNDBUF, &buffer, sizeof buffer);
  return port;
}

using Mac = std::array<std::uint8_t, 6>;

std::int64_t WallNowNs() {
  timespec now;
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> names;
  double delay_ms = 20.0, jitter_ms = 5.0, loss_percent = 0.0, duration_s = 0.0;
  unsigned long long seed = static_cast<unsigned long long>(Clock::now().time_since_epoch().count());
  std::size_t max_queue = 100000;
  int realtime_priority = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") Usage("a delaying Ethernet switch between AF_PACKET ports");
    if (i + 1 >= argc) Usage((flag + " needs a value").c_str());
    const char* value = argv[++i];
    if (flag == "--port") names.emplace_back(value);
    else if (flag == "--delay-ms") delay_ms = Number("--delay-ms", value, 0.0, 10000.0);
    else if (flag == "--jitter-ms") jitter_ms = Number("--jitter-ms", value, 0.0, 10000.0);
    else if (flag == "--loss-percent") loss_percent = Number("--loss-percent", value, 0.0, 100.0);
    else if (flag == "--duration") duration_s = Number("--duration", value, 0.0, 86400.0);
    else if (flag == "--seed") seed = static_cast<unsigned long long>(Number("--seed", value, 0.0, 1e18));
    else if (flag == "--realtime") realtime_priority = static_cast<int>(Number("--realtime", value, 0.0, 99.0));
    else if (flag == "--max-queue") max_queue = static_cast<std::size_t>(Number("--max-queue", value, 1.0, 1e7));
    else Usage(("unknown option " + flag).c_str());
  }
  if (names.size() < 2) Usage("give at least two --port interfaces");
  if (jitter_ms > delay_ms) Usage("--jitter-ms must not exceed --delay-ms (a frame cannot leave before it came)");

  struct sigaction action{};
  action.sa_handler = OnSignal;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);

  // On a loaded machine a normal process is often scheduled milliseconds late; SCHED_FIFO makes
  // the delays close to what was drawn, as netem's (kernel timers) are. The loop sleeps in
  // ppoll between frames, so it takes little CPU. Best effort: without the privilege, runs as is.
  bool realtime = false;
  if (realtime_priority > 0) {
    sched_param parameter{};
    parameter.sched_priority = realtime_priority;
    realtime = sched_setscheduler(0, SCHED_FIFO, &parameter) == 0;
    if (!realtime) std::fprintf(stderr, "delay_hub: warning: no SCHED_FIFO (%s): delays may run late\n", std::strerror(errno));
  }

  std::vector<Port> ports;
  for (const std::string& name : names) ports.push_back(OpenPort(name));
  std::vector<pollfd> polls;
  for (const Port& p : ports) polls.push_back({p.fd, POLLIN, 0});

  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> delay_us(1000.0 * (delay_ms - jitter_ms), 1000.0 * (delay_ms + jitter_ms));
  std::uniform_real_distribution<double> percent(0.0, 100.0);
  std::priority_queue<Frame, std::vector<Frame>, Later> queue;
  std::map<Mac, int> where;  // source MAC -> port last seen on
  Counters counters;
  std::uint64_t next_sequence = 0, highest_sent = 0;
  bool sent_any = false;
  const Clock::time_point start = Clock::now();
  const Clock::time_point stop_at =
      duration_s > 0.0 ? start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(duration_s))
                       : Clock::time_point::max();

  std::printf("delay_hub: ready: %zu ports, delay %g ms +- %g ms (uniform), loss %g %%, seed %llu%s\n", ports.size(),
              delay_ms, jitter_ms, loss_percent, seed, realtime ? ", SCHED_FIFO" : "");
  std::fflush(stdout);

  std::vector<std::uint8_t> buffer(sizeof(VnetHeader) + 65536 + 64);
  while (!g_stop) {
    const Clock::time_point now = Clock::now();
    if (now >= stop_at) break;
    // Send what is due.
    while (!queue.empty() && queue.top().due <= Clock::now()) {
      const Frame& frame = queue.top();
      const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - frame.due).count();
      counters.max_late_ms = std::max(counters.max_late_ms, late_ms);
      if (late_ms > 1.0) ++counters.late_over_1ms;
      if (sent_any && frame.sequence < highest_sent) ++counters.reordered;
      highest_sent = std::max(highest_sent, frame.sequence);
      sent_any = true;
      for (int p = 0; p < static_cast<int>(ports.size()); ++p) {
        if (p == frame.in_port || (frame.out_port >= 0 && p != frame.out_port)) continue;
        sockaddr_ll to{};
        to.sll_family = AF_PACKET;
        to.sll_ifindex = ports[p].ifindex;
        to.sll_halen = ETH_ALEN;
        std::memcpy(to.sll_addr, frame.bytes.data() + sizeof(VnetHeader), ETH_ALEN);
        if (sendto(ports[p].fd, frame.bytes.data(), frame.bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to),
                   sizeof to) < 0) {
          ++counters.send_errors;
        } else {
          ++counters.sent;
        }
      }
      queue.pop();
    }
    // Wait for input or the next due frame.
    timespec timeout{0, 100 * 1000 * 1000};
    if (!queue.empty()) {
      const auto wait = std::max(Clock::duration::zero(), queue.top().due - Clock::now());
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
      timeout = {static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    }
    const int ready = ppoll(polls.data(), polls.size(), &timeout, nullptr);
    if (ready < 0) {
      if (errno == EINTR) continue;
      Die("ppoll");
    }
    const Clock::time_point arrived = Clock::now();
    for (int p = 0; p < static_cast<int>(ports.size()); ++p) {
      if (!(polls[p].revents & POLLIN)) continue;
      for (;;) {  // drain the socket
        sockaddr_ll from{};
        iovec data{buffer.data(), buffer.size()};
        alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
        msghdr message{};
        message.msg_name = &from;
        message.msg_namelen = sizeof from;
        message.msg_iov = &data;
        message.msg_iovlen = 1;
        message.msg_control = control;
        message.msg_controllen = sizeof control;
        const ssize_t n = recvmsg(ports[p].fd, &message, 0);
        if (n < 0) {
          if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
          Die("recvfrom on " + ports[p].name);
        }
        if (from.sll_pkttype == PACKET_OUTGOING) continue;  // our own transmission
        if (static_cast<std::size_t>(n) < sizeof(VnetHeader) + ETH_HLEN) continue;
        ++counters.received;
        const std::uint8_t* ethernet = buffer.data() + sizeof(VnetHeader);
        Mac destination, source;
        std::memcpy(destination.data(), ethernet, 6);
        std::memcpy(source.data(), ethernet + 6, 6);
        if (!(source[0] & 1)) where[source] = p;
        if (loss_percent > 0.0 && percent(random) < loss_percent) {
          ++counters.lost;
          continue;
        }
        if (queue.size() >= max_queue) {
          ++counters.overflow;
          continue;
        }
        Frame frame;
        frame.sequence = next_sequence++;
        frame.in_port = p;
        if (!(destination[0] & 1)) {
          const auto known = where.find(destination);
          if (known != where.end()) {
            if (known->second == p) continue;  // for a host on the port it came from
            frame.out_port = known->second;
          }
        }
        // The delay runs from the kernel's arrival time of the frame (SO_TIMESTAMPNS), not from
        // when this process got round to reading it.
        Clock::time_point came = arrived;
        for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
          if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            timespec stamp;
            std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
            const auto waited = std::chrono::nanoseconds(WallNowNs() - (static_cast<std::int64_t>(stamp.tv_sec) * 1000000000 + stamp.tv_nsec));
            if (waited > std::chrono::nanoseconds::zero() && waited < std::chrono::seconds(1)) came = Clock::now() - waited;
          }
        }
        frame.due = came + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::micro>(delay_us(random)));
        frame.bytes.assign(buffer.data(), buffer.data() + n);
        queue.push(std::move(frame));
        counters.max_queue = std::max(counters.max_queue, queue.size());
      }
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf(
      "delay_hub: %.1f s: %llu frames received, %llu sent (copies), %llu lost on purpose, %llu reordered, "
      "%llu dropped (queue full), %llu send errors, %llu left > 1 ms late (max %.2f ms), queue max %zu, %zu waiting\n",
      seconds, static_cast<unsigned long long>(counters.received), static_cast<unsigned long long>(counters.sent),
      static_cast<unsigned long long>(counters.lost), static_cast<unsigned long long>(counters.reordered),
      static_cast<unsigned long long>(counters.overflow), static_cast<unsigned long long>(counters.send_errors),
      static_cast<unsigned long long>(counters.late_over_1ms), counters.max_late_ms, counters.max_queue, queue.size());
  std::fflush(stdout);
  for (const Port& p : ports) close(p.fd);
  return 0;
}
