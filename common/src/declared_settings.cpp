#include "retarget/common/declared_settings.hpp"

#include <sstream>

namespace retarget::config {

namespace {

// Each process's settings file declares it: the same meaning, the role's identity.
SettingsScheme& SecurityDir(SettingsScheme& scheme, const std::string& role) {
  return scheme.String("security_dir", "", true,
                       "DDS Security: the folder made by `retarget security init` (a relative path is taken from "
                       "the config folder); the process authenticates as its '" + role +
                           "' identity (docs/SECURITY.md). Empty: no security. --security DIR overrides it.");
}

}  // namespace

// Units: "time unit" is the vehicles' time unit (the paper's nondimensional unit for its
// constants, s for SI ones); "s" is wall-clock seconds.

namespace {

// The fleet file: declared once, here, and part of every process's settings (planner.yaml,
// executor.yaml, plant_sim.yaml), so each process loads the fleet the same way:
// config::LoadFleet(config::ConfigPath(config_dir, fleet_file)), validated as a whole.
SettingsScheme& WithFleetFile(SettingsScheme& scheme) {
  return scheme.String("fleet_file", "vehicles.yaml", false,
                       "Fleet file in the same config directory (vehicle ids, models, mass properties, torque limits, "
                       "initial states). Every process reads its own copy of this setting: give the three files the "
                       "same name, or planner, executor and plant_sim fly different fleets.");
}

}  // namespace

const SettingsScheme& PlannerScheme() {
  static const SettingsScheme scheme = SecurityDir(WithFleetFile(
      SettingsScheme("planner.yaml", "Settings of the planner process (`planner --config DIR` reads DIR/planner.yaml).")
          .Integer("worker_threads", 2, 1, 64, "threads", "Solves that may run at once (requests for different vehicles).")
          .Number("startup_settle_s", 1.0, AtLeast(0), AtMost(60), "s",
                  "Wall time to collect the executor's durable reports before serving requests: they acknowledge "
                  "hand-overs and raise each vehicle's admission floor (docs/PROTOCOL.md).")
          .Number("retransmit_interval_s", 1.0, AtLeast(1e-3), AtMost(3600), "s",
                  "A schedule the executor has not acknowledged yet is published again this often.")
          .Number("planning_lead_time", 0.3, Above(0), AtMost(1e3), "time unit",
                  "A plan from the current state starts this long (simulation time) after the latest telemetry: "
                  "it must cover the telemetry's age, the solve and the schedule's transit.")
          .Number("rest_rate_tolerance", 1e-3, Above(0), AtMost(1e3), "rad/time unit",
                  "A request \"from rest\" is refused while a joint rate exceeds this.")
          .Number("solver.max_solve_time_ms", 2000.0, Above(0), AtMost(3.6e6), "ms", "Wall-time budget of one solve.")
          .Number("solver.boundary_tolerance", 1e-8, AtLeast(1e-11), AtMost(1e-2), "-",
                  "Largest boundary / transversality residual of an optimal plan (the paper reaches 1e-8); at "
                  "least 10 times the planner's integration tolerance (1e-12).")
          .Bool("solver.use_warm_start", true, "Start each solve from the nearest earlier solution of the same vehicle.")
          .Integer("solver.cache_capacity", 128, 0, 100000, "plans",
                   "Solved plans kept for warm starts (least recently used dropped). Each holds its trajectory "
                   "(about 15 kB), so this bounds the planner's memory.")
          .Bool("solver.check_analytic_numerically", false,
                "Models A and B: also solve numerically to check the closed form (costs one solve).")
          .Bool("solver.compare_moving_solves", false,
                "Models C and D: compare a cold solve from a moving state with the independent switching-time "
                "structure search and solve from its schedule where that is faster (a cold solve from a moving state "
                "can land on a local extremal 0.3-16 % slower than the fastest; docs/PLANNER_CONVERGENCE.md). Costs "
                "100-800 ms per such solve, which makes in-flight re-plans arrive after their lead (measured: "
                "e2e.identification's model C case went from 1.01 to 1.06 of the true minimum time), so off here; "
                "on in the library and `retarget plan`.")
          .String("state_dir", "", true,
                  "Folder of the planner's durable state (request journal); empty: a per-user default.")
          .Integer("retention.max_records", 64, 1, 1000000, "records per vehicle",
                   "Requests remembered per vehicle (for duplicates and restarts); the oldest answered ones are "
                   "dropped beyond this.")
          .String("planner_id", "", true,
                  "This planner's name among the planners of the domain (1..64 printable characters, no spaces; "
                  "unique: a second planner with the same id stops). Each vehicle is served by one live planner, "
                  "chosen by rendezvous hash of (planner_id, vehicle id) (docs/PROTOCOL.md, \"Several "
                  "planners\"). Empty: <host name>-<pid>. A fixed id gives a restarted planner its vehicles back.")
          .Number("failover.presence_period_s", 0.25, Above(0), AtMost(60), "s",
                  "The planner publishes its presence (topic retarget/planner_presence) this often.")
          .Number("failover.lease_s", 2.0, Above(0), AtMost(3600), "s",
                  "A planner not heard from within this is taken as gone and its vehicles are taken over; a "
                  "starting planner listens this long (at least) before it serves. More than a few presence "
                  "periods (a lost sample or a slow host must not look like a death).")
          .Number("failover.takeover_delay_s", 2.0, AtLeast(0), AtMost(3600), "s",
                  "A planner that gains a vehicle serves it this long after the membership change, so the "
                  "previous owner's last statuses have arrived (and, when the previous owner is alive, once "
                  "it has finished what it acknowledged). Failover takes lease_s + takeover_delay_s + one solve.")),
      "planner");
  return scheme;
}

const SettingsScheme& ExecutorScheme() {
  static const SettingsScheme scheme = SecurityDir(WithFleetFile(
      SettingsScheme("executor.yaml",
                     "Settings of the executor process (`executor --config DIR` reads DIR/executor.yaml).")
          .Number("lead_time", 0.2, Above(0), AtMost(1e3), "time unit",
                  "Simulation time from the latest telemetry to the first torque of a plan from rest, at least: "
                  "the lead measured on the plant's receipts of recent commands raises it (docs/TIMING.md).")
          .Number("replan_lead_time", 0.3, Above(0), AtMost(1e3), "time unit",
                  "The least lead a re-plan asks of the planner (telemetry age, solve, transit); the measured "
                  "re-plan latency raises it. Keep it >= the planner's planning_lead_time.")
          .Number("max_lead_time", 5.0, Above(0), AtMost(1e3), "time unit",
                  "Ceiling of the measured leads: latencies beyond it are not chased (>= lead_time and "
                  "replan_lead_time).")
          .Number("drift.angle_tolerance_rad", 1e-3, Above(0), AtMost(3.14159), "rad",
                  "Re-plan from the measured state when a joint angle strays this far from the prediction.")
          .Number("drift.rate_tolerance", 1e-2, Above(0), AtMost(1e3), "rad/time unit",
                  "Re-plan from the measured state when a joint rate strays this far from the prediction.")
          .Integer("max_replans", 8, 0, 1000, "re-plans", "Re-plans allowed per request before it is aborted.")
          .Choice("abort_action", "brake", {"brake", "finish_segments", "zero_torque"},
                  "What an abort does to a vehicle mid-manoeuvre. finish_segments: command nothing; the plant "
                  "runs the time-tagged segments it was last sent to their end (rest near the target, open "
                  "loop), then applies zero torque, whether or not the link to it is up. zero_torque: command "
                  "a hold; the torque stops at once and the vehicle coasts at its current rates. brake: where "
                  "the vehicle still moves after an abort that leaves the planner and telemetry usable (re-plan "
                  "limit, refused command), ask the planner for the minimum-time stop and fly it; otherwise, and "
                  "until the stop's command, as finish_segments.")
          .Number("completion.pointing_tolerance_rad", 1e-4, Above(0), AtMost(3.14159), "rad",
                  "Completed when, after the last torque, the pointing error is below this (and the rates below "
                  "completion.rate_tolerance).")
          .Number("completion.rate_tolerance", 1e-4, Above(0), AtMost(1e3), "rad/time unit",
                  "Completed when, after the last torque, both joint rates are below this.")
          .Number("completion.settle_time", 0.05, AtLeast(0), AtMost(1e3), "time unit",
                  "Time allowed after the last torque to meet the completion tolerances before re-planning "
                  "(or aborting).")
          .Number("telemetry_noise.angle_std_rad", 0.0, AtLeast(0), AtMost(1), "rad",
                  "Standard deviation of the noise on each measured joint angle the executor assumes (the "
                  "plant's sensor.angle_noise_std_rad): the drift tolerances are raised to 5 sqrt(2) sigma and "
                  "the completion tolerance to 3 sqrt(2) sigma. 0 = noise-free telemetry.")
          .Number("telemetry_noise.rate_std", 0.0, AtLeast(0), AtMost(1e3), "rad/time unit",
                  "Standard deviation of the noise on each measured joint rate the executor assumes: the drift "
                  "rate tolerance is raised to 5 sqrt(2) sigma, the completion rate tolerance to 3 sigma.")
          .Bool("identification.enabled", true,
                "Identify the vehicle's inertias and torque limits in flight from telemetry and the torques "
                "applied (core/identification.hpp), and re-plan once for the identified vehicle when it is "
                "confidently different from the plan's, instead of chasing drift.")
          .Number("identification.max_relative_std", 2e-3, Above(0), AtMost(1), "",
                  "The estimate is confident when every parameter's estimated relative standard deviation is "
                  "below this.")
          .Number("identification.min_relative_change", 5e-3, Above(0), AtMost(10), "",
                  "Re-plan for the identified vehicle when a confident estimate differs from the vehicle the "
                  "current plan was made for by more than this (relative, and by more than 3 standard "
                  "deviations). Smaller re-plans for smaller errors (each re-plan costs a lead time).")
          .Number("identification.drift_allowance", 10.0, AtLeast(1), AtMost(1e6), "",
                  "While the vehicle is being identified (no confident estimate yet), a drift re-plan waits until "
                  "the drift exceeds this many times the drift tolerances: the identified re-plan then corrects "
                  "the drift and its cause together. 1 = never waits.")
          .Number("telemetry_timeout_s", 0.125, Above(0), AtMost(3600), "s",
                  "Abort when an executing vehicle's telemetry is silent this long and no plant is on the bus "
                  "(its DDS lease expired): 2.5 periods of the plant's 20 Hz telemetry at real-time factor 1.")
          .Number("telemetry_lost_timeout_s", 0.5, Above(0), AtMost(3600), "s",
                  "Abort when the telemetry is silent this long while the plant is still on the bus (a slow host "
                  "or a lossy link; the plant runs its time-tagged segments meanwhile). >= telemetry_timeout_s.")
          .Number("first_telemetry_timeout_s", 5.0, Above(0), AtMost(3600), "s",
                  "A schedule for a vehicle whose telemetry has not been seen yet waits this long.")
          .Number("replan_timeout_s", 5.0, Above(0), AtMost(3600), "s",
                  "Abort when a re-plan is not answered within this time.")
          .Number("prediction_step", 1e-3, AtLeast(1e-6), AtMost(1), "time unit",
                  "RK4 step of the predicted trajectory.")
          .Number("loop_period_s", 0.002, AtLeast(1e-4), AtMost(1), "s", "Period of the executor's loop.")
          .Number("startup_settle_s", 0.5, AtLeast(0), AtMost(60), "s",
                  "Wall time to collect the durable schedules and statuses before acting on them, so the newest "
                  "admission of each vehicle is known before any schedule is started.")
          .Number("schedule_timeout_s", 5.0, Above(0), AtMost(3600), "s",
                  "A request the planner reported planned is aborted when its schedule does not arrive within this.")
          .String("state_dir", "", true,
                  "Folder of the executor's durable state; empty: a per-user default.")
          .Integer("retention.max_records", 64, 8, 1000000, "records per vehicle",
                   "Finished requests remembered per vehicle; the oldest are dropped beyond this.")),
      "executor");
  return scheme;
}

const SettingsScheme& PlantSimScheme() {
  static const SettingsScheme scheme = SecurityDir(WithFleetFile(
      SettingsScheme("plant_sim.yaml",
                     "Plant simulator settings (`plant_sim --config DIR` reads DIR/plant_sim.yaml). The options "
                     "--real-time-factor, --telemetry-rate-hz, --as-fast-as-possible and --duration override "
                     "the keys of the same meaning.")
          .Number("real_time_factor", 1.0, AtLeast(1e-6), AtMost(1e6), "time unit/s",
                  "Simulation time units per wall second. 1 = real time; larger runs faster (tests use 5-50).")
          .Bool("as_fast_as_possible", false,
                "Never sleep: simulation time runs as fast as the CPU allows (benchmarks only: clients cannot "
                "then time-tag commands against telemetry).")
          .Number("telemetry.rate_hz", 20.0, AtLeast(1e-3), AtMost(1e4), "1/time unit",
                  "Telemetry samples per simulation time unit, every vehicle (20 = every 0.05 time unit). The "
                  "executor's telemetry_timeout_s (2.5 periods at real time) assumes 20.")
          .Integer("telemetry.group_size", 8, 1, 64, "vehicles",
                   "Vehicles per telemetry batch: one DDS sample (and writer) per group of this many vehicles and "
                   "instant, instead of one per vehicle. 8 samples (~1.3 kB) fit one Ethernet frame, so a lost "
                   "packet costs at most 8 vehicles one sample; 1 is one sample per vehicle.")
          .Number("sensor.angle_noise_std_rad", 0.0, AtLeast(0), AtMost(1), "rad",
                  "Simulated sensor: standard deviation of the Gaussian noise added to every published joint angle "
                  "(telemetry state x1, x3; a locked joint's is published as simulated). Only the telemetry is "
                  "noisy: the integrated (true) state is not. 0 = none.")
          .Number("sensor.rate_noise_std", 0.0, AtLeast(0), AtMost(1e3), "rad/time unit",
                  "Simulated sensor: standard deviation of the Gaussian noise added to every published joint rate "
                  "(x2, x4). 0 = none.")
          .Number("sensor.angle_bias_rad", 0.0, AtLeast(-1), AtMost(1), "rad",
                  "Simulated sensor: constant bias added to every published joint angle.")
          .Number("sensor.rate_bias", 0.0, AtLeast(-1e3), AtMost(1e3), "rad/time unit",
                  "Simulated sensor: constant bias added to every published joint rate.")
          .Integer("sensor.seed", 1, 0, 2147483647, "-",
                   "Seed of the sensor noise: a run with the same seed, fleet and telemetry instants publishes the "
                   "same noise (each vehicle has its own stream, made from the seed and its id).")
          .Number("actuators.joint1_torque_scale", 1.0, Above(0), AtMost(1), "-",
                  "Simulated weak actuator: the shoulder (u1) delivers this fraction of the commanded torque. "
                  "Telemetry's applied_u still says what was commanded. 1 = nominal.")
          .Number("actuators.joint2_torque_scale", 1.0, Above(0), AtMost(1), "-",
                  "Simulated weak actuator: the elbow (u2; model D: the torque on link 2) delivers this fraction "
                  "of the commanded torque. 1 = nominal.")
          .Choice("actuators.stuck_joint", "none", {"none", "1", "2"},
                  "Simulated stuck actuator: this joint (1 shoulder, 2 elbow) delivers no torque at all, whatever "
                  "is commanded. A locked joint (model A's elbow, B's shoulder) is held by its lock either way.")
          .Choice("integrator.method", "adams", {"adams", "bdf"},
                  "adams: Adams-Moulton with fixed-point iteration (non-stiff; the right choice here). bdf: BDF "
                  "with Newton, dense linear solver and the analytic Jacobian (cross-check).")
          .Number("integrator.relative_tolerance", 1e-11, AtLeast(1e-15), AtMost(1e-2), "-",
                  "CVODE relative tolerance; 1e-11 keeps the analytic slews of models A and B within 1e-9.")
          .Number("integrator.absolute_tolerance", 1e-12, AtLeast(1e-300), AtMost(1), "rad, rad/time unit",
                  "CVODE absolute tolerance on every state.")
          .Integer("integrator.max_steps_per_advance", 1000000, 1, 2147483647, "steps",
                   "Internal steps allowed in one advance between two stops before the vehicle is faulted.")
          .Number("integrator.max_step_size", 0.0, AtLeast(0), kNoUpperBound, "time unit",
                  "Largest internal step; 0 lets CVODE choose.")
          .Integer("commands.max_segments", 64, 1, 64, "segments",
                   "Segments in one TorqueCommand; more are refused (the IDL bounds the sequence to 64).")
          .Number("commands.max_horizon", 10000.0, Above(0), kNoUpperBound, "time unit",
                  "A command whose last segment ends later than now + max_horizon is refused: it was almost "
                  "certainly written in another time base (e.g. wall-clock seconds).")
          .Number("run.duration_s", 0.0, AtLeast(0), kNoUpperBound, "s",
                  "Wall seconds after which the process exits by itself; 0 = until SIGINT/SIGTERM.")),
      "plant_sim");
  return scheme;
}

std::vector<const SettingsScheme*> AllSchemes() { return {&PlannerScheme(), &ExecutorScheme(), &PlantSimScheme()}; }

const SettingsScheme* SchemeOf(const std::string& file_name) {
  for (const SettingsScheme* s : AllSchemes()) {
    if (s->file_name() == file_name) return s;
  }
  return nullptr;
}

std::string SettingsReference() {
  std::ostringstream out;
  out << "# Settings reference\n\n"
      << "Generated from the declarations in `common/src/declared_settings.cpp` (the single source of every\n"
      << "setting's default, bounds, unit and description) by `build/common/retarget_settings_reference`;\n"
      << "the test `common.declared_settings` fails when this file is out of date. A key that is not listed\n"
      << "here is an error, naming file, line and key. Ranges: `[a, b]` includes its ends, `(a, b]` does not\n"
      << "include a. \"time unit\" is the vehicles' time unit; \"s\" is wall-clock seconds.\n\n"
      << "The fleet file (`vehicles.yaml`) has its own fixed format, documented in\n"
      << "`common/include/retarget/common/config.hpp` (LoadFleet) and in the file itself.\n";
  for (const SettingsScheme* s : AllSchemes()) out << "\n" << s->Reference();
  return out.str();
}

}  // namespace retarget::config
