#include "retarget/sim/vehicle_simulator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <utility>

namespace retarget::sim {
namespace {

// The controls the model drives; a locked joint's control reads 0.
core::Control Driven(core::Model model, core::Control u) {
  for (int c = 0; c < 2; ++c) {
    if (!core::DrivesControl(model, c)) u(c) = 0.0;
  }
  return u;
}

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Stop time used when no discontinuity is pending (SUNDIALS 6.4 has no CVodeClearStopTime
// and a stop time persists across CVodeReInit).
constexpr double kFarFuture = 1e300;

// Shortest of 15-17 significant digits that reads back as the same double.
std::string Num(double v) {
  std::string text;
  for (int digits = 15; digits <= 17; ++digits) {
    std::ostringstream out;
    out.precision(digits);
    out << v;
    text = out.str();
    if (!std::isfinite(v) || std::strtod(text.c_str(), nullptr) == v) break;
  }
  return text;
}

CommandOutcome Refuse(CommandRefusal refusal, std::string reason) {
  return CommandOutcome{refusal, std::move(reason)};
}

std::string SegmentName(std::size_t i) { return "segment " + std::to_string(i); }

}  // namespace

bool IntegratorOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (method != Method::kAdams && method != Method::kBdf) return fail("method: unknown value");
  if (!(std::isfinite(relative_tolerance) && relative_tolerance > 0.0)) {
    return fail("relative_tolerance must be finite and > 0, got " + Num(relative_tolerance));
  }
  if (relative_tolerance < 1e-15) {
    return fail("relative_tolerance must be >= 1e-15 (double precision), got " +
                Num(relative_tolerance));
  }
  if (!(std::isfinite(absolute_tolerance) && absolute_tolerance > 0.0)) {
    return fail("absolute_tolerance must be finite and > 0, got " + Num(absolute_tolerance));
  }
  if (max_steps_per_advance < 1) {
    return fail("max_steps_per_advance must be >= 1, got " + std::to_string(max_steps_per_advance));
  }
  if (!(std::isfinite(max_step_size) && max_step_size >= 0.0)) {
    return fail("max_step_size must be finite and >= 0 (0 = unlimited), got " + Num(max_step_size));
  }
  return true;
}

std::string_view MethodName(IntegratorOptions::Method method) {
  return method == IntegratorOptions::Method::kBdf ? "bdf" : "adams";
}

IntegratorOptions::Method ParseMethod(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "adams") return IntegratorOptions::Method::kAdams;
  if (lower == "bdf") return IntegratorOptions::Method::kBdf;
  throw std::invalid_argument("unknown integration method '" + std::string(text) +
                              "' (expected adams or bdf)");
}

bool CommandLimits::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (max_segments < 1) return fail("max_segments must be >= 1, got 0");
  if (!(std::isfinite(max_horizon) && max_horizon > 0.0)) {
    return fail("max_horizon must be finite and > 0, got " + Num(max_horizon));
  }
  return true;
}

std::string_view CommandRefusalName(CommandRefusal refusal) {
  switch (refusal) {
    case CommandRefusal::kNone: return "none";
    case CommandRefusal::kUnknownVehicle: return "unknown_vehicle";
    case CommandRefusal::kVehicleFaulted: return "vehicle_faulted";
    case CommandRefusal::kBadTarget: return "bad_target";
    case CommandRefusal::kNoSegments: return "no_segments";
    case CommandRefusal::kTooManySegments: return "too_many_segments";
    case CommandRefusal::kNotFinite: return "not_finite";
    case CommandRefusal::kTorqueBeyondLimit: return "torque_beyond_limit";
    case CommandRefusal::kEmptySegment: return "empty_segment";
    case CommandRefusal::kOverlap: return "overlap";
    case CommandRefusal::kStartInPast: return "start_in_past";
    case CommandRefusal::kBeyondHorizon: return "beyond_horizon";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------

struct VehicleSimulator::Impl {
  std::string id;
  core::Vehicle vehicle;
  IntegratorOptions options;
  CommandLimits limits;
  ActuatorFaults faults;

  double time = 0.0;
  core::State state = core::State::Zero();
  core::Control control = core::Control::Zero();  // commanded on [time, NextBoundary())
  core::Control delivered = core::Control::Zero();  // faults.Delivered(control): what the dynamics see
  std::vector<Segment> pending;                   // ascending; pending[0] may be active
  std::uint64_t active_command_id = 0;
  double peak_holding_torque = 0.0;
  IntegratorStatistics stats;

  // CVODE. `restart_needed`: CVODE's history does not describe the trajectory from
  // (time, state) under `control` (new command, torque change): re-initialise first.
  SUNContext context = nullptr;
  void* cvode = nullptr;
  N_Vector y = nullptr;
  SUNNonlinearSolver nonlinear_solver = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  bool restart_needed = true;
  bool stepped_since_restart = false;
  double stop_time = std::numeric_limits<double>::quiet_NaN();
  std::string last_cvode_message;

  ~Impl() {
    if (cvode != nullptr) CVodeFree(&cvode);
    if (nonlinear_solver != nullptr) SUNNonlinSolFree(nonlinear_solver);
    if (linear_solver != nullptr) SUNLinSolFree(linear_solver);
    if (jacobian != nullptr) SUNMatDestroy(jacobian);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);
  }

  std::string Where() const { return "vehicle '" + id + "' at t = " + Num(time); }

  [[noreturn]] void FailSetup(const char* call, int flag) {
    throw std::runtime_error("vehicle '" + id + "': " + call + " failed with " +
                             CVodeGetReturnFlagName(flag) + " " + last_cvode_message);
  }

  void Check(const char* call, int flag) {
    if (flag < 0) FailSetup(call, flag);
  }

  void CreateIntegrator() {
    if (SUNContext_Create(nullptr, &context) != 0) {
      throw std::runtime_error("vehicle '" + id + "': SUNContext_Create failed");
    }
    y = N_VNew_Serial(4, context);
    if (y == nullptr) throw std::runtime_error("vehicle '" + id + "': N_VNew_Serial failed");
    LoadState();
    const bool bdf = options.method == IntegratorOptions::Method::kBdf;
    cvode = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, context);
    if (cvode == nullptr) throw std::runtime_error("vehicle '" + id + "': CVodeCreate failed");
    Check("CVodeSetErrHandlerFn", CVodeSetErrHandlerFn(cvode, &Impl::OnCvodeError, this));
    Check("CVodeInit", CVodeInit(cvode, &Impl::Rhs, time, y));
    Check("CVodeSetUserData", CVodeSetUserData(cvode, this));
    Check("CVodeSStolerances",
          CVodeSStolerances(cvode, options.relative_tolerance, options.absolute_tolerance));
    // Each CVode call below takes one step; the step budget is counted in AdvanceTo.
    Check("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(cvode, options.max_steps_per_advance));
    if (options.max_step_size > 0.0) {
      Check("CVodeSetMaxStep", CVodeSetMaxStep(cvode, options.max_step_size));
    }
    if (bdf) {
      jacobian = SUNDenseMatrix(4, 4, context);
      linear_solver = SUNLinSol_Dense(y, jacobian, context);
      if (jacobian == nullptr || linear_solver == nullptr) {
        throw std::runtime_error("vehicle '" + id + "': dense linear solver creation failed");
      }
      Check("CVodeSetLinearSolver", CVodeSetLinearSolver(cvode, linear_solver, jacobian));
      Check("CVodeSetJacFn", CVodeSetJacFn(cvode, &Impl::Jacobian));
    } else {
      nonlinear_solver = SUNNonlinSol_FixedPoint(y, 0, context);
      if (nonlinear_solver == nullptr) {
        throw std::runtime_error("vehicle '" + id + "': SUNNonlinSol_FixedPoint failed");
      }
      Check("CVodeSetNonlinearSolver", CVodeSetNonlinearSolver(cvode, nonlinear_solver));
    }
    restart_needed = false;  // CVodeInit just started from (time, state)
    stepped_since_restart = false;
  }

  void LoadState() {
    double* data = N_VGetArrayPointer(y);
    for (int i = 0; i < 4; ++i) data[i] = state(i);
  }

  void StoreState() {
    const double* data = N_VGetArrayPointer(y);
    for (int i = 0; i < 4; ++i) state(i) = data[i];
  }

  static int Rhs(realtype /*t*/, N_Vector y_in, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    const double* in = N_VGetArrayPointer(y_in);
    double* out = N_VGetArrayPointer(ydot);
    const core::State x(in[0], in[1], in[2], in[3]);
    const core::State f = core::StateDerivative(self->vehicle, x, self->delivered);
    for (int i = 0; i < 4; ++i) out[i] = f(i);
    ++self->stats.rhs_evaluations;
    return std::isfinite(f.sum()) ? 0 : 1;  // > 0: recoverable, CVODE retries smaller
  }

  static int Jacobian(realtype /*t*/, N_Vector y_in, N_Vector /*fy*/, SUNMatrix jac,
                      void* user_data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user_data);
    const double* in = N_VGetArrayPointer(y_in);
    const core::State x(in[0], in[1], in[2], in[3]);
    const core::StateJacobian J = core::StateJacobianOf(self->vehicle, x, self->delivered);
    for (int col = 0; col < 4; ++col) {
      for (int row = 0; row < 4; ++row) SM_ELEMENT_D(jac, row, col) = J(row, col);
    }
    ++self->stats.jacobian_evaluations;
    return 0;
  }

  static void OnCvodeError(int /*error_code*/, const char* module, const char* function,
                           char* message, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    self->last_cvode_message = std::string("[") + module + " " + function + "] " + message;
  }

  double NextBoundary() const {
    if (pending.empty()) return kInfinity;
    return pending.front().start_time > time ? pending.front().start_time
                                             : pending.front().end_time;
  }

  // Torque on [time, NextBoundary()), after dropping finished segments.
  void SelectControl() {
    while (!pending.empty() && pending.front().end_time <= time) pending.erase(pending.begin());
    core::Control next = core::Control::Zero();
    if (!pending.empty() && pending.front().start_time <= time) {
      next = core::Control(pending.front().u1, pending.front().u2);
    }
    if (next != control) {
      control = next;
      delivered = faults.Delivered(next);
      restart_needed = true;
    }
    TrackHoldingTorque(state);
  }

  double HoldingTorqueAt(const core::State& x) const {
    return core::HoldingTorque(vehicle, x, delivered);
  }

  void TrackHoldingTorque(const core::State& x) {
    peak_holding_torque = std::max(peak_holding_torque, std::abs(HoldingTorqueAt(x)));
  }

  // Integrates from `time` to `tout` <= `boundary` (the next discontinuity, which CVODE
  // must not step across). Afterwards time = tout and state = x(tout).
  void IntegratePiece(double tout, double boundary, long* steps_left) {
    // A piece shorter than the time resolution (abutting segments that round to a gap of
    // an ulp or two): nothing to integrate, and CVODE would refuse it (CV_TOO_CLOSE).
    const double resolution = 8.0 * std::numeric_limits<double>::epsilon() *
                              std::max({1.0, std::abs(time), std::abs(tout)});
    if (tout - time <= resolution) {
      time = tout;
      return;
    }
    if (restart_needed) {
      LoadState();
      Check("CVodeReInit", CVodeReInit(cvode, time, y));
      restart_needed = false;
      stepped_since_restart = false;
      stop_time = std::numeric_limits<double>::quiet_NaN();
      ++stats.restarts;
    }
    const double stop = std::isfinite(boundary) ? boundary : kFarFuture;
    if (!(stop == stop_time)) {
      Check("CVodeSetStopTime", CVodeSetStopTime(cvode, stop));
      stop_time = stop;
    }
    while (true) {
      double internal_time = time;
      if (stepped_since_restart) {
        Check("CVodeGetCurrentTime", CVodeGetCurrentTime(cvode, &internal_time));
        if (internal_time >= tout) {  // dense output within the last step
          Check("CVodeGetDky", CVodeGetDky(cvode, tout, 0, y));
          break;
        }
      }
      if (*steps_left <= 0) {
        throw IntegrationError(Where() + ": more than " +
                               std::to_string(options.max_steps_per_advance) +
                               " integrator steps in one AdvanceTo (reaching t = " + Num(tout) +
                               ")");
      }
      realtype reached = 0.0;
      const int flag = CVode(cvode, tout, y, &reached, CV_ONE_STEP);
      if (flag < 0) {
        throw IntegrationError(Where() + ": CVODE failed with " + CVodeGetReturnFlagName(flag) +
                               " " + last_cvode_message);
      }
      --*steps_left;
      ++stats.steps;
      stepped_since_restart = true;
      TrackHoldingTorque(core::State(N_VGetArrayPointer(y)[0], N_VGetArrayPointer(y)[1],
                                     N_VGetArrayPointer(y)[2], N_VGetArrayPointer(y)[3]));
      if (flag == CV_TSTOP_RETURN) {
        // CVODE reached the stop time exactly (y is x(stop)) and has cleared it.
        stop_time = std::numeric_limits<double>::quiet_NaN();
        if (reached > tout) Check("CVodeGetDky", CVodeGetDky(cvode, tout, 0, y));
        break;
      }
    }
    StoreState();
    time = tout;
  }
};

// ---------------------------------------------------------------------------------------

VehicleSimulator::VehicleSimulator(std::string id, core::Vehicle vehicle,
                                   core::State initial_state, IntegratorOptions options,
                                   CommandLimits limits, double start_time, ActuatorFaults faults)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.id = std::move(id);
  const std::string who = "vehicle '" + s.id + "': ";
  try {
    vehicle.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(who + e.what());
  }
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(who + "integrator " + error);
  if (!limits.IsValid(&error)) throw std::invalid_argument(who + "command limits " + error);
  if (!faults.IsValid(&error)) throw std::invalid_argument(who + "actuator faults: " + error);
  if (!std::isfinite(start_time)) throw std::invalid_argument(who + "start time is not finite");
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(initial_state(i))) {
      throw std::invalid_argument(who + "initial state x" + std::to_string(i + 1) +
                                  " is not finite: " + Num(initial_state(i)));
    }
  }
  if (const int rate = core::LockedRateIndex(vehicle.model); rate >= 0 && initial_state(rate) != 0.0) {
    const int joint = core::LockedJoint(vehicle.model);
    throw std::invalid_argument(who + "model " + std::string(core::ModelName(vehicle.model)) + " locks the " +
                                (joint == 1 ? "shoulder" : "elbow") + ": initial theta" + std::to_string(joint) +
                                "' (x" + std::to_string(rate + 1) + ") must be 0, got " + Num(initial_state(rate)));
  }
  s.vehicle = vehicle;
  s.options = options;
  s.limits = limits;
  s.faults = faults;
  s.delivered = s.faults.Delivered(s.control);
  s.time = start_time;
  s.state = initial_state;
  s.CreateIntegrator();
  s.TrackHoldingTorque(s.state);
}

VehicleSimulator::~VehicleSimulator() = default;
VehicleSimulator::VehicleSimulator(VehicleSimulator&&) noexcept = default;
VehicleSimulator& VehicleSimulator::operator=(VehicleSimulator&&) noexcept = default;

CommandOutcome VehicleSimulator::ApplyCommand(std::uint64_t command_id,
                                              std::vector<Segment> segments) {
  Impl& s = *impl_;
  if (segments.empty()) {
    return Refuse(CommandRefusal::kNoSegments,
                  "command has no segments (send a hold to stop the torque)");
  }
  if (segments.size() > s.limits.max_segments) {
    return Refuse(CommandRefusal::kTooManySegments,
                  "command has " + std::to_string(segments.size()) + " segments, more than the limit of " +
                      std::to_string(s.limits.max_segments));
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& g = segments[i];
    const std::pair<const char*, double> fields[] = {
        {"start_time", g.start_time}, {"end_time", g.end_time}, {"u1", g.u1}, {"u2", g.u2}};
    for (const auto& [name, value] : fields) {
      if (!std::isfinite(value)) {
        return Refuse(CommandRefusal::kNotFinite,
                      SegmentName(i) + ": " + name + " is not finite (" + Num(value) + ")");
      }
    }
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& g = segments[i];
    if (std::abs(g.u1) > 1.0 || std::abs(g.u2) > 1.0) {
      const bool first = std::abs(g.u1) > 1.0;
      return Refuse(CommandRefusal::kTorqueBeyondLimit,
                    SegmentName(i) + ": " + (first ? "u1 = " : "u2 = ") +
                        Num(first ? g.u1 : g.u2) +
                        " is beyond the torque limit (|u| <= 1, u = torque / limit)");
    }
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& g = segments[i];
    if (!(g.end_time > g.start_time)) {
      return Refuse(CommandRefusal::kEmptySegment,
                    SegmentName(i) + ": end_time " + Num(g.end_time) + " is not after start_time " +
                        Num(g.start_time));
    }
    if (i > 0 && g.start_time < segments[i - 1].end_time) {
      return Refuse(CommandRefusal::kOverlap,
                    SegmentName(i) + " starts at " + Num(g.start_time) + ", before " +
                        SegmentName(i - 1) + " ends at " + Num(segments[i - 1].end_time) +
                        " (segments must be in increasing time order and must not overlap)");
    }
  }
  if (segments.front().start_time < s.time) {
    return Refuse(CommandRefusal::kStartInPast,
                  "segment 0 starts at " + Num(segments.front().start_time) +
                      ", already past: the current simulation time is " + Num(s.time));
  }
  if (segments.back().end_time > s.time + s.limits.max_horizon) {
    return Refuse(CommandRefusal::kBeyondHorizon,
                  SegmentName(segments.size() - 1) + " ends at " + Num(segments.back().end_time) +
                      ", more than the horizon " + Num(s.limits.max_horizon) +
                      " after the current simulation time " + Num(s.time));
  }
  const double first_start = segments.front().start_time;
  const double last_end = segments.back().end_time;
  const std::size_t count = segments.size();
  // What was commanded before the new command's first start still applies (truncated
  // there), so a re-plan takes over seamlessly at its start time; the rest is replaced.
  std::vector<Segment> kept;
  for (const Segment& old : s.pending) {
    if (old.start_time >= first_start) break;
    Segment truncated = old;
    truncated.end_time = std::min(old.end_time, first_start);
    kept.push_back(truncated);
  }
  kept.insert(kept.end(), segments.begin(), segments.end());
  s.pending = std::move(kept);
  s.active_command_id = command_id;
  // A command that leaves the torque in force now unchanged up to its next boundary (it starts
  // later, or with the same torque) needs no restart: CVODE's history is still the trajectory
  // under that torque up to that boundary, where AdvanceTo stops as always. Unless CVODE has
  // already stepped beyond that boundary (it stops only at the previous one): then restart.
  // (Saves a restart, and its small first steps, per command queued ahead: ~1 in 4 at a fleet.)
  const bool restart_before = s.restart_needed;
  s.SelectControl();  // sets restart_needed when the torque now changes
  if (!restart_before && !s.restart_needed && s.stepped_since_restart) {
    realtype reached = 0.0;
    s.Check("CVodeGetCurrentTime", CVodeGetCurrentTime(s.cvode, &reached));
    if (reached > s.NextBoundary()) s.restart_needed = true;
  }
  return CommandOutcome{CommandRefusal::kNone,
                        "accepted " + std::to_string(count) + " segments from t = " +
                            Num(first_start) + " to t = " + Num(last_end)};
}

void VehicleSimulator::Hold(std::uint64_t command_id) {
  Impl& s = *impl_;
  s.pending.clear();
  s.active_command_id = command_id;
  s.restart_needed = true;
  s.SelectControl();
}

void VehicleSimulator::AdvanceTo(double time) {
  Impl& s = *impl_;
  if (!std::isfinite(time)) {
    throw std::invalid_argument("vehicle '" + s.id + "': AdvanceTo time is not finite: " + Num(time));
  }
  if (time < s.time) {
    throw std::invalid_argument("vehicle '" + s.id + "': AdvanceTo(" + Num(time) +
                                ") is before the current simulation time " + Num(s.time));
  }
  long steps_left = s.options.max_steps_per_advance;
  while (s.time < time) {
    const double boundary = s.NextBoundary();
    if (boundary <= time) {
      s.IntegratePiece(boundary, boundary, &steps_left);
      ++s.stats.stops;
      s.SelectControl();  // drops the finished segment, restarts CVODE if the torque changes
    } else {
      s.IntegratePiece(time, boundary, &steps_left);
    }
  }
  s.TrackHoldingTorque(s.state);
}

const std::string& VehicleSimulator::id() const { return impl_->id; }
const core::Vehicle& VehicleSimulator::vehicle() const { return impl_->vehicle; }
double VehicleSimulator::time() const { return impl_->time; }
const core::State& VehicleSimulator::state() const { return impl_->state; }

core::Control VehicleSimulator::applied_control() const {
  return Driven(impl_->vehicle.model, impl_->control);
}

core::Control VehicleSimulator::delivered_control() const {
  return Driven(impl_->vehicle.model, impl_->delivered);
}

const ActuatorFaults& VehicleSimulator::actuator_faults() const { return impl_->faults; }

const std::vector<Segment>& VehicleSimulator::pending_segments() const { return impl_->pending; }
std::uint64_t VehicleSimulator::active_command_id() const { return impl_->active_command_id; }

double VehicleSimulator::holding_torque() const { return impl_->HoldingTorqueAt(impl_->state); }

double VehicleSimulator::holding_torque_limit() const {
  // The lock is as strong as the locked joint's actuator; nothing is locked in C and D.
  switch (core::LockedJoint(impl_->vehicle.model)) {
    case 1: return impl_->vehicle.torque_limit_1;
    case 2: return impl_->vehicle.torque_limit_2;
    default: return kInfinity;
  }
}

bool VehicleSimulator::holding_torque_exceeds_limit() const {
  return std::abs(holding_torque()) > holding_torque_limit();
}

double VehicleSimulator::peak_holding_torque() const { return impl_->peak_holding_torque; }

void VehicleSimulator::ResetPeakHoldingTorque() {
  impl_->peak_holding_torque = std::abs(holding_torque());
}

const IntegratorOptions& VehicleSimulator::options() const { return impl_->options; }
const CommandLimits& VehicleSimulator::limits() const { return impl_->limits; }
IntegratorStatistics VehicleSimulator::statistics() const { return impl_->stats; }

}  // namespace retarget::sim
