// netns.multihost (issue 11): the three processes on three "hosts" and the operator on a fourth,
// each a Linux network namespace with one veth on a bridge (itself in a fifth namespace), so
// all their traffic crosses a real (virtual) network: 10.77.0.1 planner, .2 executor, .3
// plant_sim, .4 operator CLI. Nothing is configured outside the namespaces this test creates
// and deletes (retarget/test/netns_lab.hpp). Cases: nominal retarget of each model; Discovery
// Server with multicast dropped; 10 % loss on every host (nftables numgen); 10 % loss and a
// delay of 20 ms +- 5 ms on every link (netem, or the userspace delay hub); the plant's link cut
// for 3 s mid-manoeuvre; the planner's clock +10 min and the executor's -10 min (libfaketime).
// Needs root and `ip netns`.
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"
#include "retarget/test/netns_lab.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using retarget::test::ChildProcess;
using retarget::test::ChildProcessOptions;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr const char* kFaketimeLibrary = "/usr/lib/x86_64-linux-gnu/faketime/libfaketime.so.1";

using retarget::test::NetnsLab;

class MultiHost : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    lab_ = std::make_unique<NetnsLab>("rt");
    skip_reason_ = lab_->unavailable().empty() ? "" : "netns.multihost skipped: " + lab_->unavailable();
  }

  static void TearDownTestSuite() { lab_.reset(); }  // deletes the namespaces and all in them

  void SetUp() override {
    if (!skip_reason_.empty()) GTEST_SKIP() << skip_reason_;
    domain_ = retarget::test::UniqueDomainId(RETARGET_TEST_NAME);
    home_ = retarget::test::MakeTempDir("retarget-netns-");
    config_ = retarget::test::MakeLabConfig(RETARGET_TEST_CONFIG_DIR, home_);  // the shipped settings
  }

  void TearDown() override {
    processes_.clear();  // stops each by pid (SIGTERM, then SIGKILL) and reaps
    if (lab_) lab_->Heal();  // the delay hub (by pid), netem qdiscs, nftables tables
    if (!HasFailure() && !home_.empty()) std::filesystem::remove_all(home_);
  }

  static int Nft(const std::string& role, const std::string& command) { return lab_->Nft(role, command); }
  static bool NftTable(const std::string& role, const std::string& name, const std::vector<std::string>& rules) {
    return lab_->NftTable(role, name, rules);
  }
  static bool HaveNft() { return lab_->have_nft(); }

  ChildProcessOptions Options(const std::string& name, std::vector<std::pair<std::string, std::string>> env = {}) {
    ChildProcessOptions options;
    options.name = name;
    options.environment = {{"RETARGET_STATE_DIR", home_ + "/state"}, {"ROS_DISCOVERY_SERVER", ""}};
    for (auto& e : env) options.environment.push_back(std::move(e));
    return options;
  }

  std::vector<std::string> InNs(const std::string& role, std::vector<std::string> argv) {
    return lab_->InNs(role, std::move(argv));
  }

  // The three processes, each in its namespace, each bounded by --duration.
  void StartSystem(const std::vector<std::string>& extra = {},
                   const std::map<std::string, std::vector<std::pair<std::string, std::string>>>& env = {}) {
    const std::string d = std::to_string(domain_);
    const std::vector<std::pair<std::string, std::string>> roles = {
        {"ps", RETARGET_PROCESS_PLANT_SIM}, {"pl", RETARGET_PROCESS_PLANNER}, {"ex", RETARGET_PROCESS_EXECUTOR}};
    for (const auto& [role, binary] : roles) {
      std::vector<std::string> argv = {binary, "--domain-id", d, "--duration", "150", "--config", config_};
      argv.insert(argv.end(), extra.begin(), extra.end());
      const auto found = env.find(role);
      processes_.push_back(std::make_unique<ChildProcess>(
          InNs(role, argv), Options(role, found == env.end() ? decltype(found->second){} : found->second)));
    }
    for (std::size_t i = processes_.size() - roles.size(); i < processes_.size(); ++i) {
      ASSERT_TRUE(processes_[i]->WaitForStdout("ready", seconds(30))) << processes_[i]->Describe();
    }
  }

  std::string Describe() const {
    std::string all;
    for (const auto& p : processes_) all += p->Describe() + "\n";
    return all;
  }

  std::vector<std::string> RequestArgv(const std::string& vehicle, const std::string& psi_deg,
                                       const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv = {RETARGET_PROCESS_RETARGET, "request", "--domain-id", std::to_string(domain_),
                                     "--vehicle", vehicle, "--psi-deg", psi_deg, "--wait"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    if (std::find(extra.begin(), extra.end(), "--discovery-timeout") == extra.end()) {
      argv.insert(argv.end(), {"--discovery-timeout", "10"});
    }
    return InNs("op", argv);
  }

  struct Outcome {
    int exit_code = -1;
    std::string output;
    std::string describe;
  };
  Outcome Request(const std::string& vehicle, const std::string& psi_deg, const std::vector<std::string>& extra = {}) {
    ChildProcess cli(RequestArgv(vehicle, psi_deg, extra), Options("request-" + vehicle));
    const auto status = cli.WaitForExit(seconds(60));
    if (!status) cli.Stop();
    return {status && status->exited ? status->exit_code : -1, cli.ReadStdout(), cli.Describe()};
  }

  // One request per model, all four at once (each CLI its own process on the operator's host).
  void ExpectEachModelCompletesConcurrently() {
    std::vector<std::pair<std::string, std::unique_ptr<ChildProcess>>> clis;
    for (const char* vehicle : {"sc-a", "sc-b", "sc-c", "sc-d"}) {
      clis.emplace_back(vehicle, std::make_unique<ChildProcess>(RequestArgv(vehicle, "40"),
                                                                Options(std::string("request-") + vehicle)));
    }
    const auto until = std::chrono::steady_clock::now() + seconds(60);
    for (auto& [vehicle, cli] : clis) {
      const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
      const auto status = cli->WaitForExit(std::max(left, milliseconds(0)));
      EXPECT_TRUE(status && status->exited && status->exit_code == 0)
          << vehicle << " did not complete:\n" << cli->Describe() << Describe();
    }
  }

  // What the operator's host receives of each vehicle's telemetry in `window` (retarget echo).
  std::vector<retarget::test::TelemetryShare> TelemetryShares(seconds window) {
    ChildProcess echo(InNs("op", {RETARGET_PROCESS_RETARGET, "echo", "telemetry", "--domain-id",
                                  std::to_string(domain_), "--duration", std::to_string(window.count()), "--json"}),
                      Options("echo-telemetry"));
    const auto status = echo.WaitForExit(window + seconds(20));
    EXPECT_TRUE(status && status->Succeeded()) << echo.Describe();
    std::map<std::string, std::vector<double>> sim_times;
    std::istringstream lines(echo.ReadStdout());
    for (std::string line; std::getline(lines, line);) {
      if (line.empty()) continue;
      const nlohmann::json sample = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (sample.is_object() && sample.contains("vehicle") && sample.contains("sim_time")) {
        sim_times[sample["vehicle"].get<std::string>()].push_back(sample["sim_time"].get<double>());
      }
    }
    // The plant's sample period: 1 / telemetry.rate_hz of plant_sim.yaml (20 in the shipped file).
    const std::string plant_yaml = retarget::test::ReadFile(config_ + "/plant_sim.yaml");
    const std::size_t key = plant_yaml.find("rate_hz:");
    const double rate_hz = key == std::string::npos ? 20.0 : std::stod(plant_yaml.substr(key + 8));
    return retarget::test::TelemetrySharesOf(sim_times, 1.0 / rate_hz);
  }

  void ExpectEachModelCompletes(const std::vector<std::string>& extra = {}) {
    for (const char* vehicle : {"sc-a", "sc-b", "sc-c", "sc-d"}) {
      const Outcome o = Request(vehicle, "40", extra);
      EXPECT_EQ(o.exit_code, 0) << vehicle << " did not complete:\n" << o.describe << Describe();
    }
  }

  static inline std::unique_ptr<NetnsLab> lab_;
  static inline std::string skip_reason_;
  int domain_ = 0;
  std::string home_;
  std::string config_;
  std::vector<std::unique_ptr<ChildProcess>> processes_;
};

TEST_F(MultiHost, NominalRetargetOfEachModel) {
  StartSystem();
  if (HasFatalFailure()) return;
  ExpectEachModelCompletes();
}

TEST_F(MultiHost, DiscoveryServerWithMulticastDropped) {
  if (!HaveNft()) GTEST_SKIP() << "nft (nftables) not installed: cannot drop multicast";
  if (std::string(RETARGET_FAST_DISCOVERY_SERVER).empty()) GTEST_SKIP() << "fast-discovery-server (fastdds-tools) not installed";
  for (const auto& h : NetnsLab::Hosts()) {
    ASSERT_TRUE(NftTable(h.role, "rtlab", {"out ip daddr 224.0.0.0/4 drop", "in ip daddr 224.0.0.0/4 drop"}));
  }
  processes_.push_back(std::make_unique<ChildProcess>(
      InNs("pl", {RETARGET_FAST_DISCOVERY_SERVER, "-i", "0", "-l", "10.77.0.1", "-p", "11811"}), Options("server")));
  ASSERT_TRUE(processes_.back()->WaitForStdout("Server is running", seconds(10))) << processes_.back()->Describe();
  const std::vector<std::string> ds = {"--discovery-server", "10.77.0.1:11811"};
  StartSystem(ds);
  if (HasFatalFailure()) return;
  ExpectEachModelCompletes(ds);
  // Multicast really is gone: a CLI relying on it finds nothing.
  const Outcome multicast = Request("sc-c", "10", {"--discovery-timeout", "3"});
  EXPECT_EQ(multicast.exit_code, 3) << multicast.describe;
}

TEST_F(MultiHost, TenPercentLossOnEveryHost) {
  if (!HaveNft()) GTEST_SKIP() << "nft (nftables) not installed: cannot drop packets";
  ASSERT_TRUE(lab_->DropOnEveryHost(10));
  StartSystem();
  if (HasFatalFailure()) return;
  ExpectEachModelCompletes();
}

// Loss and delay on every link: each host drops 10 % of what it sends (nftables numgen) and
// every frame is delayed 20 ms +- 5 ms, drawn uniformly per frame, so frames reorder: tc netem
// on each host's eth0 where the kernel has sch_netem, else the userspace hub
// (retarget_netns_delay_hub, tests/netns/delay_hub.cpp) switching the bridge's ports. For a
// harsher trial: RETARGET_NETNS_DELAY_MS, RETARGET_NETNS_JITTER_MS, RETARGET_NETNS_LOSS_PERCENT;
// RETARGET_NETNS_DELAY_WITH=hub|netem|auto.
//
// What it caught: with the plant's single telemetry writer for every vehicle, a reordered sample
// is older (by that writer's sequence number) than one already received from another vehicle and
// Fast DDS drops it (best effort); only ~1/4 of each vehicle's samples arrived, with gaps up to
// 0.8 s, and the executor's telemetry watchdog aborted the manoeuvres. The plant now has one
// writer per vehicle (plant_sim_node.hpp); the share is checked first, then the requests.
TEST_F(MultiHost, LossTenPercentAndDelay20msPlusMinus5msOnEveryLink) {
  if (!HaveNft()) GTEST_SKIP() << "nft (nftables) not installed: cannot drop packets";
  auto setting = [](const char* name, double fallback) {
    const char* value = std::getenv(name);
    return value != nullptr && *value != '\0' ? std::stod(value) : fallback;
  };
  retarget::test::DelayOptions delay;
  delay.delay_ms = setting("RETARGET_NETNS_DELAY_MS", 20.0);
  delay.jitter_ms = setting("RETARGET_NETNS_JITTER_MS", 5.0);
  const int loss_percent = static_cast<int>(setting("RETARGET_NETNS_LOSS_PERCENT", 10.0));
  if (const char* with = std::getenv("RETARGET_NETNS_DELAY_WITH"); with != nullptr && *with != '\0') delay.with = with;
  delay.hub_binary = RETARGET_PROCESS_RETARGET_NETNS_DELAY_HUB;
  if (loss_percent > 0) {
    ASSERT_TRUE(lab_->DropOnEveryHost(loss_percent));
  }
  const std::string failed = lab_->ImposeDelay(delay);
  ASSERT_EQ(failed, "");
  std::cout << "impairment: loss " << loss_percent << " % per host, delay " << delay.delay_ms << " ms +- "
            << delay.jitter_ms << " ms by " << lab_->delay_mechanism() << std::endl;
  StartSystem();
  if (HasFatalFailure()) return;
  // The plant's telemetry reaches another host at the rate the loss leaves, not at the ~1/4 that
  // one writer for every vehicle left (a reordered sample older than one already received from
  // another vehicle is dropped). Measured with the per-vehicle writers: 72-88 % per vehicle, 80 %
  // over the fleet (below the 90 % the loss alone leaves; not explained yet). The echo client
  // spends most of its window on discovery through the delay, so a vehicle has only ~15-20
  // samples: the bound sits between the two hypotheses, not near the good one. At p = 0.8 the
  // chance of a vehicle below 1/2 is 1e-3 (binomial, n = 18), of the fleet below 0.6 of its ~70
  // samples 3e-5; at p = 0.25 a vehicle passes 1/2 with chance 2e-2, the fleet 0.6 with chance
  // below 1e-9. (A bound of 0.75 per vehicle failed in CI at 13/18: a 28 % chance at p = 0.8.)
  const auto shares = TelemetryShares(seconds(6));
  std::cout << "telemetry received on the operator's host: " << retarget::test::Describe(shares) << std::endl;
  EXPECT_EQ(shares.size(), 4u) << retarget::test::Describe(shares);
  int received = 0;
  int expected = 0;
  for (const auto& share : shares) {
    EXPECT_GE(share.share(), 0.5) << share.vehicle << ": " << retarget::test::Describe(shares);
    received += share.received;
    expected += share.expected;
  }
  EXPECT_GE(received, 0.6 * expected) << retarget::test::Describe(shares);
  ExpectEachModelCompletesConcurrently();
  const ChildProcess* hub = lab_->hub();
  const std::string hub_output = hub != nullptr ? hub->Describe() : "";
  const std::string counters = lab_->LiftDelay();
  if (!counters.empty()) std::cout << counters << std::endl;
  if (hub != nullptr) {
    // The hub did reorder frames (closing line: "..., 0 lost on purpose, 2013 reordered, ...").
    const std::size_t at = counters.find(" reordered");
    const std::size_t from = at == std::string::npos ? std::string::npos : counters.rfind(", ", at);
    ASSERT_NE(from, std::string::npos) << "no counters from the hub:\n" << hub_output;
    EXPECT_GT(std::stol(counters.substr(from + 2, at - from - 2)), 100) << counters;
  }
  if (HasFailure()) std::cout << hub_output << std::endl;
}

TEST_F(MultiHost, PlantLinkCutForThreeSecondsMidManoeuvre) {
  if (!HaveNft()) GTEST_SKIP() << "nft (nftables) not installed: cannot cut the link";
  StartSystem();
  if (HasFatalFailure()) return;
  // sc-a to 180 deg: t_f 5.0 s at the shipped real-time factor 1.
  ChildProcess slew(RequestArgv("sc-a", "180"), Options("request-slew"));
  // `request --wait` reports progress on stderr.
  const auto until = std::chrono::steady_clock::now() + seconds(20);
  while (slew.ReadStderr().find("executing") == std::string::npos && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(milliseconds(20));
  }
  ASSERT_NE(slew.ReadStderr().find("executing"), std::string::npos) << slew.Describe() << Describe();
  std::this_thread::sleep_for(milliseconds(1000));
  ASSERT_TRUE(NftTable("ps", "rtcut", {"in iifname \"eth0\" drop", "out oifname \"eth0\" drop"}));
  const auto cut_at = std::chrono::steady_clock::now();
  const auto ended = slew.WaitForExit(seconds(3));
  std::this_thread::sleep_for(seconds(3) - (std::chrono::steady_clock::now() - cut_at));
  ASSERT_EQ(Nft("ps", "delete table inet rtcut"), 0);
  const auto status = ended ? ended : slew.WaitForExit(seconds(30));
  ASSERT_TRUE(status.has_value()) << "the request did not end:\n" << slew.Describe();
  EXPECT_EQ(status->exit_code, 1) << slew.Describe();
  const std::string out = slew.ReadStdout();
  EXPECT_NE(out.find("aborted"), std::string::npos) << "the cut request did not end with a reason:\n" << out;
  // The safe state (executor abort_action finish_segments): nothing is commanded on the abort,
  // the plant runs the time-tagged segments it has to their end (t_f 5.0 + lead 0.2 after the
  // start, about 1.2 s before the cut) and then holds zero torque, so the vehicle is at rest
  // near the target. A request *from rest* after that proves it: the planner refuses one for a
  // moving vehicle (with abort_action zero_torque, the hold delivered on healing stops the torque
  // mid-manoeuvre and the vehicle coasts: "sc-a is moving (joint rates -0.51, 0)").
  EXPECT_NE(out.find("the plant finishes the"), std::string::npos) << out;
  std::this_thread::sleep_for(seconds(7) - (std::chrono::steady_clock::now() - cut_at));
  const Outcome next = Request("sc-a", "90");
  EXPECT_EQ(next.exit_code, 0) << next.describe << Describe();
}

TEST_F(MultiHost, PlannerPlusTenMinutesExecutorMinusTenMinutes) {
  if (!std::filesystem::exists(kFaketimeLibrary)) GTEST_SKIP() << "faketime not installed (apt-get install faketime)";
  const std::vector<std::pair<std::string, std::string>> plus = {{"LD_PRELOAD", kFaketimeLibrary}, {"FAKETIME", "+10m"}};
  const std::vector<std::pair<std::string, std::string>> minus = {{"LD_PRELOAD", kFaketimeLibrary}, {"FAKETIME", "-10m"}};
  // The offset is in effect: `date` under the same environment is 10 min ahead.
  ChildProcess date(InNs("pl", {"date", "+%s"}), Options("date", plus));
  ASSERT_TRUE(date.WaitForExit(seconds(10)).has_value());
  const long skew = std::stol(date.ReadStdout()) - static_cast<long>(std::time(nullptr));
  EXPECT_NEAR(skew, 600, 5) << date.Describe();
  StartSystem({}, {{"pl", plus}, {"ex", minus}});
  if (HasFatalFailure()) return;
  ExpectEachModelCompletes();
}

}  // namespace
