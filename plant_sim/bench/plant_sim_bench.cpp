// retarget_bench_plant_sim: the plant simulator running as fast as it can (issue 2, "Must
// show"). Figures are counters of each benchmark:
//   sim_per_wall   simulated time units per wall second (the real-time factor achievable);
//                  wall time, so a loaded machine lowers it (compare the CPU column)
//   samples/s      telemetry samples produced (vehicles x samples) per wall second
// Every run samples telemetry at 100 per simulated time unit (every 0.01), as the node does.
//
//   OneVehicle/<model>/<commanded>   one VehicleSimulator, DDS-free
//   Fleet/100/<commanded>            100 vehicles (25 of each model), DDS-free PlantSimulation
//                                    with a TelemetrySample built per vehicle and sample
//   FleetOverDds/<n>/<subscriber>    the plant_sim node itself (PlantSimNode::Step(), as fast as
//                                    possible, free tumbling), telemetry published over DDS with no
//                                    reader (0) or to a reader on another participant of this
//                                    process (1; `delivered` = fraction received). Needs the DDS build.
// commanded = 1: from rest, a new full-torque command every 0.7 time units, each torque opposing
// its joint's rate (CVODE restarts at every command); 0: free tumbling from a non-zero initial
// rate, no command.
//
//   <build>/plant_sim/retarget_bench_plant_sim [--benchmark_filter=Fleet]
#include "retarget/sim/plant_simulation.hpp"

#ifdef RETARGET_BENCH_WITH_DDS
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/test/domain_id.hpp"
#endif

#include <benchmark/benchmark.h>

#include <chrono>
#include <optional>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace retarget::sim {
namespace {

constexpr double kSampleRate = 100.0;   // telemetry samples per time unit
constexpr double kSpan = 1.0;           // simulated time per benchmark iteration
constexpr double kSwitchPeriod = 0.7;   // commanded torque switches
constexpr int kSamplesPerCommand = 70;  // a new command every kSwitchPeriod

core::Vehicle VehicleOf(core::Model model) {
  core::Vehicle v;
  v.model = model;
  return v;
}

core::Model ModelOf(int index) { return static_cast<core::Model>(index % 4); }

// A tumbling state (free joint(s) moving), slightly different per vehicle.
core::State InitialState(core::Model model, int index) {
  const double d = 0.01 * index;
  switch (model) {
    case core::Model::A: return core::State(d, 0.8 + d, 0.3, 0.0);
    case core::Model::B: return core::State(0.0, 0.0, 0.3 + d, 0.8 + d);
    case core::Model::C:
    case core::Model::D: break;
  }
  return core::State(0.1 + d, 0.8, 0.5, -1.2 + d);
}

// One full-torque segment of kSwitchPeriod from `start`, each torque opposing its joint's
// rate (bang-bang rate damping): a new command, and a CVODE restart, every kSwitchPeriod, and
// the rates stay in a bounded limit cycle so the load does not drift with the run length.
std::vector<Segment> DampingTorques(const core::State& x, double start) {
  const double u1 = x(1) > 0.0 ? -1.0 : 1.0;
  const double u2 = x(3) > 0.0 ? -1.0 : 1.0;
  return {{start, start + kSwitchPeriod, u1, u2}};
}

void SetCounters(benchmark::State& state, double vehicles) {
  const double simulated = static_cast<double>(state.iterations()) * kSpan;
  state.counters["sim_per_wall"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["samples/s"] =
      benchmark::Counter(simulated * kSampleRate * vehicles, benchmark::Counter::kIsRate);
}

void OneVehicle(benchmark::State& state) {
  const core::Model model = static_cast<core::Model>(state.range(0));
  const bool commanded = state.range(1) != 0;
  VehicleSimulator sim("v", VehicleOf(model), commanded ? core::State::Zero() : InitialState(model, 0));
  std::uint64_t sample = 0, command_id = 0;
  for (auto _ : state) {
    for (int k = 0; k < static_cast<int>(kSpan * kSampleRate); ++k) {
      if (commanded && sample % kSamplesPerCommand == 0) {
        sim.ApplyCommand(++command_id, DampingTorques(sim.state(), sim.time()));
      }
      sim.AdvanceTo(static_cast<double>(++sample) / kSampleRate);
      benchmark::DoNotOptimize(sim.state());
      benchmark::DoNotOptimize(sim.holding_torque());
    }
  }
  SetCounters(state, 1.0);
  const IntegratorStatistics s = sim.statistics();
  state.counters["steps/time"] = static_cast<double>(s.steps) / sim.time();
  state.counters["max|rate|"] = std::max(std::abs(sim.state()(1)), std::abs(sim.state()(3)));
}
BENCHMARK(OneVehicle)
    ->ArgNames({"model", "commanded"})
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();  // rates per wall second

void Fleet(benchmark::State& state) {
  const int vehicles = static_cast<int>(state.range(0));
  const bool commanded = state.range(1) != 0;
  PlantSimulation plant;
  for (int i = 0; i < vehicles; ++i) {
    plant.AddVehicle("v" + std::to_string(i), VehicleOf(ModelOf(i)),
                     commanded ? core::State::Zero() : InitialState(ModelOf(i), i));
  }
  std::uint64_t sample = 0, command_id = 0;
  for (auto _ : state) {
    for (int k = 0; k < static_cast<int>(kSpan * kSampleRate); ++k) {
      if (commanded && sample % kSamplesPerCommand == 0) {
        const double start = plant.vehicle(0).time();
        ++command_id;
        for (int i = 0; i < vehicles; ++i) {
          Command c;
          c.vehicle_id = "v" + std::to_string(i);
          c.command_id = command_id;
          c.target = core::Target{1.0, 100.0};
          c.segments = DampingTorques(plant.vehicle(static_cast<std::size_t>(i)).state(), start);
          plant.HandleCommand(c, start);
        }
      }
      plant.AdvanceTo(static_cast<double>(++sample) / kSampleRate);
      for (std::size_t i = 0; i < plant.size(); ++i) benchmark::DoNotOptimize(plant.Sample(i));
    }
  }
  SetCounters(state, vehicles);
}
BENCHMARK(Fleet)
    ->ArgNames({"vehicles", "commanded"})
    ->ArgsProduct({{100}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

#ifdef RETARGET_BENCH_WITH_DDS
// The node itself: Step() = drain commands, advance every vehicle one sample, publish.
void FleetOverDds(benchmark::State& state) {
  const int vehicles = static_cast<int>(state.range(0));
  const bool subscribed = state.range(1) != 0;
  const int domain = test::UniqueDomainId("retarget_bench_plant_sim");
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "bench_plant_sim";
  dds::Participant node_participant(po);
  po.name = "bench_subscriber";
  dds::Participant subscriber_participant(po);

  config::Fleet fleet;
  for (int i = 0; i < vehicles; ++i) {
    config::VehicleConfig v;
    v.id = "v" + std::to_string(i);
    v.vehicle = VehicleOf(ModelOf(i));
    v.initial_state = InitialState(ModelOf(i), i);
    fleet.vehicles.push_back(v);
  }
  PlantSimSettings settings;
  settings.as_fast_as_possible = true;
  settings.telemetry_rate_hz = kSampleRate;
  plant_sim_node::PlantSimNode node(node_participant, fleet, settings);
  dds::ReaderOptions<msg::Telemetry> reader_options;
  reader_options.queue_capacity = 1 << 20;
  std::optional<dds::Reader<msg::Telemetry>> subscriber;
  if (subscribed) {
    subscriber.emplace(subscriber_participant, reader_options);
    if (!subscriber->WaitForWriters(1, std::chrono::seconds(10))) state.SkipWithError("subscriber did not match");
  }
  std::uint64_t received = 0;
  for (auto _ : state) {
    for (int k = 0; k < static_cast<int>(kSpan * kSampleRate); ++k) node.Step();
    if (subscriber) received += subscriber->TakeAll().size();
  }
  SetCounters(state, vehicles);
  const double published = static_cast<double>(node.counters().telemetry_samples);
  if (subscriber) state.counters["delivered"] = published > 0 ? static_cast<double>(received) / published : 0.0;
}
BENCHMARK(FleetOverDds)
    ->ArgNames({"vehicles", "subscriber"})
    ->ArgsProduct({{1, 100}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif

}  // namespace
}  // namespace retarget::sim

BENCHMARK_MAIN();
