// The planner process's request handling, with no DDS in it: validation, duplicate
// detection, the initial state of each plan (from rest, or predicted from the latest
// telemetry under the last command), and the call to the planner library. The DDS node
// (planner_node.hpp) feeds it and publishes what it returns; worker threads call Plan().
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/planner/planner.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace retarget::planner_node {

/// A retarget request as the service sees it (msg::RetargetRequest without DDS).
struct Request {
  std::string vehicle_id;
  std::uint64_t request_id = 0;
  double target_angle_rad = 0.0;
  double target_distance = 100.0;
  bool from_current_state = false;   ///< else from rest at the current angles
  std::uint64_t replaces_request_id = 0;
  double stamp_s = 0.0;              ///< sender's wall clock
};

/// The planner's answer to one request.
struct Answer {
  enum class Kind { kRejected, kPlanned, kPlanFailed };
  Kind kind = Kind::kRejected;
  std::string reason;
  /// The initial state the plan starts from, and the simulation time it stands for
  /// (< 0: a plan from rest that may start whenever the executor likes).
  core::State initial_state = core::State::Zero();
  double plan_start_sim_time = -1.0;
  std::shared_ptr<const planner::PlanSummary> summary;  ///< null when rejected
};

/// What Admit() decided about a request.
struct Admission {
  enum class Kind {
    kNew,        ///< plan it (call Plan on a worker)
    kRepeat,     ///< already answered with identical content: publish `answer` again
    kInProgress, ///< identical request being planned: nothing to do
    kRejected,   ///< publish the rejection in `answer`
    kIgnored,    ///< stale (older than max_request_age_s) or answered before a restart
  };
  Kind kind = Kind::kRejected;
  Answer answer;
};

/// Tuning of the service.
struct ServiceOptions {
  /// Simulation time between the latest telemetry and the start of a plan from the current
  /// state. Must cover the telemetry age, the solve and the schedule's transit, in
  /// simulation time (so scale it with the plant's real-time factor). Larger wastes time.
  double planning_lead_time = 0.3;
  /// A "from rest" request is refused when a joint rate exceeds this (rad/time).
  double rest_rate_tolerance = 1e-3;
  /// Requests whose stamp is older than this many wall seconds when they arrive are
  /// ignored (a durable backlog replayed to a restarted planner). <= 0: never ignored.
  double max_request_age_s = 30.0;
  /// Checks every field; false with the field named in *error.
  bool IsValid(std::string* error) const;
};

/// Thread-safe: Admit, Observe* and Record may be called from any thread; Plan from workers.
class PlannerService {
 public:
  /// Throws std::invalid_argument when the options are invalid.
  PlannerService(config::Fleet fleet, planner::PlannerOptions planner_options, ServiceOptions options);

  /// Latest telemetry of a vehicle (simulation time, measured state).
  void ObserveTelemetry(const std::string& vehicle_id, double sim_time, const core::State& state);
  /// Latest torque command sent to a vehicle (segments in simulation time; hold = none).
  void ObserveCommand(const std::string& vehicle_id, bool hold, std::vector<core::TorqueSegment> segments);
  /// A request known to be answered already (its schedule, or an executor's report of it,
  /// seen on the bus, e.g. from before this planner restarted): it is not planned again.
  void ObserveAnsweredRequest(const std::string& vehicle_id, std::uint64_t request_id);

  /// Validates and de-duplicates; never throws. `wall_time` is the receiver's wall clock.
  Admission Admit(const Request& request, double wall_time);
  /// Builds the planning problem (initial state from telemetry) and solves it. Never throws.
  Answer Plan(const Request& request);
  /// Remembers the answer, so that a repeat of the request gets it again.
  void Record(const Request& request, const Answer& answer);

  const config::Fleet& fleet() const { return fleet_; }

 private:
  struct Observation {
    std::optional<double> sim_time;
    core::State state = core::State::Zero();
    std::vector<core::TorqueSegment> segments;
  };
  struct Entry {
    Request request;
    std::optional<Answer> answer;  // empty while in progress
  };
  static bool SameContent(const Request& a, const Request& b);

  config::Fleet fleet_;
  ServiceOptions options_;
  planner::Planner planner_;
  mutable std::mutex mutex_;
  std::map<std::string, Observation> observations_;
  std::map<std::pair<std::string, std::uint64_t>, Entry> requests_;
  std::map<std::pair<std::string, std::uint64_t>, bool> answered_elsewhere_;
};

}  // namespace retarget::planner_node
