// retarget_bench_plant_sim_scale: can the plant simulator keep real time for 100, 300 and 1,000
// vehicles at the shipped telemetry rate (issue 10), and where does its time go? A program that
// prints figures, not a test.
//
// The fleet: N vehicles cycling through the shipped config/vehicles.yaml (models A-D, the paper's
// constants), all at rest at t = 0; the settings: the shipped config/plant_sim.yaml (telemetry
// rate, integrator). The plant is the plant_sim node itself (PlantSimNode) on a participant of
// its own domain; a second participant of this process reads every vehicle's telemetry and
// writes the torque commands, over UDP loopback as another process would (Fast DDS intraprocess
// delivery is switched off unless --intraprocess).
//
// For each N:
//   setup    time to create the node (N telemetry writers) and the RSS it added; time until
//            the reader has matched all N writers (discovery).
//   unpaced  PlantSimNode::Step() as fast as possible, in two modes:
//              idle     every vehicle at rest, no command;
//              slewing  every vehicle executing the planner's minimum-time 180 deg slew of its
//                       model from rest, then the same schedule reversed in time (which brings
//                       it back to rest at its start), and so on, starts staggered; the next
//                       schedule is written when the current one starts, as a TorqueCommand.
//            Figures per simulated second (= per wall second at the shipped real-time factor 1),
//            medians over --seconds simulated seconds (after one of warm-up): the wall time
//            (ratio < 1 keeps real time), and its breakdown (PlantSimNode::timings()):
//              cvode     PlantSimulation::AdvanceTo (every vehicle to the sample instant)
//              fill      PlantSimulation::Sample + ToMessage (the Telemetry messages)
//              commands  commands taken and applied (and their COMMAND_ACCEPTED status written)
//              wait      the simulation thread waiting for the publisher thread
//              other     the rest of Step()
//            on the node's simulation thread, and on its publisher thread, in parallel:
//              write     Writer::Write, every sample (of which serialise: the Telemetry CDR
//                        serialisation alone, measured apart on the same messages)
//            the CPU time of the simulation thread (this one) and of the whole process, and the
//            CVODE work (internal steps and restarts per vehicle per simulated second).
//   paced    the node's real-time loop (PlantSimNode::Start(), real-time factor 1) for
//            --paced-seconds wall seconds, vehicles slewing as above: late samples (more than a
//            period late), the largest lag behind real time, this process's CPU share.
//
//   <build>/plant_sim/retarget_bench_plant_sim_scale [--vehicles 100,300,1000] [--seconds 10]
//       [--paced-seconds 10] [--intraprocess] [--config DIR] [--group-sizes 1,8]
#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/planner/planner.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/sim/settings.hpp"
#include "retarget/test/domain_id.hpp"

#include "RetargetPubSubTypes.h"

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace retarget {
namespace {

using Clock = std::chrono::steady_clock;
using Seconds = std::chrono::duration<double>;
constexpr double kPi = 3.14159265358979323846;

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Max(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end()); }

double RssMiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

// CPU time of this process (RUSAGE_SELF) or of the calling thread (RUSAGE_THREAD), seconds.
double CpuSeconds(int who = RUSAGE_SELF) {
  rusage u{};
  getrusage(who, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The planner's 180 deg slew of each model from rest, and the same reversed in time.
struct Schedule {
  double final_time = 0.0;
  std::vector<sim::Segment> forward;  // plan time from 0
  std::vector<sim::Segment> back;     // u(t_f - t): from the forward slew's end state back to rest at its start
};

std::map<core::Model, Schedule> SlewSchedules(const config::Fleet& shipped) {
  std::map<core::Model, Schedule> out;
  planner::Planner planner;
  for (const config::VehicleConfig& v : shipped.vehicles) {
    if (out.count(v.vehicle.model) > 0) continue;
    planner::PlanningProblem problem;
    problem.vehicle = v.vehicle;
    problem.initial_state = core::State::Zero();
    problem.target = core::Target{kPi, 10.0};
    const planner::PlanSummary plan = planner.SolveCold(problem);
    if (!plan.IsOptimal()) throw std::runtime_error("no optimal 180 deg slew for " + v.id + ": " + plan.message);
    Schedule s;
    s.final_time = plan.final_time;
    s.forward = plan.segments;
    // Time reversal of a mechanical system without dissipation: x(t_f - t) with the rates
    // negated solves it under u(t_f - t); from rest at the end that is rest at the start.
    for (auto it = plan.segments.rbegin(); it != plan.segments.rend(); ++it) {
      s.back.push_back(sim::Segment{plan.final_time - it->end_time, plan.final_time - it->start_time, it->u1, it->u2});
    }
    out[v.vehicle.model] = s;
  }
  return out;
}

config::Fleet MakeFleet(const config::Fleet& shipped, int n) {
  config::Fleet fleet;
  for (int i = 0; i < n; ++i) {
    config::VehicleConfig v = shipped.vehicles[static_cast<std::size_t>(i) % shipped.vehicles.size()];
    char id[16];
    std::snprintf(id, sizeof id, "v%04d", i);
    v.id = id;
    v.initial_state = core::State::Zero();
    fleet.vehicles.push_back(v);
  }
  return fleet;
}

// Writes each vehicle's next schedule when its current one starts (so it is queued well before
// it begins, as the executor does): forward, back, forward, ...
class SlewDriver {
 public:
  SlewDriver(const config::Fleet& fleet, const std::map<core::Model, Schedule>& schedules,
             dds::Writer<msg::TorqueCommand>& writer)
      : fleet_(fleet), schedules_(schedules), writer_(writer) {}

  // First schedules from `now` + lead, starts staggered over a period of the model's slew.
  void Begin(double now) {
    vehicles_.clear();
    for (std::size_t i = 0; i < fleet_.vehicles.size(); ++i) {
      const Schedule& s = schedules_.at(fleet_.vehicles[i].vehicle.model);
      const double start = now + 0.2 + std::fmod(0.0137 * static_cast<double>(i), s.final_time);
      vehicles_.push_back(State{start, false});
      Send(i, start, false);
    }
  }

  // Sends the next schedule of every vehicle whose current one has started by `now`.
  void Update(double now) {
    const Clock::time_point t0 = Clock::now();
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      State& v = vehicles_[i];
      if (now < v.start) continue;
      const Schedule& s = schedules_.at(fleet_.vehicles[i].vehicle.model);
      v.start += s.final_time;
      v.back = !v.back;
      Send(i, v.start, v.back);
    }
    seconds_ += Seconds(Clock::now() - t0).count();
  }

  double seconds() const { return seconds_; }
  std::uint64_t sent() const { return sent_; }

 private:
  struct State {
    double start;  // start of the schedule most recently sent
    bool back;     // it is the reversed one
  };

  void Send(std::size_t i, double start, bool back) {
    const Schedule& s = schedules_.at(fleet_.vehicles[i].vehicle.model);
    sim::Command c;
    c.vehicle_id = fleet_.vehicles[i].id;
    c.command_id = ++sent_;
    c.request_id = sent_;
    c.target = core::Target{back ? 0.0 : kPi, 10.0};
    for (sim::Segment g : back ? s.back : s.forward) {
      g.start_time += start;
      g.end_time += start;
      c.segments.push_back(g);
    }
    writer_.Write(plant_sim_node::ToMessage(c, 0.0));
  }

  const config::Fleet& fleet_;
  const std::map<core::Model, Schedule>& schedules_;
  dds::Writer<msg::TorqueCommand>& writer_;
  std::vector<State> vehicles_;
  std::uint64_t sent_ = 0;
  double seconds_ = 0.0;
};

// The plant node and its client (telemetry reader, command writer) on a domain of their own.
struct Rig {
  std::unique_ptr<dds::Participant> node_participant;
  std::unique_ptr<dds::Participant> client_participant;
  std::unique_ptr<plant_sim_node::PlantSimNode> node;
  std::unique_ptr<dds::Reader<msg::Telemetry>> telemetry;
  std::unique_ptr<dds::Reader<msg::RetargetStatus>> status;
  std::unique_ptr<dds::Writer<msg::TorqueCommand>> commands;
  std::atomic<std::uint64_t> received{0};
  double create_s = 0.0;
  double create_rss_mib = 0.0;
  double discovery_s = 0.0;
  bool matched = false;
};

std::unique_ptr<Rig> MakeRig(const config::Fleet& fleet, const sim::PlantSimSettings& settings, int domain,
                             const std::string& config_dir) {
  auto rig = std::make_unique<Rig>();
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.profiles_file = dds::ProfilesFileIn(config_dir);
  po.name = "bench_plant_sim";
  rig->node_participant = std::make_unique<dds::Participant>(po);
  po.name = "bench_client";
  rig->client_participant = std::make_unique<dds::Participant>(po);
  // The client's endpoints first, so that discovery below times only the plant's writers.
  dds::ReaderOptions<msg::Telemetry> ro;
  Rig* r = rig.get();
  ro.on_sample = [r](const msg::Telemetry&) { r->received.fetch_add(1, std::memory_order_relaxed); };
  rig->telemetry = std::make_unique<dds::Reader<msg::Telemetry>>(*rig->client_participant, ro);
  dds::ReaderOptions<msg::RetargetStatus> so;
  so.on_sample = [](const msg::RetargetStatus&) {};
  rig->status = std::make_unique<dds::Reader<msg::RetargetStatus>>(*rig->client_participant, so);
  rig->commands = std::make_unique<dds::Writer<msg::TorqueCommand>>(*rig->client_participant);

  const double rss0 = RssMiB();
  const Clock::time_point t0 = Clock::now();
  rig->node = std::make_unique<plant_sim_node::PlantSimNode>(*rig->node_participant, fleet, settings);
  const Clock::time_point t1 = Clock::now();
  rig->create_s = Seconds(t1 - t0).count();
  const std::size_t g = settings.telemetry_group_size;
  const int writers = static_cast<int>((fleet.vehicles.size() + g - 1) / g);  // one per group of vehicles
  rig->matched = rig->telemetry->WaitForWriters(writers, std::chrono::seconds(180)) &&
                 rig->commands->WaitForReaders(1, std::chrono::seconds(30));
  rig->discovery_s = Seconds(Clock::now() - t1).count();
  rig->create_rss_mib = RssMiB() - rss0;
  return rig;
}

// CDR serialisation of one Telemetry sample alone, seconds (median of batches).
double SerialiseSeconds() {
  msg::TelemetryPubSubType type;
  msg::Telemetry m;
  m.vehicle_id("v0123");
  m.sim_time(12.35);
  m.state({0.1, 0.2, 0.3, 0.4});
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  std::vector<double> batches;
  for (int b = 0; b < 21; ++b) {
    const Clock::time_point t0 = Clock::now();
    for (int k = 0; k < 2000; ++k) {
      payload.length = 0;
      payload.pos = 0;
      type.serialize(&m, &payload);
    }
    batches.push_back(Seconds(Clock::now() - t0).count() / 2000.0);
  }
  return Median(batches);
}

struct Unpaced {
  std::vector<double> wall, cvode, fill, write, commands, wait, other, client, plant_cpu, process_cpu;
  double steps_per_vehicle = 0.0, restarts_per_vehicle = 0.0, delivered = 0.0;
  std::uint64_t accepted = 0, refused = 0;
};

Unpaced RunUnpaced(Rig& rig, const sim::PlantSimSettings& settings, int seconds, SlewDriver* driver) {
  plant_sim_node::PlantSimNode& node = *rig.node;
  const int steps_per_second = static_cast<int>(std::lround(settings.telemetry_rate_hz));
  if (driver != nullptr) driver->Begin(node.sim_time());
  auto work = [&] {
    long steps = 0, restarts = 0;
    for (std::size_t i = 0; i < node.plant().size(); ++i) {
      steps += node.plant().vehicle(i).statistics().steps;
      restarts += node.plant().vehicle(i).statistics().restarts;
    }
    return std::make_pair(steps, restarts);
  };
  Unpaced out;
  std::pair<long, long> work0{};
  const std::uint64_t published0 = node.counters().telemetry_samples;
  const std::uint64_t received0 = rig.received.load();
  const plant_sim_node::NodeCounters c0 = node.counters();
  for (int second = 0; second <= seconds; ++second) {  // second 0: warm-up
    if (second == 1) work0 = work();
    const plant_sim_node::NodeTimings t0 = node.timings();
    const double client0 = driver != nullptr ? driver->seconds() : 0.0;
    const double thread0 = CpuSeconds(RUSAGE_THREAD), process0 = CpuSeconds();
    const Clock::time_point w0 = Clock::now();
    for (int k = 0; k < steps_per_second; ++k) {
      if (driver != nullptr) driver->Update(node.sim_time());
      node.Step();
    }
    const double wall = Seconds(Clock::now() - w0).count();
    const double thread_cpu = CpuSeconds(RUSAGE_THREAD) - thread0, process_cpu = CpuSeconds() - process0;
    const plant_sim_node::NodeTimings t1 = node.timings();
    if (second == 0) continue;
    const double client = (driver != nullptr ? driver->seconds() : 0.0) - client0;
    out.client.push_back(client);
    out.plant_cpu.push_back(thread_cpu - client);  // the client's command writing runs on this thread too
    out.process_cpu.push_back(process_cpu);
    out.wall.push_back(wall - client);
    out.cvode.push_back(t1.integrate_s - t0.integrate_s);
    out.fill.push_back(t1.fill_s - t0.fill_s);
    out.write.push_back(t1.write_s - t0.write_s);
    out.commands.push_back(t1.commands_s - t0.commands_s);
    out.wait.push_back(t1.publish_wait_s - t0.publish_wait_s);
    // The writes run on the node's publisher thread, in parallel with the rest (the wait for
    // it is on the simulation thread).
    out.other.push_back(out.wall.back() - out.cvode.back() - out.fill.back() - out.commands.back() -
                        out.wait.back());
  }
  const std::pair<long, long> work1 = work();
  const double vs = static_cast<double>(node.plant().size()) * seconds;
  out.steps_per_vehicle = static_cast<double>(work1.first - work0.first) / vs;
  out.restarts_per_vehicle = static_cast<double>(work1.second - work0.second) / vs;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last samples in flight
  const double published = static_cast<double>(node.counters().telemetry_samples - published0);
  out.accepted = node.counters().commands_accepted - c0.commands_accepted;
  out.refused = node.counters().commands_refused - c0.commands_refused;
  out.delivered = published > 0 ? static_cast<double>(rig.received.load() - received0) / published : 0.0;
  return out;
}

void PrintUnpaced(const char* mode, const Unpaced& u, double serialise_s) {
  const double wall = Median(u.wall);
  auto ms = [](const std::vector<double>& v) { return 1e3 * Median(v); };
  auto share = [wall](const std::vector<double>& v) { return 100.0 * Median(v) / wall; };
  std::printf("  %-8s wall %7.1f ms per simulated s (real-time ratio %.3f, worst second %.3f)\n", mode, 1e3 * wall,
              wall, Max(u.wall));
  std::printf("           simulation thread: cvode %7.1f ms (%4.1f %%)  fill %6.1f ms (%4.1f %%)  commands %6.1f ms "
              "(%4.1f %%)  waiting for the publisher %6.1f ms (%4.1f %%)  other %6.1f ms\n",
              ms(u.cvode), share(u.cvode), ms(u.fill), share(u.fill), ms(u.commands), share(u.commands), ms(u.wait),
              share(u.wait), ms(u.other));
  std::printf("           publisher thread:  write %7.1f ms (%4.1f %% of the wall time; of which serialise ~%.1f ms) "
              "| client (writing commands, not the plant) %.1f ms\n",
              ms(u.write), share(u.write), 1e3 * serialise_s, ms(u.client));
  std::printf("           CPU per simulated s: plant thread %.1f ms, whole process %.1f ms (DDS threads and the "
              "client's telemetry reader included)\n",
              ms(u.plant_cpu), ms(u.process_cpu));
  std::printf("           CVODE per vehicle per simulated s: %.1f steps, %.2f restarts; telemetry delivered %.3f; commands "
              "%llu accepted, %llu refused\n",
              u.steps_per_vehicle, u.restarts_per_vehicle, u.delivered, static_cast<unsigned long long>(u.accepted),
              static_cast<unsigned long long>(u.refused));
}

void RunPaced(const config::Fleet& fleet, const std::map<core::Model, Schedule>& schedules,
              sim::PlantSimSettings settings, int domain, const std::string& config_dir, double paced_s) {
  settings.as_fast_as_possible = false;
  std::unique_ptr<Rig> rig = MakeRig(fleet, settings, domain, config_dir);
  if (!rig->matched) {
    std::printf("  paced    discovery incomplete after %.1f s: skipped\n", rig->discovery_s);
    return;
  }
  SlewDriver driver(fleet, schedules, *rig->commands);
  rig->node->Start();
  while (rig->node->counters().telemetry_samples == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  driver.Begin(rig->node->sim_time());
  const double cpu0 = CpuSeconds();
  const Clock::time_point w0 = Clock::now();
  const plant_sim_node::NodeTimings t0 = rig->node->timings();
  const std::uint64_t published0 = rig->node->counters().telemetry_samples, received0 = rig->received.load();
  while (Seconds(Clock::now() - w0).count() < paced_s) {
    driver.Update(rig->node->sim_time());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double wall = Seconds(Clock::now() - w0).count();
  const double cpu = CpuSeconds() - cpu0;
  const double sim_end = rig->node->sim_time();
  const plant_sim_node::NodeTimings t1 = rig->node->timings();
  rig->node->Stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last samples in flight
  const plant_sim_node::NodeCounters c = rig->node->counters();
  const double delivered = static_cast<double>(rig->received.load() - received0) /
                           static_cast<double>(std::max<std::uint64_t>(1, c.telemetry_samples - published0));
  const double expected = std::floor(wall * settings.telemetry_rate_hz * settings.real_time_factor);
  std::printf("  paced    %.1f wall s: simulation reached t = %.2f, %llu late samples of ~%.0f instants, largest lag "
              "%.3f s, lag at the end %.3f s; simulation thread busy %.0f %% of the wall time; process CPU %.0f %% (of one "
              "core), RSS %.0f MiB; %llu commands accepted, %llu refused; telemetry delivered %.3f\n",
              wall, sim_end, static_cast<unsigned long long>(c.late_samples), expected, c.max_lag_s, c.lag_s,
              100.0 * (t1.integrate_s + t1.fill_s + t1.commands_s + t1.publish_wait_s - t0.integrate_s - t0.fill_s -
                       t0.commands_s - t0.publish_wait_s) /
                  wall,
              100.0 * cpu / wall, RssMiB(), static_cast<unsigned long long>(c.commands_accepted),
              static_cast<unsigned long long>(c.commands_refused), delivered);
}

int Main(int argc, char** argv) {
  CLI::App app{"plant simulator at fleet scale: real-time ratio and where the time goes"};
  std::vector<int> sizes{100, 300, 1000};
  int seconds = 10;
  double paced_s = 10.0;
  bool intraprocess = false;
  std::string config_dir = dds::DefaultConfigDir();
  app.add_option("--vehicles", sizes, "fleet sizes")->delimiter(',');
  app.add_option("--seconds", seconds, "simulated seconds measured per mode (unpaced)")->check(CLI::PositiveNumber);
  app.add_option("--paced-seconds", paced_s, "wall seconds of the paced run per size (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--intraprocess", intraprocess, "keep Fast DDS intraprocess delivery (default: off, UDP loopback)");
  app.add_option("--config", config_dir, "config folder (plant_sim.yaml, vehicles.yaml, dds_profiles.xml)");
  std::vector<int> group_sizes;
  app.add_option("--group-sizes", group_sizes,
                 "telemetry.group_size values to compare, each size run with each (default: the shipped one)")
      ->delimiter(',')
      ->check(CLI::Range(1, 64));
  CLI11_PARSE(app, argc, argv);

  if (!intraprocess) {
    eprosima::fastrtps::LibrarySettingsAttributes library;
    library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  }
  sim::PlantSimSettings settings =
      sim::LoadPlantSimSettings(config::Settings::Load(config::ConfigPath(config_dir, "plant_sim.yaml")));
  const config::Fleet shipped = config::LoadFleet(config::ConfigPath(config_dir, settings.fleet_file));
  const std::map<core::Model, Schedule> schedules = SlewSchedules(shipped);
  const double serialise_one_s = SerialiseSeconds();
  std::printf("plant_sim at scale: telemetry %g per time unit, real-time factor %g (shipped plant_sim.yaml), "
              "integrator %s rtol %g; delivery %s; 180 deg slews t_f:",
              settings.telemetry_rate_hz, settings.real_time_factor,
              std::string(sim::MethodName(settings.integrator.method)).c_str(),
              settings.integrator.relative_tolerance, intraprocess ? "intraprocess" : "UDP loopback");
  for (const auto& [model, s] : schedules) {
    std::printf(" %c %.3f (%zu segments)", "ABCD"[static_cast<int>(model)], s.final_time, s.forward.size());
  }
  std::printf("; serialising one Telemetry sample %.2f us\n", 1e6 * serialise_one_s);
  std::fflush(stdout);

  const int domain = test::UniqueDomainId("retarget_bench_plant_sim_scale");
  if (group_sizes.empty()) group_sizes.push_back(static_cast<int>(settings.telemetry_group_size));
  const sim::PlantSimSettings shipped_settings = settings;
  for (int n : sizes) for (int group_size : group_sizes) {
    settings = shipped_settings;
    settings.telemetry_group_size = static_cast<std::size_t>(group_size);
    std::printf("-- N = %d vehicles, telemetry.group_size %d --\n", n, group_size);
    const config::Fleet fleet = MakeFleet(shipped, n);
    sim::PlantSimSettings unpaced_settings = settings;
    unpaced_settings.as_fast_as_possible = true;
    {
      std::unique_ptr<Rig> rig = MakeRig(fleet, unpaced_settings, domain, config_dir);
      std::printf("N = %d: node created in %.2f s, %.1f MiB RSS with discovery (%.1f KiB per vehicle); reader "
                  "matched %d writers in %.2f s%s\n",
                  n, rig->create_s, rig->create_rss_mib, 1024.0 * rig->create_rss_mib / n, rig->telemetry->MatchedWriters(),
                  rig->discovery_s, rig->matched ? "" : " (INCOMPLETE)");
      std::fflush(stdout);
      const double serialise_s = serialise_one_s * n * settings.telemetry_rate_hz;
      PrintUnpaced("idle", RunUnpaced(*rig, unpaced_settings, seconds, nullptr), serialise_s);
      std::fflush(stdout);
      SlewDriver driver(fleet, schedules, *rig->commands);
      PrintUnpaced("slewing", RunUnpaced(*rig, unpaced_settings, seconds, &driver), serialise_s);
      std::fflush(stdout);
    }
    if (paced_s > 0.0) RunPaced(fleet, schedules, settings, domain, config_dir, paced_s);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace retarget

int main(int argc, char** argv) { return retarget::Main(argc, argv); }
