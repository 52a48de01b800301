#include "retarget/test/netns_lab.hpp"

#include "retarget/test/files.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace retarget::test {

namespace {

std::string Number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

}  // namespace

int Sh(const std::string& command) {
  const int rc = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

const std::vector<NetnsHost>& NetnsLab::Hosts() {
  static const std::vector<NetnsHost> hosts = {
      {"pl", "10.77.0.1"}, {"ex", "10.77.0.2"}, {"ps", "10.77.0.3"}, {"op", "10.77.0.4"}};
  return hosts;
}

std::string NetnsLab::Ns(const std::string& role) const { return prefix_ + "-" + role; }

std::vector<std::string> NetnsLab::InNs(const std::string& role, std::vector<std::string> argv) const {
  std::vector<std::string> full = {"ip", "netns", "exec", Ns(role)};
  full.insert(full.end(), argv.begin(), argv.end());
  return full;
}

NetnsLab::NetnsLab(const std::string& tag) : prefix_(tag + std::to_string(getpid() % 100000)) {
  if (geteuid() != 0) {
    unavailable_ = "needs root (network namespaces, veth, nftables): run as root, as CI does";
    return;
  }
  if (Sh("ip netns add " + Ns("br")) != 0) {
    unavailable_ = "`ip netns add` is not available here (no iproute2 or no permission to create network "
                   "namespaces)";
    return;
  }
  created_ = true;
  const std::string br = "ip -n " + Ns("br") + " ";
  bool ok = Sh(br + "link add br0 type bridge mcast_snooping 0") == 0 && Sh(br + "link set br0 up") == 0;
  for (const NetnsHost& h : Hosts()) {
    const std::string ns = Ns(h.role);
    const std::string in = "ip -n " + ns + " ";
    ok = ok && Sh("ip netns add " + ns) == 0 &&
         Sh(br + "link add " + h.role + " type veth peer name eth0 netns " + ns) == 0 &&
         Sh(br + "link set " + h.role + " master br0 up") == 0 &&
         Sh(in + "addr add " + h.address + "/24 dev eth0") == 0 && Sh(in + "link set eth0 up") == 0 &&
         Sh(in + "link set lo up") == 0 && Sh(in + "route add 224.0.0.0/4 dev eth0") == 0;
  }
  if (!ok) {
    unavailable_ = "could not build the namespace network (ip link/addr/route failed)";
    return;
  }
  have_nft_ = Sh("command -v nft") == 0;
  const std::string op = "ip netns exec " + Ns("op") + " ";
  have_netem_ = Sh(op + "tc qdisc add dev eth0 root netem delay 1ms") == 0;
  if (have_netem_) Sh(op + "tc qdisc del dev eth0 root");
  // The namespaces reach each other across the bridge: a TCP connect to a closed port of
  // 10.77.0.3 is refused at once (exit 1), not left unanswered (timeout: 124).
  if (Sh(op + "timeout 3 bash -c '</dev/tcp/10.77.0.3/9'") == 124) {
    unavailable_ = "the namespaces do not reach each other over the bridge (10.77.0.3 unanswered)";
  }
}

NetnsLab::~NetnsLab() {
  if (!created_) return;
  Heal();
  for (const NetnsHost& h : Hosts()) Sh("ip netns del " + Ns(h.role));  // deletes its veth pair too
  Sh("ip netns del " + Ns("br"));
  if (!hub_output_dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(hub_output_dir_, ignored);
  }
}

int NetnsLab::Nft(const std::string& role, const std::string& command) const {
  return Sh("ip netns exec " + Ns(role) + " nft '" + command + "'");
}

bool NetnsLab::NftTable(const std::string& role, const std::string& name, const std::vector<std::string>& rules) const {
  bool ok = Nft(role, "add table inet " + name) == 0 &&
            Nft(role, "add chain inet " + name + " in { type filter hook input priority 0 ; policy accept ; }") == 0 &&
            Nft(role, "add chain inet " + name + " out { type filter hook output priority 0 ; policy accept ; }") == 0;
  for (const std::string& rule : rules) ok = ok && Nft(role, "add rule inet " + name + " " + rule) == 0;
  return ok;
}

bool NetnsLab::DropOnEveryHost(int percent) const {
  bool ok = percent >= 1 && percent <= 100;
  for (const NetnsHost& h : Hosts()) {
    // Only the lab network: each host drops that share of what it sends onto it.
    ok = ok && NftTable(h.role, "rtloss",
                        {"out oifname \"eth0\" numgen random mod 100 < " + std::to_string(percent) + " drop"});
  }
  return ok;
}

std::string NetnsLab::ImposeDelay(const DelayOptions& options) {
  if (!unavailable_.empty()) return unavailable_;
  if (!delay_mechanism_.empty()) return "a delay is already imposed (" + delay_mechanism_ + ")";
  if (!(options.jitter_ms >= 0.0 && options.delay_ms >= options.jitter_ms)) return "need 0 <= jitter <= delay";
  const bool netem = options.with == "netem" || (options.with == "auto" && have_netem_);
  if (netem) {
    if (!have_netem_) return "tc netem asked for, but this kernel has no sch_netem";
    // On each host's egress: a frame between two hosts is delayed once, as by the hub. Without
    // a distribution table netem draws the jitter uniformly, and reorders.
    delay_mechanism_ = "netem";
    for (const NetnsHost& h : Hosts()) {
      if (Sh("ip netns exec " + Ns(h.role) + " tc qdisc add dev eth0 root netem limit 100000 delay " +
             Number(options.delay_ms) + "ms " + Number(options.jitter_ms) + "ms") != 0) {
        return "tc qdisc add ... netem failed in " + Ns(h.role);
      }
    }
    return "";
  }
  if (options.with != "auto" && options.with != "hub") return "unknown delay mechanism '" + options.with + "'";
  if (options.hub_binary.empty()) return "no retarget_netns_delay_hub binary given";
  delay_mechanism_ = "userspace hub";
  const std::string br = "ip -n " + Ns("br") + " ";
  std::vector<std::string> argv = {options.hub_binary, "--delay-ms", Number(options.delay_ms), "--jitter-ms",
                                   Number(options.jitter_ms), "--duration", "900", "--realtime", "10"};
  for (const NetnsHost& h : Hosts()) {
    if (Sh(br + "link set " + h.role + " nomaster") != 0) return "could not take " + h.role + " off the bridge";
    argv.insert(argv.end(), {"--port", h.role});
  }
  ChildProcessOptions child;
  child.name = "delay_hub";
  if (hub_output_dir_.empty()) hub_output_dir_ = MakeTempDir("retarget-netns-hub");
  child.output_dir = hub_output_dir_;  // deleted with the lab
  hub_ = std::make_unique<ChildProcess>(InNs("br", argv), child);
  if (!hub_->WaitForStdout("delay_hub: ready", std::chrono::seconds(10))) {
    return "the delay hub did not start:\n" + hub_->Describe();
  }
  return "";
}

std::string NetnsLab::LiftDelay() {
  std::string counters;
  if (hub_) {
    hub_->Stop();
    counters = LastLines(hub_->ReadStdout(), 1);
    while (!counters.empty() && counters.back() == '\n') counters.pop_back();
    hub_.reset();
  }
  if (delay_mechanism_ == "userspace hub") {
    for (const NetnsHost& h : Hosts()) Sh("ip -n " + Ns("br") + " link set " + h.role + " master br0");
  } else if (delay_mechanism_ == "netem") {
    for (const NetnsHost& h : Hosts()) Sh("ip netns exec " + Ns(h.role) + " tc qdisc del dev eth0 root");
  }
  delay_mechanism_.clear();
  return counters;
}

void NetnsLab::Heal() {
  LiftDelay();
  if (!have_nft_) return;
  for (const NetnsHost& h : Hosts()) {
    for (const char* table : {"rtlab", "rtcut", "rtloss"}) Nft(h.role, std::string("delete table inet ") + table);
  }
}

std::string MakeLabConfig(const std::string& source, const std::string& home) {
  // The shipped settings, unchanged. (Until issue 10 this raised telemetry_timeout_s to 0.6 s:
  // the one 0.125 s silence limit aborted manoeuvres on two samples lost in a row under 10 %
  // loss. The executor now applies it only when no plant is on the bus, and waits out a silence
  // of a plant that is on the bus up to telemetry_lost_timeout_s, 0.5 s.)
  const std::string config = home + "/config";
  std::filesystem::copy(source, config, std::filesystem::copy_options::recursive);
  return config;
}

std::vector<TelemetryShare> TelemetrySharesOf(const std::map<std::string, std::vector<double>>& sim_times,
                                              double period) {
  std::vector<TelemetryShare> shares;
  for (const auto& [vehicle, times] : sim_times) {
    TelemetryShare s;
    s.vehicle = vehicle;
    std::set<long long> ticks;  // sample indices (times are k * period)
    for (double t : times) ticks.insert(std::llround(t / period));
    if (!ticks.empty()) {
      s.received = static_cast<int>(ticks.size());
      s.expected = static_cast<int>(*ticks.rbegin() - *ticks.begin() + 1);
      long long previous = *ticks.begin();
      for (long long k : ticks) s.max_gap = std::max(s.max_gap, (k - previous) * period), previous = k;
    }
    shares.push_back(s);
  }
  return shares;
}

std::string Describe(const std::vector<TelemetryShare>& shares) {
  std::ostringstream text;
  for (const TelemetryShare& s : shares) {
    if (text.tellp() > 0) text << ", ";
    char share[64];
    std::snprintf(share, sizeof share, "%.0f %%, gap %.2f", 100.0 * s.share(), s.max_gap);
    text << s.vehicle << " " << s.received << "/" << s.expected << " (" << share << ")";
  }
  return text.str();
}

}  // namespace retarget::test
