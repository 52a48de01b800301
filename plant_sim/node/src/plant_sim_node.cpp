#include "retarget/plant_sim_node/plant_sim_node.hpp"

#include "retarget/common/log.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/dds/process.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace retarget::plant_sim_node {
namespace {

using Clock = std::chrono::steady_clock;
using Seconds = std::chrono::duration<double>;

constexpr auto kMaxWait = std::chrono::milliseconds(50);
constexpr auto kBehindReportInterval = std::chrono::seconds(10);

std::uint64_t Nanoseconds(Clock::duration d) {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(d).count());
}

sim::PlantSimulation BuildPlant(const config::Fleet& fleet, const sim::PlantSimSettings& settings) {
  if (fleet.vehicles.empty()) throw std::invalid_argument("plant_sim: the fleet has no vehicles");
  sim::PlantSimulation plant(settings.integrator, settings.limits, settings.faults);
  for (const config::VehicleConfig& v : fleet.vehicles) plant.AddVehicle(v.id, v.vehicle, v.initial_state);
  const sim::SensorNoise& n = settings.faults.sensor;
  if (n.any()) {
    log::Warn("simulated sensor noise on every vehicle: telemetry angles +{:g} rad bias, {:g} rad std; rates +{:g} "
              "bias, {:g} std (rad/time unit); seed {}. Telemetry's state and pointing_error_rad are measured, not true",
              n.angle_bias_rad, n.angle_std_rad, n.rate_bias, n.rate_std, n.seed);
  }
  const sim::ActuatorFaults& a = settings.faults.actuators;
  if (a.any()) {
    log::Warn("simulated actuator faults on every vehicle: joint 1 delivers {:g} x, joint 2 {:g} x the commanded "
              "torque; stuck joint: {}",
              a.torque_scale[0], a.torque_scale[1], sim::JointName(a.stuck_joint));
  }
  return plant;
}

dds::ReaderOptions<msg::TorqueCommand> CommandReaderOptions(
    std::function<void(const msg::TorqueCommand&, const std::string&)> on_invalid) {
  dds::ReaderOptions<msg::TorqueCommand> options;
  options.receive_durable_history = false;  // never a previous run's command (see the header)
  options.on_invalid = std::move(on_invalid);
  return options;
}

// Deadline the telemetry_reader profile requests (config/dds_profiles.xml). DDS matches a
// writer only if it offers at most what the reader requests, so the plant never offers more.
constexpr double kReaderProfileDeadlineS = 0.25;

dds::WriterOptions TelemetryWriterOptions(const sim::PlantSimSettings& settings) {
  dds::WriterOptions options;
  if (!settings.as_fast_as_possible) {
    const double wall_period_s = 1.0 / (settings.telemetry_rate_hz * settings.real_time_factor);
    options.deadline_s = std::min(1.5 * wall_period_s, kReaderProfileDeadlineS);
    if (wall_period_s > kReaderProfileDeadlineS) {
      log::Warn("telemetry every {:g} wall seconds is slower than the {:g} s deadline readers request: they will "
                "report telemetry lost",
                wall_period_s, kReaderProfileDeadlineS);
    }
  }
  return options;
}

std::string Fixed(double value) {
  std::ostringstream out;
  out.precision(15);
  out << value;
  return out.str();
}

msg::CommandRefusal ToMessage(sim::CommandRefusal r) {
  switch (r) {
    case sim::CommandRefusal::kNone: return msg::CommandRefusal::REFUSAL_NONE;
    case sim::CommandRefusal::kUnknownVehicle: return msg::CommandRefusal::REFUSAL_UNKNOWN_VEHICLE;
    case sim::CommandRefusal::kVehicleFaulted: return msg::CommandRefusal::REFUSAL_VEHICLE_FAULTED;
    case sim::CommandRefusal::kBadTarget: return msg::CommandRefusal::REFUSAL_BAD_TARGET;
    case sim::CommandRefusal::kNoSegments: return msg::CommandRefusal::REFUSAL_NO_SEGMENTS;
    case sim::CommandRefusal::kTooManySegments: return msg::CommandRefusal::REFUSAL_TOO_MANY_SEGMENTS;
    case sim::CommandRefusal::kNotFinite: return msg::CommandRefusal::REFUSAL_NOT_FINITE;
    case sim::CommandRefusal::kTorqueBeyondLimit: return msg::CommandRefusal::REFUSAL_TORQUE_BEYOND_LIMIT;
    case sim::CommandRefusal::kEmptySegment: return msg::CommandRefusal::REFUSAL_EMPTY_SEGMENT;
    case sim::CommandRefusal::kOverlap: return msg::CommandRefusal::REFUSAL_OVERLAP;
    case sim::CommandRefusal::kStartInPast: return msg::CommandRefusal::REFUSAL_START_IN_PAST;
    case sim::CommandRefusal::kBeyondHorizon: return msg::CommandRefusal::REFUSAL_BEYOND_HORIZON;
  }
  return msg::CommandRefusal::REFUSAL_NONE;
}

}  // namespace

sim::Command FromMessage(const msg::TorqueCommand& m) {
  sim::Command c;
  c.vehicle_id = m.vehicle_id().to_string();
  c.command_id = m.command_id();
  c.request_id = m.request_id();
  c.target = core::Target{m.target_angle_rad(), m.target_distance()};
  c.hold = m.hold();
  c.segments = dds::SegmentsOf(m);
  return c;
}

msg::TorqueCommand ToMessage(const sim::Command& c, double stamp_s) {
  msg::TorqueCommand m;
  m.vehicle_id(c.vehicle_id);
  m.command_id(c.command_id);
  m.request_id(c.request_id);
  m.stamp_s(stamp_s);
  m.target_angle_rad(c.target.angle_rad);
  m.target_distance(c.target.distance);
  m.hold(c.hold);
  dds::SetSegments(m, c.segments);
  return m;
}

msg::Telemetry ToMessage(const sim::TelemetrySample& s, double stamp_s) {
  msg::Telemetry m;
  m.vehicle_id(s.vehicle_id);
  m.sim_time(s.sim_time);
  m.stamp_s(stamp_s);
  m.model(dds::ToMessage(s.model));
  m.state(dds::ToArray(s.state));
  m.applied_u({s.applied_u(0), s.applied_u(1)});
  m.holding_torque({s.holding_torque[0], s.holding_torque[1]});
  m.holding_torque_exceeds_limit(s.holding_torque_exceeds_limit);
  m.active_command_id(s.active_command_id);
  m.active_request_id(s.active_request_id);
  m.target_angle_rad(s.target.angle_rad);
  m.target_distance(s.target.distance);
  m.pointing_error_rad(s.pointing_error_rad);
  return m;
}

PlantSimNode::PlantSimNode(dds::Participant& participant, const config::Fleet& fleet,
                           const sim::PlantSimSettings& settings)
    : settings_(settings),
      plant_(BuildPlant(fleet, settings)),
      commands_(participant, CommandReaderOptions([this](const msg::TorqueCommand& c, const std::string& problem) {
                  invalid_commands_.Push(InvalidCommand{c, problem});
                })),
      status_(participant) {
  if (!(settings.telemetry_rate_hz > 0.0 && std::isfinite(settings.telemetry_rate_hz))) {
    throw std::invalid_argument("plant_sim: telemetry rate must be finite and > 0");
  }
  if (!(settings.real_time_factor > 0.0 && std::isfinite(settings.real_time_factor))) {
    throw std::invalid_argument("plant_sim: real-time factor must be finite and > 0");
  }
  const dds::WriterOptions telemetry_options = TelemetryWriterOptions(settings);
  if (settings.telemetry_group_size < 1 || settings.telemetry_group_size > dds::kMaxTelemetryBatch) {
    throw std::invalid_argument("plant_sim: telemetry group size must be in [1, " +
                                std::to_string(dds::kMaxTelemetryBatch) + "]");
  }
  group_size_ = settings.telemetry_group_size;
  const std::size_t groups = (plant_.size() + group_size_ - 1) / group_size_;
  telemetry_.reserve(groups);
  for (std::size_t g = 0; g < groups; ++g) {
    telemetry_.emplace_back(participant, telemetry_options);
    group_ids_.push_back(plant_.vehicle(g * group_size_).id());
  }
  publisher_ = std::thread([this] { PublishLoop(); });
  if (const char* delay = std::getenv("RETARGET_FAULT_COMMAND_DELAY_S"); delay && *delay) {
    fault_command_delay_s_ = std::max(0.0, std::strtod(delay, nullptr));
    log::Warn("fault injection: every command is held {:g} s before it is handled", fault_command_delay_s_);
  }
}

void PlantSimNode::Receive(const msg::TorqueCommand& command, double sim_now) {
  if (fault_command_delay_s_ <= 0.0) return ApplyCommand(command, sim_now);
  delayed_commands_.emplace_back(Clock::now() + std::chrono::duration_cast<Clock::duration>(Seconds(fault_command_delay_s_)),
                                 command);
}

void PlantSimNode::ApplyDueCommands(double sim_now) {
  while (!delayed_commands_.empty() && delayed_commands_.front().first <= Clock::now()) {
    const msg::TorqueCommand command = delayed_commands_.front().second;
    delayed_commands_.pop_front();
    ApplyCommand(command, sim_now);
  }
}

PlantSimNode::~PlantSimNode() {
  Stop();
  {
    std::lock_guard<std::mutex> lock(publish_mutex_);
    publisher_stop_ = true;
  }
  publish_cv_.notify_all();
  publisher_.join();  // after writing what was handed off
}

void PlantSimNode::PublishLoop() {
  Batch writing;
  std::unique_lock<std::mutex> lock(publish_mutex_);
  while (true) {
    publish_cv_.wait(lock, [this] { return queued_full_ || publisher_stop_; });
    if (!queued_full_) return;  // stopping, nothing left
    std::swap(writing, queued_);
    queued_full_ = false;
    publisher_busy_ = true;
    publish_cv_.notify_all();
    lock.unlock();
    const Clock::time_point start = Clock::now();
    // The messages are in vehicle order: each run of one group's vehicles is its batch.
    for (std::size_t k = 0; k < writing.vehicles.size();) {
      const std::size_t group = writing.vehicles[k] / group_size_;
      std::size_t end = k + 1;
      while (end < writing.vehicles.size() && writing.vehicles[end] / group_size_ == group) ++end;
      if (telemetry_[group].WriteBatch(group_ids_[group], &writing.messages[k], end - k)) {
        telemetry_samples_ += end - k;
        ++telemetry_batches_;
      }
      k = end;
    }
    write_ns_ += Nanoseconds(Clock::now() - start);
    lock.lock();
    publisher_busy_ = false;
    publish_cv_.notify_all();
  }
}

void PlantSimNode::HandOff() {
  const Clock::time_point start = Clock::now();
  std::unique_lock<std::mutex> lock(publish_mutex_);
  publish_cv_.wait(lock, [this] { return !queued_full_; });
  publish_wait_ns_ += Nanoseconds(Clock::now() - start);
  std::swap(filling_, queued_);
  queued_full_ = true;
  publish_cv_.notify_all();
}

void PlantSimNode::FlushTelemetry() {
  std::unique_lock<std::mutex> lock(publish_mutex_);
  publish_cv_.wait(lock, [this] { return !queued_full_ && !publisher_busy_; });
}

void PlantSimNode::Start() {
  if (thread_.joinable()) return;
  stop_requested_ = false;
  thread_ = std::thread([this] {
    try {
      Run([this] { return !stop_requested_.load(); });
    } catch (const std::exception& e) {
      log::Error("loop stopped on an error: {}", e.what());
      failed_ = true;
      dds::RequestShutdown();
    }
  });
}

void PlantSimNode::Stop() {
  stop_requested_ = true;
  if (thread_.joinable()) thread_.join();
  FlushTelemetry();
}

NodeCounters PlantSimNode::counters() const {
  NodeCounters c;
  c.telemetry_samples = telemetry_samples_.load();
  c.telemetry_batches = telemetry_batches_.load();
  c.commands_accepted = commands_accepted_.load();
  c.commands_refused = commands_refused_.load();
  c.late_samples = late_samples_.load();
  c.vehicle_faults = vehicle_faults_.load();
  c.lag_s = lag_s_.load();
  c.max_lag_s = max_lag_s_.load();
  return c;
}

NodeTimings PlantSimNode::timings() const {
  NodeTimings t;
  t.integrate_s = 1e-9 * static_cast<double>(integrate_ns_.load());
  t.fill_s = 1e-9 * static_cast<double>(fill_ns_.load());
  t.write_s = 1e-9 * static_cast<double>(write_ns_.load());
  t.commands_s = 1e-9 * static_cast<double>(commands_ns_.load());
  t.publish_wait_s = 1e-9 * static_cast<double>(publish_wait_ns_.load());
  t.steps = steps_.load();
  return t;
}

void PlantSimNode::Run(const std::function<bool()>& keep_running) {
  const double rate = settings_.telemetry_rate_hz;
  const double rtf = settings_.real_time_factor;
  const bool paced = !settings_.as_fast_as_possible;
  const double wall_period_s = 1.0 / (rate * rtf);
  AdvanceAndPublish(0.0);
  log::Info("ready: {} vehicles, telemetry {:g} per time unit, {}", plant_.size(), rate,
            paced ? "real-time factor " + Fixed(rtf) : std::string("as fast as possible"));

  const Clock::time_point wall_start = Clock::now();
  // Falling behind real time: reported when a sample is more than a period late, then at most
  // every kBehindReportInterval while it stays behind, and once when it has caught up.
  bool behind = false;
  Clock::time_point next_behind_report = wall_start;
  while (keep_running()) {
    const double next_time = static_cast<double>(sample_index_ + 1) / rate;
    if (!paced) {
      TakeCommands(sim_time_.load());
    } else {
      const Clock::time_point due =
          wall_start + std::chrono::duration_cast<Clock::duration>(Seconds(next_time / rtf));
      for (Clock::time_point now = Clock::now(); now < due; now = Clock::now()) {
        if (!keep_running()) return;
        TakeCommands(sim_time_.load(), /*take_valid=*/false);
        // The simulation time a wall instant stands for, within the current step.
        auto sim_at = [&] {
          return std::clamp(Seconds(Clock::now() - wall_start).count() * rtf, sim_time_.load(), next_time);
        };
        ApplyDueCommands(sim_at());
        auto wait = std::min<Clock::duration>(due - now, kMaxWait);
        if (!delayed_commands_.empty()) {
          wait = std::max<Clock::duration>(Clock::duration::zero(),
                                           std::min<Clock::duration>(wait, delayed_commands_.front().first - now));
        }
        if (std::optional<msg::TorqueCommand> c = commands_.WaitFor(wait)) {
          const Clock::time_point start = Clock::now();
          Receive(*c, sim_at());
          commands_ns_ += Nanoseconds(Clock::now() - start);
        }
      }
      // Behind real time the wait above does not run: take the commands here (at the sample
      // instant being computed, the earliest the plant can still honour), so they are never
      // starved while the plant catches up.
      TakeCommands(next_time);
      const Clock::time_point now = Clock::now();
      const double lag_s = std::max(0.0, Seconds(now - due).count());
      lag_s_ = lag_s;
      if (lag_s > max_lag_s_.load()) max_lag_s_ = lag_s;
      if (lag_s > wall_period_s) {
        ++late_samples_;
        if (!behind || now >= next_behind_report) {
          log::Warn("behind real time: sample at t = {:.3f} computed {:.3f} s late ({:.1f} periods; {} late samples "
                    "so far, largest lag {:.3f} s); {} vehicles, {:.0f} % of the last step in CVODE",
                    next_time, lag_s, lag_s / wall_period_s, late_samples_.load(), max_lag_s_.load(), plant_.size(),
                    IntegrateShare());
          next_behind_report = now + kBehindReportInterval;
        }
        behind = true;
      } else if (behind && lag_s < 0.5 * wall_period_s) {
        log::Info("back on real time at t = {:.3f} ({} late samples so far, largest lag {:.3f} s)", next_time,
                  late_samples_.load(), max_lag_s_.load());
        behind = false;
      }
    }
    ++sample_index_;
    AdvanceAndPublish(next_time);
  }
}

double PlantSimNode::Step() {
  TakeCommands(sim_time_.load());
  ++sample_index_;
  const double next_time = static_cast<double>(sample_index_) / settings_.telemetry_rate_hz;
  AdvanceAndPublish(next_time);
  return next_time;
}

void PlantSimNode::TakeCommands(double sim_now, bool take_valid) {
  const Clock::time_point start = Clock::now();
  RefuseInvalidCommands();
  ApplyDueCommands(sim_now);
  if (take_valid) {
    for (const msg::TorqueCommand& c : commands_.TakeAll()) Receive(c, sim_now);
  }
  commands_ns_ += Nanoseconds(Clock::now() - start);
}

double PlantSimNode::IntegrateShare() const {
  const double total = last_step_s_.load();
  return total > 0.0 ? 100.0 * last_integrate_s_.load() / total : 0.0;
}

void PlantSimNode::ApplyCommand(const msg::TorqueCommand& m, double sim_now) {
  const sim::Command command = FromMessage(m);
  // Pointing error of the vehicle's true state to the command's target, for the status (no
  // sensor noise: the telemetry's noise stream must not depend on command timing); 0 if unknown.
  auto pointing_error = [&]() {
    const std::size_t index = plant_.IndexOf(command.vehicle_id);
    if (index >= plant_.size() || plant_.faulted(index)) return 0.0;
    const double error = core::PointingError(command.target, plant_.vehicle(index).state());
    return std::isfinite(error) ? error : 0.0;
  };
  const std::string label = "command " + std::to_string(command.command_id);
  const sim::CommandOutcome outcome = plant_.HandleCommand(command, sim_now);
  if (outcome.accepted()) {
    ++commands_accepted_;
    PublishStatus(command.vehicle_id, command.request_id, command.command_id,
                  msg::RetargetState::COMMAND_ACCEPTED, label + " " + outcome.reason, pointing_error(),
                  msg::CommandRefusal::REFUSAL_NONE, sim_now);
    return;
  }
  ++commands_refused_;
  const std::string reason = label + " refused (" + std::string(sim::CommandRefusalName(outcome.refusal)) +
                             "): " + outcome.reason;
  log::Warn("{}: {}", command.vehicle_id, reason);
  PublishStatus(command.vehicle_id, command.request_id, command.command_id, msg::RetargetState::COMMAND_REFUSED,
                reason, pointing_error(), ToMessage(outcome.refusal), sim_now);
}

void PlantSimNode::RefuseInvalidCommands() {
  for (const InvalidCommand& bad : invalid_commands_.PopAll()) {
    const msg::TorqueCommand& m = bad.command;
    // The vehicle id first (cut on receipt, empty, unprintable: the reason says "vehicle id ...").
    const bool id_problem = bad.problem.rfind("vehicle id", 0) == 0;
    msg::CommandRefusal kind = id_problem ? msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID : dds::CommandProblem(m).first;
    if (kind != msg::CommandRefusal::REFUSAL_NONE && kind != msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID) {
      // A segment or target the plant's own checks refuse as well, with the same kind and a
      // more precise reason (the limit, the times): they answer it (the command fuzzer checks
      // that they refuse every command CommandProblem refuses).
      ApplyCommand(m, sim_time_.load());
      continue;
    }
    if (kind == msg::CommandRefusal::REFUSAL_NONE) kind = msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID;
    ++commands_refused_;
    const std::string vehicle_id(m.vehicle_id());
    const std::string reason = "command " + std::to_string(m.command_id()) + " refused (" +
                               std::string(dds::ToString(kind)) + "): " + bad.problem;
    if (!config::VehicleIdProblem(vehicle_id).empty()) {
      // Every reader drops a status keyed by an empty or unprintable id: logged and counted only.
      log::Warn("not answered (no reader takes a status for this vehicle id): '{}': {}", vehicle_id, reason);
      continue;
    }
    log::Warn("{}: {}", vehicle_id, reason);
    PublishStatus(vehicle_id, m.request_id(), m.command_id(), msg::RetargetState::COMMAND_REFUSED, reason, 0.0, kind);
  }
}

void PlantSimNode::AdvanceAndPublish(double time) {
  const Clock::time_point start = Clock::now();
  const std::vector<sim::VehicleFault> faults = plant_.AdvanceTo(time);
  const Clock::time_point integrated = Clock::now();
  for (const sim::VehicleFault& f : faults) {
    ++vehicle_faults_;
    const std::size_t index = plant_.IndexOf(f.vehicle_id);
    const std::uint64_t command_id = plant_.vehicle(index).active_command_id();
    log::Error("{}: integration failed, vehicle stopped: {}", f.vehicle_id, f.reason);
    PublishStatus(f.vehicle_id, 0, command_id, msg::RetargetState::COMMAND_REFUSED,
                  "integration failed, vehicle stopped: " + f.reason, 0.0, msg::CommandRefusal::REFUSAL_VEHICLE_FAULTED);
  }
  // Filled here, written by the publisher thread (PublishLoop).
  const Clock::time_point fill_start = Clock::now();
  const double stamp = dds::WallClockSeconds();
  filling_.messages.resize(plant_.size());
  filling_.vehicles.clear();
  for (std::size_t i = 0; i < plant_.size(); ++i) {
    if (plant_.faulted(i)) continue;
    filling_.messages[filling_.vehicles.size()] = ToMessage(plant_.Sample(i), stamp);
    filling_.vehicles.push_back(i);
  }
  filling_.messages.resize(filling_.vehicles.size());
  const Clock::time_point filled = Clock::now();
  HandOff();
  const Clock::time_point handed = Clock::now();
  sim_time_ = time;
  integrate_ns_ += Nanoseconds(integrated - start);
  fill_ns_ += Nanoseconds(filled - fill_start);
  ++steps_;
  last_integrate_s_ = Seconds(integrated - start).count();
  last_step_s_ = Seconds(handed - start).count();
}

void PlantSimNode::PublishStatus(const std::string& vehicle_id, std::uint64_t request_id,
                                 std::uint64_t command_id, msg::RetargetState state,
                                 const std::string& reason, double pointing_error_rad, msg::CommandRefusal refusal,
                                 double sim_time) {
  msg::RetargetStatus s;
  s.vehicle_id(vehicle_id);
  s.request_id(request_id);
  s.command_id(command_id);
  s.stamp_s(dds::WallClockSeconds());
  s.source(msg::StatusSource::SOURCE_PLANT_SIM);
  s.state(state);
  s.refusal(refusal);
  s.reason(reason);
  s.planned_time(0.0);
  s.achieved_time(0.0);
  s.pointing_error_rad(pointing_error_rad);
  s.replan_count(0);
  s.sim_time(sim_time);
  status_.Write(s);
}

}  // namespace retarget::plant_sim_node
