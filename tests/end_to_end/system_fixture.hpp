// A running system for end-to-end tests: plant_sim, planner and executor started as child
// processes on the test's own DDS domain with a private copy of the config folder (edited
// per test), plus an in-test DDS client that sends requests and watches status, schedules
// and telemetry. Every process is bounded by --duration and ended by pid.
#pragma once

#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace retarget::e2e {

inline constexpr double kPi = 3.14159265358979323846;

/// Replaces `from` by `to` in a copied config file; throws (failing the test at once) when
/// `from` is absent, so an edit can never silently do nothing.
inline void EditConfig(const std::string& dir, const std::string& file, const std::string& from,
                       const std::string& to) {
  const std::string path = dir + "/" + file;
  std::string text = test::ReadFile(path);
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not found in " + path);
  text.replace(at, from.size(), to);
  std::ofstream(path) << text;
}

/// Everything one status stream said about one request.
struct RequestHistory {
  std::vector<msg::RetargetStatus> statuses;
  std::optional<msg::TorqueSchedule> schedule;
};

class System {
 public:
  /// `edit` may change the copied config folder before the processes start.
  /// `planner_environment`, `plant_environment`: variables for the first planner and the
  /// plant process (fault injection).
  explicit System(const std::string& test_name,
                  const std::function<void(const std::string& config_dir)>& edit = nullptr,
                  std::vector<std::pair<std::string, std::string>> planner_environment = {},
                  std::vector<std::pair<std::string, std::string>> plant_environment = {})
      : domain_(test::UniqueDomainId(test_name)),
        config_dir_(test::MakeTempDir("retarget-e2e-config")),
        state_dir_(test::MakeTempDir("retarget-e2e-state")) {
    for (const char* file : {"vehicles.yaml", "plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
      std::ofstream(config_dir_ + "/" + file) << test::ReadFile(std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file);
    }
    if (edit) edit(config_dir_);
    dds::ParticipantOptions options;
    options.domain_id = domain_;
    // The test's own participant loads the source tree's profiles (identical to the copy):
    // Fast DDS refuses a second file defining the same transport id in one process.
    options.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    options.name = "e2e-test";
    participant_ = std::make_unique<dds::Participant>(options);
    requests_ = std::make_unique<dds::Writer<msg::RetargetRequest>>(*participant_);
    commands_ = std::make_unique<dds::Writer<msg::TorqueCommand>>(*participant_);
    dds::ReaderOptions<msg::RetargetStatus> so;
    so.on_sample = [this](const msg::RetargetStatus& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      history_[{s.vehicle_id().to_string(), s.request_id()}].statuses.push_back(s);
      status_arrival_[{s.vehicle_id().to_string(), s.request_id()}].push_back(std::chrono::steady_clock::now());
      all_statuses_.push_back(s);
    };
    status_ = std::make_unique<dds::Reader<msg::RetargetStatus>>(*participant_, so);
    dds::ReaderOptions<msg::TorqueSchedule> sc;
    sc.on_sample = [this](const msg::TorqueSchedule& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      history_[{s.vehicle_id().to_string(), s.request_id()}].schedule = s;
    };
    schedules_ = std::make_unique<dds::Reader<msg::TorqueSchedule>>(*participant_, sc);
    dds::ReaderOptions<msg::Telemetry> to;
    to.on_sample = [this](const msg::Telemetry& t) {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_telemetry_[t.vehicle_id()] = t;
    };
    telemetry_ = std::make_unique<dds::Reader<msg::Telemetry>>(*participant_, to);
    dds::ReaderOptions<msg::TorqueCommand> co;
    co.on_sample = [this](const msg::TorqueCommand& c) {
      std::lock_guard<std::mutex> lock(mutex_);
      all_commands_.push_back(c);
    };
    commands_seen_ = std::make_unique<dds::Reader<msg::TorqueCommand>>(*participant_, co);
    plant_ = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, std::move(plant_environment));
    StartPlanner(std::move(planner_environment));
    executor_ = Start("executor", RETARGET_PROCESS_EXECUTOR);
    EXPECT_TRUE(requests_->WaitForReaders(1, std::chrono::seconds(10)));  // the planner
    for (const char* vehicle : {"sc-a", "sc-b", "sc-c", "sc-d"}) {
      EXPECT_TRUE(WaitTelemetry(vehicle, -1.0, std::chrono::seconds(10))) << "no telemetry from " << vehicle;
    }
  }

  int domain() const { return domain_; }
  const std::string& config_dir() const { return config_dir_; }
  test::ChildProcess& plant() { return *plant_; }
  test::ChildProcess& planner() { return *planner_; }
  test::ChildProcess& executor() { return *executor_; }

  void StartPlant() { plant_ = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM); }
  void StartExecutor() { executor_ = Start("executor", RETARGET_PROCESS_EXECUTOR); }
  /// `environment`: variables for the planner only (e.g. fault injection).
  void StartPlanner(std::vector<std::pair<std::string, std::string>> environment = {}) {
    planner_ = Start("planner", RETARGET_PROCESS_PLANNER, std::move(environment));
  }

  /// Sends a request; returns its id.
  std::uint64_t Send(const std::string& vehicle, double psi_deg, double distance = 100.0, bool from_current = false,
                     std::optional<std::uint64_t> id = std::nullopt) {
    const std::uint64_t request_id = id ? *id : next_id_++;
    msg::RetargetRequest r;
    r.vehicle_id(vehicle);
    r.request_id(request_id);
    r.stamp_s(dds::WallClockSeconds());
    r.target_angle_rad(psi_deg * kPi / 180.0);
    r.target_distance(distance);
    r.initial_state(from_current ? msg::InitialState::FROM_CURRENT : msg::InitialState::FROM_REST);
    EXPECT_TRUE(requests_->Write(r));
    return request_id;
  }

  /// Sends a stop (`retarget stop`: brake to rest from the current state); returns its id.
  std::uint64_t SendStop(const std::string& vehicle) {
    const std::uint64_t request_id = next_id_++;
    msg::RetargetRequest r;
    r.vehicle_id(vehicle);
    r.request_id(request_id);
    r.stamp_s(dds::WallClockSeconds());
    r.target_angle_rad(0.0);
    r.target_distance(std::numeric_limits<double>::infinity());
    r.initial_state(msg::InitialState::FROM_CURRENT);
    r.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
    EXPECT_TRUE(requests_->Write(r));
    return request_id;
  }

  /// Publishes a raw torque command to the plant (bypassing the executor).
  void SendCommand(const msg::TorqueCommand& command) { EXPECT_TRUE(commands_->Write(command)); }

  /// Waits for a final status of the request (rejected / plan_failed from the planner,
  /// completed / aborted from the executor); nothing on timeout.
  std::optional<msg::RetargetStatus> WaitFinal(const std::string& vehicle, std::uint64_t id,
                                               std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& s : history_[{vehicle, id}].statuses) {
          if (dds::IsFinal(s.state())) return s;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  /// Waits until some status of the request is in `state`.
  bool WaitState(const std::string& vehicle, std::uint64_t id, msg::RetargetState state,
                 std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& s : history_[{vehicle, id}].statuses) {
          if (s.state() == state) return true;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

  /// Arrival time (test's steady clock) of the first status of the request in `state`.
  std::optional<std::chrono::steady_clock::time_point> ArrivalOf(const std::string& vehicle, std::uint64_t id,
                                                                 msg::RetargetState state) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& h = history_[{vehicle, id}].statuses;
    const auto& t = status_arrival_[{vehicle, id}];
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (h[i].state() == state) return t[i];
    }
    return std::nullopt;
  }

  RequestHistory History(const std::string& vehicle, std::uint64_t id) {
    std::lock_guard<std::mutex> lock(mutex_);
    return history_[{vehicle, id}];
  }

  /// Every torque command seen on the bus (the executor's and the test's), in arrival order.
  std::vector<msg::TorqueCommand> AllCommands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_commands_;
  }

  std::vector<msg::RetargetStatus> AllStatuses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_statuses_;
  }

  std::optional<msg::Telemetry> LatestTelemetry(const std::string& vehicle) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = latest_telemetry_.find(vehicle);
    if (it == latest_telemetry_.end()) return std::nullopt;
    return it->second;
  }

  /// Waits for telemetry of `vehicle` newer than `after_sim_time`.
  std::optional<msg::Telemetry> WaitTelemetry(const std::string& vehicle, double after_sim_time,
                                              std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      auto t = LatestTelemetry(vehicle);
      if (t && t->sim_time() > after_sim_time) return t;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  /// Output of every process, for failure messages.
  std::string Describe() const {
    std::string d;
    for (const auto* p : {&plant_, &planner_, &executor_}) {
      if (*p) d += (*p)->Describe() + "\n";
    }
    return d;
  }

 private:
  std::unique_ptr<test::ChildProcess> Start(const std::string& name, const std::string& binary,
                                            std::vector<std::pair<std::string, std::string>> environment = {}) {
    // Each process keeps its journal in a folder of this system's own, the same folder
    // across restarts of the process (docs/PROTOCOL.md).
    std::vector<std::string> argv{binary, "--domain-id", std::to_string(domain_), "--config", config_dir_,
                                  "--duration", "150"};
    if (name != "plant_sim") argv.insert(argv.end(), {"--state-dir", state_dir_ + "/" + name});  // the plant keeps none
    test::ChildProcessOptions child_options;
    child_options.environment = std::move(environment);
    auto child = std::make_unique<test::ChildProcess>(argv, child_options);
    EXPECT_TRUE(child->WaitForStdout(name + ": ready", std::chrono::seconds(20))) << child->Describe();
    return child;
  }

  int domain_;
  std::string config_dir_;
  std::string state_dir_;
  // What the readers' callbacks fill: declared before the readers, so destroyed after them
  // (a callback could otherwise write into a destroyed map while the test tears down).
  std::mutex mutex_;
  std::map<std::pair<std::string, std::uint64_t>, RequestHistory> history_;
  std::map<std::pair<std::string, std::uint64_t>, std::vector<std::chrono::steady_clock::time_point>> status_arrival_;
  std::vector<msg::RetargetStatus> all_statuses_;
  std::map<std::string, msg::Telemetry> latest_telemetry_;
  std::vector<msg::TorqueCommand> all_commands_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RetargetRequest>> requests_;
  std::unique_ptr<dds::Writer<msg::TorqueCommand>> commands_;
  std::unique_ptr<dds::Reader<msg::RetargetStatus>> status_;
  std::unique_ptr<dds::Reader<msg::TorqueSchedule>> schedules_;
  std::unique_ptr<dds::Reader<msg::Telemetry>> telemetry_;
  std::unique_ptr<dds::Reader<msg::TorqueCommand>> commands_seen_;
  std::unique_ptr<test::ChildProcess> plant_, planner_, executor_;
  std::uint64_t next_id_ = 1;
};

/// Every status of one request, one per line, for assertion messages.
inline std::string ShowHistory(const RequestHistory& h) {
  std::string out;
  for (const auto& s : h.statuses) {
    out += "  [" + std::string(dds::ToString(s.source())) + "] " + std::string(dds::ToString(s.state())) + ": " + s.reason().to_string() + "\n";
  }
  return out.empty() ? "  (no status)\n" : out;
}

/// Readable summary of a final status for assertion messages.
inline std::string Show(const std::optional<msg::RetargetStatus>& s) {
  if (!s) return "no final status";
  return std::string(dds::ToString(s->state())) + " [" + std::string(dds::ToString(s->source())) + "]: " + s->reason().to_string() +
         " (planned " + std::to_string(s->planned_time()) + ", achieved " + std::to_string(s->achieved_time()) +
         ", error " + std::to_string(s->pointing_error_rad()) + ", replans " + std::to_string(s->replan_count()) + ")";
}

}  // namespace retarget::e2e
