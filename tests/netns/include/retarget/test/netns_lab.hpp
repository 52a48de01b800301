#pragma once

/// @file
/// NetnsLab: a small network of Linux network namespaces for netns.multihost and
/// retarget_bench_netns_latency (issue 11). Four "hosts", each a namespace with one veth
/// (eth0) on a bridge in a fifth namespace: 10.77.0.1 planner (pl), .2 executor (ex), .3
/// plant_sim (ps), .4 operator CLI (op). Nothing is configured outside the namespaces it
/// creates, and it deletes them (and everything in them) when destroyed. Needs root.
///
/// Impairments, each undone by Heal():
///   - nftables tables in a host (NftTable): loss, a cut link, multicast dropped;
///   - DropOnEveryHost(percent): each host drops that share of what it sends (numgen random);
///   - ImposeDelay(): delay +- uniform jitter on every link, with `tc netem` where the kernel has
///     sch_netem (on each host's eth0), else with retarget_netns_delay_hub (tests/netns/
///     delay_hub.cpp): the bridge's ports are taken off the kernel bridge and switched by that
///     userspace process, which holds each frame for its drawn delay (so frames reorder).

#include "retarget/test/child_process.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace retarget::test {

/// Exit status of `command` run by /bin/sh, its output discarded; -1 if it did not exit.
int Sh(const std::string& command);

struct NetnsHost {
  std::string role;     ///< pl, ex, ps, op
  std::string address;  ///< 10.77.0.x
};

/// How to delay every link.
struct DelayOptions {
  double delay_ms = 20.0;
  double jitter_ms = 5.0;  ///< uniform in [delay - jitter, delay + jitter], drawn per frame
  /// "auto" (netem if the kernel has it, else the hub), "netem" or "hub".
  std::string with = "auto";
  /// Path of retarget_netns_delay_hub (needed unless netem is used).
  std::string hub_binary;
};

class NetnsLab {
 public:
  /// Builds the network; namespace names are "<tag><pid % 100000>-<role>" (tag: 2 letters).
  /// Never throws for a missing capability: unavailable() then says why.
  explicit NetnsLab(const std::string& tag);
  /// Heal(), then deletes every namespace it made and the hub's output folder.
  ~NetnsLab();
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  /// Empty when the network works; else why not (no root, no `ip netns`, no connectivity).
  const std::string& unavailable() const { return unavailable_; }
  bool have_nft() const { return have_nft_; }
  /// The kernel has sch_netem (checked by adding a netem qdisc in a namespace).
  bool have_netem() const { return have_netem_; }

  static const std::vector<NetnsHost>& Hosts();
  /// The namespace of `role` (a host's, or "br", the bridge's).
  std::string Ns(const std::string& role) const;
  /// `argv` run in `role`'s namespace (ip netns exec).
  std::vector<std::string> InNs(const std::string& role, std::vector<std::string> argv) const;

  /// `nft '<command>'` in `role`'s namespace; its exit status.
  int Nft(const std::string& role, const std::string& command) const;
  /// A table `name` in `role`'s namespace with an input and an output chain (hooks, priority
  /// 0, policy accept), then `rules` (each "in ..." or "out ..."). False if any step failed.
  bool NftTable(const std::string& role, const std::string& name, const std::vector<std::string>& rules) const;
  /// Every host drops `percent` % (1..100) of what it sends onto the lab network (table rtloss).
  bool DropOnEveryHost(int percent) const;

  /// Delays every link (see the file comment); "" on success, else what failed.
  std::string ImposeDelay(const DelayOptions& options);
  /// "netem" or "userspace hub", while a delay is imposed; else "".
  const std::string& delay_mechanism() const { return delay_mechanism_; }
  /// The hub's process while it runs (for messages), else nullptr.
  const ChildProcess* hub() const { return hub_.get(); }
  /// Ends the delay: stops the hub by pid and puts the ports back on the bridge, or deletes
  /// the netem qdiscs. Returns the hub's closing counters line (or "").
  std::string LiftDelay();
  /// Lifts every impairment: the delay and the nftables tables rtlab, rtcut and rtloss.
  void Heal();

 private:
  std::string prefix_;
  std::string unavailable_;
  bool created_ = false;
  bool have_nft_ = false;
  bool have_netem_ = false;
  std::string delay_mechanism_;
  std::unique_ptr<ChildProcess> hub_;
  std::string hub_output_dir_;  // the hub's stdout and stderr
};

/// Copies the config folder `source` (the shipped settings) to `<home>/config` and returns that path.
/// @throws std::filesystem::filesystem_error if the copy fails.
std::string MakeLabConfig(const std::string& source, const std::string& home);

/// What a receiver got of each vehicle's telemetry in a window.
struct TelemetryShare {
  std::string vehicle;
  int received = 0;      ///< distinct sample times received
  int expected = 0;      ///< sample times from the first to the last received, at `period`
  double max_gap = 0.0;  ///< longest interval between two received samples, time unit
  double share() const { return expected > 0 ? static_cast<double>(received) / expected : 0.0; }
};

/// Per vehicle, from the simulation times of the samples received (any order, repeats allowed),
/// with the plant's sample period (1 / telemetry_rate_hz).
std::vector<TelemetryShare> TelemetrySharesOf(const std::map<std::string, std::vector<double>>& sim_times,
                                              double period);
/// "sc-a 57/60 (95 %, gap 0.15), ..." on one line.
std::string Describe(const std::vector<TelemetryShare>& shares);

}  // namespace retarget::test
