// Multi-process test of the plant_sim process (issue 2, "Must show"): the simulator runs as a
// child process on its own DDS domain; this test is the client. It sends the analytic
// bang-bang command of model A for Psi = 90 deg (Eqs. (27)-(28)) to sc-a and checks the
// telemetry: the vehicle follows the closed form, comes to rest at Psi within 1e-6 rad, at
// t_f = 2 sqrt(2 Psi) after the first torque. Bad commands are refused with reasons on the
// status topic while the process keeps running; SIGTERM and --duration end it cleanly.
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/sim/analytic_slew.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace retarget {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRealTimeFactor = 4.0;
constexpr double kTelemetryRate = 100.0;  // samples per time unit

test::ChildProcess StartPlantSim(int domain, const std::string& duration_s) {
  return test::ChildProcess({RETARGET_PROCESS_PLANT_SIM, "--domain-id", std::to_string(domain), "--config",
                             RETARGET_TEST_CONFIG_DIR, "--duration", duration_s, "--real-time-factor",
                             std::to_string(kRealTimeFactor), "--telemetry-rate-hz", std::to_string(kTelemetryRate)});
}

// The test's side of the bus.
class Client {
 public:
  explicit Client(int domain)
      : participant_(Options(domain)),
        telemetry_(participant_, TelemetryOptions()),
        statuses_(participant_, StatusOptions()),
        commands_(participant_) {}

  bool WaitForPlant() { return commands_.WaitForReaders(1, seconds(10)); }

  // The newest sc-a sample after draining the queue (waits for one if none is queued).
  std::optional<msg::Telemetry> Latest() {
    std::optional<msg::Telemetry> latest = telemetry_.WaitFor(seconds(5));
    for (msg::Telemetry& t : telemetry_.TakeAll()) latest = t;
    return latest;
  }

  std::optional<msg::Telemetry> NextTelemetry() { return telemetry_.WaitFor(seconds(5)); }

  void Send(const sim::Command& command) {
    ASSERT_TRUE(commands_.Write(plant_sim_node::ToMessage(command, dds::WallClockSeconds())));
  }

  // The plant's status about `command_id`, or nothing within 5 s.
  std::optional<msg::RetargetStatus> StatusOf(std::uint64_t command_id) {
    const auto until = std::chrono::steady_clock::now() + seconds(5);
    while (std::chrono::steady_clock::now() < until) {
      for (msg::RetargetStatus& s : statuses_.TakeAll()) seen_.push_back(s);
      for (const msg::RetargetStatus& s : seen_) {
        if (s.source() == msg::StatusSource::SOURCE_PLANT_SIM && s.command_id() == command_id) return s;
      }
      std::this_thread::sleep_for(milliseconds(5));
    }
    return std::nullopt;
  }

 private:
  static dds::ParticipantOptions Options(int domain) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    o.name = "plant_sim_process_test";
    return o;
  }
  static dds::ReaderOptions<msg::Telemetry> TelemetryOptions() {
    dds::ReaderOptions<msg::Telemetry> o;
    o.vehicle_ids = {"sc-a"};
    return o;
  }
  static dds::ReaderOptions<msg::RetargetStatus> StatusOptions() {
    dds::ReaderOptions<msg::RetargetStatus> o;
    o.receive_durable_history = false;
    return o;
  }

  dds::Participant participant_;
  dds::Reader<msg::Telemetry> telemetry_;
  dds::Reader<msg::RetargetStatus> statuses_;
  dds::Writer<msg::TorqueCommand> commands_;
  std::vector<msg::RetargetStatus> seen_;
};

sim::Command CommandFor(const std::string& vehicle, std::uint64_t id, std::vector<sim::Segment> segments) {
  sim::Command c;
  c.vehicle_id = vehicle;
  c.command_id = id;
  c.request_id = 0;
  c.target = core::Target{kPi / 2, std::numeric_limits<double>::infinity()};
  c.segments = std::move(segments);
  return c;
}

TEST(PlantSimProcess, RefusesBadCommandsThenFlysTheAnalyticModelASlew) {
  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME);
  test::ChildProcess sim = StartPlantSim(domain, "60");
  ASSERT_TRUE(sim.WaitForStdout("plant_sim: ready", seconds(20))) << sim.Describe();
  Client client(domain);
  ASSERT_TRUE(client.WaitForPlant()) << sim.Describe();
  std::optional<msg::Telemetry> latest = client.Latest();
  ASSERT_TRUE(latest) << sim.Describe();
  EXPECT_EQ(latest->model(), msg::Model::MODEL_A);

  // Refusals: each names what is wrong; the plant keeps running and nothing moves.
  struct Bad {
    std::string vehicle;
    double start_offset, end_offset, u1;
    bool overlap;
    const char* reason;
  } bad[] = {
      {"sc-zz", 0.5, 1.0, 1.0, false, "unknown vehicle 'sc-zz'"},
      {"sc-a", 0.5, 1.0, 1.5, false, "u1 = 1.5 is beyond the torque limit"},
      {"sc-a", 0.5, 1.0, kNaN, false, "u1 is not finite"},
      {"sc-a", 0.5, 1.0, 1.0, true, "segment 1 starts at"},
      {"sc-a", -0.5, 1.0, 1.0, false, "already past"},
      {"sc-a", 0.5, 0.5, 1.0, false, "is not after start_time"},
  };
  std::uint64_t id = 100;
  for (const Bad& b : bad) {
    const double now = client.Latest()->sim_time();
    std::vector<sim::Segment> segments = {{now + b.start_offset, now + b.end_offset, b.u1, 0.0}};
    if (b.overlap) segments.push_back({now + b.start_offset + 0.1, now + 2.0, -1.0, 0.0});
    client.Send(CommandFor(b.vehicle, ++id, segments));
    const std::optional<msg::RetargetStatus> status = client.StatusOf(id);
    ASSERT_TRUE(status) << b.reason << "\n" << sim.Describe();
    EXPECT_EQ(status->state(), msg::RetargetState::COMMAND_REFUSED) << status->reason().to_string();
    EXPECT_EQ(status->vehicle_id(), b.vehicle);
    EXPECT_NE(status->reason().to_string().find(b.reason), std::string::npos) << status->reason().to_string();
  }
  latest = client.Latest();
  ASSERT_TRUE(latest);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(latest->state()[i], 0.0) << "x" << i + 1;
  EXPECT_EQ(latest->active_command_id(), 0u);

  // The analytic slew, starting 0.5 time units after the newest telemetry.
  const double psi = kPi / 2;
  const double tf = 2.0 * std::sqrt(2.0 * psi);  // Eq. (27)
  const double start = latest->sim_time() + 0.5;
  core::Vehicle sc_a;
  sc_a.model = core::Model::A;
  const sim::AnalyticSlew slew = sim::BangBangSlew(sc_a, core::State::Zero(), psi, start);
  ASSERT_NEAR(slew.final_time, tf, 1e-15);
  client.Send(CommandFor("sc-a", ++id, slew.segments));
  const std::optional<msg::RetargetStatus> accepted = client.StatusOf(id);
  ASSERT_TRUE(accepted) << sim.Describe();
  EXPECT_EQ(accepted->state(), msg::RetargetState::COMMAND_ACCEPTED) << accepted->reason().to_string();

  // Follow the telemetry until well after the end.
  const double end = start + tf;
  double worst_deviation = 0.0;
  int moving_samples = 0, resting_samples = 0;
  std::optional<msg::Telemetry> last_moving;
  while (true) {
    std::optional<msg::Telemetry> t = client.NextTelemetry();
    ASSERT_TRUE(t) << "telemetry stopped\n" << sim.Describe();
    const core::State x(t->state()[0], t->state()[1], t->state()[2], t->state()[3]);
    worst_deviation = std::max(worst_deviation, (x - slew.StateAt(t->sim_time())).cwiseAbs().maxCoeff());
    if (t->sim_time() > start && t->sim_time() < end) {
      ++moving_samples;
      last_moving = t;
      EXPECT_EQ(t->active_command_id(), id);
      EXPECT_EQ(std::abs(t->applied_u()[0]), 1.0);
      EXPECT_NEAR(std::abs(t->holding_torque()[1]), 0.3125, 1e-12);  // Eq. (29)
      EXPECT_FALSE(t->holding_torque_exceeds_limit());
    }
    if (t->sim_time() >= end) {
      ++resting_samples;
      EXPECT_NEAR(x(0), psi, 1e-6) << "t = " << t->sim_time();
      EXPECT_NEAR(x(1), 0.0, 1e-6) << "t = " << t->sim_time();
      EXPECT_EQ(t->applied_u()[0], 0.0);
      EXPECT_NEAR(t->pointing_error_rad(), 0.0, 1e-6);
      EXPECT_EQ(t->target_angle_rad(), psi);
    }
    if (t->sim_time() >= end + 0.5) break;
  }
  EXPECT_LE(worst_deviation, 1e-6) << "telemetry left the closed form of Eq. (28)";
  EXPECT_GT(moving_samples, 100);  // 3.5 time units at 100 per time unit, some may be lost
  EXPECT_GT(resting_samples, 10);
  // When did it come to rest? From the last sample still decelerating (rate a (t_end - t),
  // a = 0.5), t_rest = t + rate / a; it must be start + t_f.
  ASSERT_TRUE(last_moving);
  const double rate = last_moving->state()[1];
  EXPECT_GT(rate, 0.0);
  const double t_rest = last_moving->sim_time() + rate / 0.5;
  EXPECT_NEAR(t_rest - start, tf, 1e-6) << "came to rest at " << t_rest;
  std::printf("sc-a came to rest at t = %.9f after the first torque (t_f = 2 sqrt(2 Psi) = %.9f); "
              "largest deviation from the closed form %.2e\n", t_rest - start, tf, worst_deviation);

  EXPECT_TRUE(sim.IsRunning());
  const test::ExitStatus status = sim.Stop();  // SIGTERM
  EXPECT_TRUE(status.Succeeded()) << status.ToString() << "\n" << sim.Describe();
  EXPECT_NE(sim.ReadStdout().find("plant_sim: stopped"), std::string::npos) << sim.Describe();
}

TEST(PlantSimProcess, ExitsByItselfAfterItsDuration) {
  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME);
  const auto started = std::chrono::steady_clock::now();
  test::ChildProcess sim = StartPlantSim(domain, "1.5");
  const std::optional<test::ExitStatus> status = sim.WaitForExit(seconds(20));
  ASSERT_TRUE(status) << "still running\n" << sim.Describe();
  EXPECT_TRUE(status->Succeeded()) << status->ToString() << "\n" << sim.Describe();
  EXPECT_GE(std::chrono::steady_clock::now() - started, milliseconds(1500));
  EXPECT_NE(sim.ReadStdout().find("plant_sim: stopped"), std::string::npos) << sim.Describe();
}

// The log (spdlog): timestamp, level and process name on each line; --log-level filters it;
// an unknown level is a usage error.
TEST(PlantSimProcess, LogsWithTimestampLevelAndNameAtTheChosenLevel) {
  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME);
  test::ChildProcess info = StartPlantSim(domain, "0.5");
  ASSERT_TRUE(info.WaitForExit(seconds(20))) << info.Describe();
  const std::regex line(R"((^|\n)\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3} info plant_sim: ready: 4 vehicles)");
  EXPECT_TRUE(std::regex_search(info.ReadStdout(), line)) << info.Describe();

  test::ChildProcess quiet({RETARGET_PROCESS_PLANT_SIM, "--domain-id", std::to_string(domain), "--config",
                            RETARGET_TEST_CONFIG_DIR, "--duration", "0.5", "--log-level", "warn"});
  const auto quiet_status = quiet.WaitForExit(seconds(20));
  ASSERT_TRUE(quiet_status) << quiet.Describe();
  EXPECT_TRUE(quiet_status->Succeeded()) << quiet.Describe();
  EXPECT_EQ(quiet.ReadStdout().find("ready"), std::string::npos) << quiet.Describe();
  EXPECT_EQ(quiet.ReadStdout().find("stopped"), std::string::npos) << quiet.Describe();

  test::ChildProcess loud({RETARGET_PROCESS_PLANT_SIM, "--log-level", "loud", "--duration", "0.5"});
  const auto loud_status = loud.WaitForExit(seconds(20));
  ASSERT_TRUE(loud_status) << loud.Describe();
  EXPECT_FALSE(loud_status->Succeeded()) << loud.Describe();
  EXPECT_NE(loud.ReadStderr().find("--log-level"), std::string::npos) << loud.Describe();
}

TEST(PlantSimProcess, BadConfigIsAClearErrorNotACrash) {
  test::ChildProcess sim({RETARGET_PROCESS_PLANT_SIM, "--config", "/nonexistent-config-dir", "--duration", "5"});
  const std::optional<test::ExitStatus> status = sim.WaitForExit(seconds(10));
  ASSERT_TRUE(status) << sim.Describe();
  EXPECT_TRUE(status->exited);
  EXPECT_EQ(status->exit_code, 1);
  EXPECT_NE(sim.ReadStderr().find(" error plant_sim: /nonexistent-config-dir/plant_sim.yaml: cannot open file"),
            std::string::npos)
      << sim.Describe();
}

}  // namespace
}  // namespace retarget
