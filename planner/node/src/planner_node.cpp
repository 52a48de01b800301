#include "retarget/planner_node/planner_node.hpp"

#include "retarget/common/log.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/dds/process.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <stdexcept>

namespace retarget::planner_node {
namespace {

Request FromMessage(const msg::RetargetRequest& m) {
  Request r;
  r.vehicle_id = m.vehicle_id().to_string();
  r.request_id = m.request_id();
  r.target_angle_rad = m.target_angle_rad();
  r.target_distance = m.target_distance();
  r.from_current_state = m.initial_state() == msg::InitialState::FROM_CURRENT;
  r.replaces_request_id = m.replaces_request_id();
  r.planning_lead_time = m.planning_lead_time();
  r.stamp_s = m.stamp_s();
  r.manoeuvre = dds::FromMessage(m.manoeuvre()).value_or(core::Manoeuvre::kPoint);  // checked on receipt
  if (m.vehicle().identified()) {
    const auto& in = m.vehicle().inertias();
    r.vehicle = Request::Parameters{{in[0], in[1], in[2], in[3]}, m.vehicle().torque_limits()[0],
                                    m.vehicle().torque_limits()[1]};
  }
  return r;
}

msg::PlanStatus ToMessage(planner::PlanStatus status) {
  switch (status) {
    case planner::PlanStatus::kOptimal: return msg::PlanStatus::PLAN_OPTIMAL;
    case planner::PlanStatus::kInvalidProblem: return msg::PlanStatus::PLAN_INVALID_PROBLEM;
    case planner::PlanStatus::kNotConverged: return msg::PlanStatus::PLAN_NOT_CONVERGED;
    case planner::PlanStatus::kConditionsViolated: return msg::PlanStatus::PLAN_CONDITIONS_VIOLATED;
    case planner::PlanStatus::kSingularArc: return msg::PlanStatus::PLAN_SINGULAR_ARC;
    case planner::PlanStatus::kTimeLimit: return msg::PlanStatus::PLAN_TIME_LIMIT;
    case planner::PlanStatus::kFeasible: return msg::PlanStatus::PLAN_FEASIBLE;
  }
  return msg::PlanStatus::PLAN_INVALID_PROBLEM;  // not reached: every status is named above
}

msg::RetargetState ToMessage(lifecycle::State state) {
  switch (state) {
    case lifecycle::State::kReceived: return msg::RetargetState::RECEIVED;
    case lifecycle::State::kRejected: return msg::RetargetState::REJECTED;
    case lifecycle::State::kPlanned: return msg::RetargetState::PLANNED;
    case lifecycle::State::kPlanFailed: return msg::RetargetState::PLAN_FAILED;
    case lifecycle::State::kExecuting: return msg::RetargetState::EXECUTING;
    case lifecycle::State::kCompleted: return msg::RetargetState::COMPLETED;
    case lifecycle::State::kAborted: return msg::RetargetState::ABORTED;
  }
  return msg::RetargetState::ABORTED;
}

// The lifecycle state of a status (nothing for the plant's command reports): ToMessage inverted.
std::optional<lifecycle::State> LifecycleStateOf(msg::RetargetState state) {
  using S = lifecycle::State;
  for (const S s : {S::kReceived, S::kRejected, S::kPlanned, S::kPlanFailed, S::kExecuting, S::kCompleted, S::kAborted}) {
    if (ToMessage(s) == state) return s;
  }
  return std::nullopt;
}

}  // namespace

// LoadNodeOptions: planner_settings.cpp.

PlannerNode::PlannerNode(dds::Participant& participant, config::Fleet fleet, NodeOptions options)
    : options_(options),
      journal_(options.state_dir + "/journal.log"),
      service_(std::move(fleet), options.planner, options.service, &journal_),
      requests_(participant, [this] {
        dds::ReaderOptions<msg::RetargetRequest> o;
        o.on_invalid = [this](const msg::RetargetRequest& m, const std::string& problem) {
          Request r = FromMessage(m);
          r.invalid_reason = problem;
          invalid_requests_.Push(std::move(r));
        };
        return o;
      }()),
      telemetry_(participant, [this] {
        dds::ReaderOptions<msg::Telemetry> o;
        // Only copies the sample into the service (a lock and an assignment).
        o.on_sample = [this](const msg::Telemetry& t) {
          service_.ObserveTelemetry(t.vehicle_id(), t.sim_time(), dds::ToState(t.state()));
        };
        return o;
      }()),
      commands_(participant, [this] {
        dds::ReaderOptions<msg::TorqueCommand> o;
        o.on_sample = [this](const msg::TorqueCommand& c) {
          service_.ObserveCommand(c.vehicle_id().to_string(), c.hold(), dds::SegmentsOf(c));
        };
        return o;
      }()),
      statuses_(participant, [this] {
        // Durable: the executor's reports outlive a planner restart (its writer keeps them).
        dds::ReaderOptions<msg::RetargetStatus> o;
        // Before serving every vehicle's floor; after, the floors of vehicles another planner serves.
        o.on_sample = [this](const msg::RetargetStatus& s) {
          service_.ObserveAdmissionFloor(s.vehicle_id().to_string(), s.admission_seq());
          if (s.source() == msg::StatusSource::SOURCE_EXECUTOR) {
            service_.ObserveExecutorStatus(s.vehicle_id().to_string(), s.request_id());
          } else if (s.source() == msg::StatusSource::SOURCE_PLANNER) {
            const auto state = LifecycleStateOf(s.state());
            if (!state) return;
            PlannerService::BusStatus b;
            b.vehicle_id = s.vehicle_id().to_string();
            b.request_id = s.request_id();
            b.admission_seq = s.admission_seq();
            b.state = *state;
            b.reason = s.reason().to_string();
            b.superseded_by = s.superseded_by();
            b.planned_time = s.planned_time();
            service_.ObservePlannerStatus(b);
          }
        };
        return o;
      }()),
      nonce_(std::random_device{}() * 0x100000000ull + std::random_device{}() + 1),
      presence_in_(participant, [this] {
        dds::ReaderOptions<msg::RetargetStatus> o;
        o.topic_name = kPresenceTopic;
        o.on_sample = [this](const msg::RetargetStatus& s) {
          const double now = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
          const bool leaving = s.state() == msg::RetargetState::ABORTED;
          if (!service_.ObservePresence(s.vehicle_id().to_string(), s.request_id(), now, leaving)) duplicate_id_ = true;
        };
        return o;
      }()),
      presence_out_(participant, [] {
        dds::WriterOptions o;
        o.topic_name = kPresenceTopic;
        return o;
      }()),
      schedules_(participant),
      status_(participant) {
  service_.SetNonce(nonce_);
  PublishPresence();  // at once: a planner serving this one's vehicles stops admitting them now
  if (const char* delay = std::getenv("RETARGET_FAULT_SOLVE_DELAY_S"); delay && *delay) {
    // "S" or "MIN:MAX" (uniform), seconds.
    char* end = nullptr;
    fault_solve_delay_min_s_ = fault_solve_delay_max_s_ = std::strtod(delay, &end);
    if (end && *end == ':') fault_solve_delay_max_s_ = std::strtod(end + 1, nullptr);
    fault_solve_delay_max_s_ = std::max(fault_solve_delay_max_s_, fault_solve_delay_min_s_);
    log::Warn("fault injection: every solve waits {:g} to {:g} s first", fault_solve_delay_min_s_,
              fault_solve_delay_max_s_);
  }
}

PlannerNode::~PlannerNode() {
  stopping_ = true;
  WakeWorkers();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

void PlannerNode::Publish(const std::vector<Publication>& publications) {
  std::lock_guard<std::mutex> lock(publish_mutex_);
  for (const Publication& pub : publications) {
    const Request& request = pub.request;
    if (pub.schedule && pub.schedule->summary) {
      const Answer& answer = *pub.schedule;
      const planner::PlanSummary& p = *answer.summary;
      msg::TorqueSchedule m;
      m.vehicle_id(request.vehicle_id);
      m.request_id(request.request_id);
      m.admission_seq(pub.admission_seq);
      m.stamp_s(dds::WallClockSeconds());
      m.request_stamp_s(request.stamp_s);
      m.optimal(p.IsOptimal());
      m.status(ToMessage(p.status));
      m.reason(answer.reason);
      m.model(dds::ToMessage(p.model));
      m.target_angle_rad(p.target_angle_rad);
      m.target_distance(p.target_distance);
      m.initial_state(dds::ToArray(answer.initial_state));
      m.plan_start_sim_time(answer.plan_start_sim_time);
      m.final_time(p.final_time);
      dds::SetSegments(m, p.segments);
      m.u1_switch_times(p.u1_switch_times);
      m.u2_switch_times(p.u2_switch_times);
      m.predicted_final_state(dds::ToArray(p.predicted_final_state));
      m.boundary_residual(p.boundary_residual);
      m.hamiltonian_max_abs(p.hamiltonian_max_abs);
      m.solve_time_ms(p.solve_time_ms);
      m.manoeuvre(dds::ToMessage(p.manoeuvre));
      schedules_.Write(m);
    }
    if (!pub.with_status) continue;
    msg::RetargetStatus s;
    s.vehicle_id(request.vehicle_id);
    s.request_id(request.request_id);
    s.admission_seq(pub.admission_seq);
    s.superseded_by(pub.superseded_by);
    s.stamp_s(dds::WallClockSeconds());
    s.source(msg::StatusSource::SOURCE_PLANNER);
    s.state(ToMessage(pub.state));
    s.reason(pub.reason);
    s.planned_time(pub.planned_time);
    status_.Write(s);
  }
}

void PlannerNode::PublishPresence(bool leaving) {
  msg::RetargetStatus s;
  s.vehicle_id(options_.service.planner_id);
  s.request_id(nonce_);
  s.stamp_s(dds::WallClockSeconds());
  s.source(msg::StatusSource::SOURCE_PLANNER);
  s.state(leaving ? msg::RetargetState::ABORTED : msg::RetargetState::RECEIVED);
  s.reason(leaving ? "planner stopping" : "planner presence");
  presence_out_.Write(s);
}

void PlannerNode::WakeWorkers() {
  std::lock_guard<std::mutex> lock(wake_mutex_);
  wake_.notify_all();
}

void PlannerNode::Worker() {
  while (!stopping_) {
    std::optional<Job> job = service_.TakeJob();
    if (!job) {
      std::unique_lock<std::mutex> lock(wake_mutex_);
      wake_.wait_for(lock, std::chrono::milliseconds(20));
      continue;
    }
    if (fault_solve_delay_max_s_ > 0) {
      // Fault injection (tests only): slow and uneven solves, or a planner too slow to
      // answer before it is killed.
      double delay = fault_solve_delay_min_s_;
      {
        std::lock_guard<std::mutex> lock(fault_mutex_);
        delay += std::uniform_real_distribution<double>(0.0, fault_solve_delay_max_s_ - fault_solve_delay_min_s_)(
            fault_random_);
      }
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(delay);
      while (!stopping_ && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    const Answer answer = service_.Solve(*job);
    Publish(service_.Finish(*job, answer));
    WakeWorkers();  // the vehicle may have newer work queued
  }
}

void PlannerNode::Run(const std::function<bool()>& keep_running) {
  // Let durable reports of the executor arrive first: they acknowledge hand-overs and
  // raise the admission floor of each vehicle.
  // This process's monotonic clock: only ever compared with itself.
  auto clock = [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  };
  const auto presence_period = std::chrono::duration<double>(options_.presence_period_s);
  auto next_presence = std::chrono::steady_clock::now();
  auto presence = [&] {
    if (std::chrono::steady_clock::now() < next_presence) return;
    next_presence = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(presence_period);
    PublishPresence();
    if (duplicate_id_) {
      throw std::runtime_error("another planner runs with planner_id '" + options_.service.planner_id +
                               "' on this domain: give each planner its own (planner.yaml, key planner_id)");
    }
  };
  // Also listen for the other planners for a whole lease before deciding which vehicles are
  // this one's: a live planner is heard within it (else it counts as gone anyway).
  const auto settle_until =
      std::max(std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(options_.startup_settle_s)),
               started_at_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(options_.service.member_lease_s)));
  while (keep_running() && std::chrono::steady_clock::now() < settle_until) {
    presence();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Publish(service_.Tick(clock()));  // the planners heard meanwhile: which vehicles are this one's
  Publish(service_.Recover());
  serving_ = true;
  for (int i = 0; i < options_.worker_threads; ++i) {
    workers_.emplace_back([this] { Worker(); });
  }
  log::Info("ready ({} worker threads, journal {}, planner id '{}')", options_.worker_threads, journal_.path(),
            options_.service.planner_id);
  auto next_tick = std::chrono::steady_clock::now();
  while (keep_running()) {
    presence();
    std::vector<Request> batch;
    if (std::optional<msg::RetargetRequest> first = requests_.WaitFor(std::chrono::milliseconds(50))) {
      batch.push_back(FromMessage(*first));
      for (const msg::RetargetRequest& m : requests_.TakeAll()) batch.push_back(FromMessage(m));
    }
    for (Request& r : invalid_requests_.PopAll()) {  // rejected with the reason
      if (!config::VehicleIdProblem(r.vehicle_id).empty()) {
        // Every reader drops a status keyed by an empty or unprintable id: logged only.
        log::Warn("not answered (no reader takes a status for this vehicle id): request {} of '{}': {}", r.request_id,
                  r.vehicle_id, r.invalid_reason);
        continue;
      }
      batch.push_back(std::move(r));
    }
    if (!batch.empty()) {
      Publish(service_.Admit(batch));  // journaled (one sync for the batch) before any acknowledgement
      WakeWorkers();
    }
    if (std::chrono::steady_clock::now() >= next_tick) {
      next_tick = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
      Publish(service_.Tick(clock()));
      WakeWorkers();
    }
  }
  stopping_ = true;
  WakeWorkers();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
  PublishPresence(/*leaving=*/true);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // time to deliver it (reliable)
}

}  // namespace retarget::planner_node
