// retarget request for several vehicles (--vehicle A,B,... or --all): one participant, one
// request writer, one status reader and one schedule reader (both filtered to the listed
// vehicles), however many vehicles, so an operator of a fleet of 1,000 starts one process,
// not 1,000. Every request is sent (optionally paced by --rate), each is followed to its end
// (with --wait: a final state; without: the planner's acknowledgement), one line (or JSON
// object) is printed per vehicle as it ends, then a summary: how many completed, the time
// from the first send to the last final state, and p50/p99 of request -> planned and
// request -> completed (wall time of this process: the send to the status's arrival).
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "request_command.hpp"

#include "retarget/common/config.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

namespace retarget::tools {
namespace {

// What the requests ask, for the report lines.
std::string Goal(const RequestArgs& args) {
  if (args.stop) return "brake to rest";
  char text[96];
  std::snprintf(text, sizeof text, "Psi = %g deg, R = %g", args.psi_deg, args.distance);
  return text;
}

using Clock = std::chrono::steady_clock;

/// One vehicle's request as this process saw it.
struct VehicleRequest {
  std::string vehicle;
  bool sent = false;
  Clock::time_point sent_at;
  std::optional<Clock::time_point> received_at, planned_at, final_at;
  std::optional<msg::RetargetStatus> last;  // the newest lifecycle status (planner or executor)
  std::optional<msg::TorqueSchedule> schedule;
  bool done = false;  // final, or (without --wait) acknowledged
  std::string state, reason;  // the outcome as printed
};

/// Samples queued by the readers' callbacks (DDS listener threads: copy and enqueue only),
/// each stamped with its arrival time.
struct Inbox {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::pair<Clock::time_point, msg::RetargetStatus>> statuses;
  std::deque<msg::TorqueSchedule> schedules;
};

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// Nearest-rank percentile of sorted values (q in (0, 1]); NaN when empty.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

struct Latencies {
  std::vector<double> values;  // seconds, sorted by Finish()
  void Finish() { std::sort(values.begin(), values.end()); }
  nlohmann::json Json() const {
    return {{"count", values.size()}, {"p50", JsonNumber(Percentile(values, 0.5))},
            {"p99", JsonNumber(Percentile(values, 0.99))},
            {"max", JsonNumber(values.empty() ? std::numeric_limits<double>::quiet_NaN() : values.back())}};
  }
  std::string Text() const {
    if (values.empty()) return "none";
    char line[160];
    std::snprintf(line, sizeof line, "p50 %.3f s  p99 %.3f s  max %.3f s  (%zu)", Percentile(values, 0.5),
                  Percentile(values, 0.99), values.back(), values.size());
    return line;
  }
};

nlohmann::json OptionalSeconds(const std::optional<Clock::time_point>& at, Clock::time_point from) {
  return at ? nlohmann::json(Seconds(*at - from)) : nlohmann::json(nullptr);
}

/// The vehicles to address: the --vehicle list (checked for repeats) or, with --all, every
/// vehicle of the fleet file. Returns an exit status other than success on a problem.
int ResolveVehicles(const RequestArgs& args, std::vector<std::string>& vehicles) {
  if (!args.all) {
    std::set<std::string> seen;
    for (const std::string& v : args.vehicles) {
      if (!seen.insert(v).second) {
        std::cerr << "retarget request: --vehicle: " << v << " is listed twice (one request per vehicle)\n";
        return kExitUsage;
      }
    }
    vehicles = args.vehicles;
    return kExitSuccess;
  }
  std::string path = args.fleet_file;
  try {
    if (path.empty()) {
      // The fleet the planner serves: planner.yaml's fleet_file (declared for every process,
      // default vehicles.yaml) in the config folder.
      std::string fleet_file = "vehicles.yaml";
      const std::string planner_yaml = config::ConfigPath(args.bus.config_dir, "planner.yaml");
      if (std::ifstream(planner_yaml).good()) {
        fleet_file = config::Settings::Load(planner_yaml).GetString("fleet_file", fleet_file);
      }
      path = config::ConfigPath(args.bus.config_dir, fleet_file);
    }
    for (const config::VehicleConfig& v : config::LoadFleet(path).vehicles) vehicles.push_back(v.id);
  } catch (const std::exception& e) {
    std::cerr << "retarget request: --all: " << e.what() << "\n";
    return kExitEnvironment;
  }
  if (vehicles.empty()) {
    std::cerr << "retarget request: --all: " << path << " lists no vehicle\n";
    return kExitEnvironment;
  }
  return kExitSuccess;
}

}  // namespace

int RunFleetRequest(const RequestArgs& args) {
  std::vector<std::string> vehicles;
  if (const int status = ResolveVehicles(args, vehicles); status != kExitSuccess) return status;

  std::unique_ptr<dds::Participant> participant = JoinForRequest(args);
  if (!participant) return kExitEnvironment;
  auto inbox = std::make_shared<Inbox>();
  dds::Writer<msg::RetargetRequest> writer(*participant);
  // As for one vehicle: durable, so no final state published before the reader matched its
  // writer is missed; other requests' history is skipped by request id.
  dds::ReaderOptions<msg::RetargetStatus> status_options;
  status_options.vehicle_ids = vehicles;
  status_options.receive_durable_history = true;
  status_options.on_sample = [inbox](const msg::RetargetStatus& s) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(inbox->mutex);
    inbox->statuses.emplace_back(now, s);
    inbox->changed.notify_one();
  };
  dds::Reader<msg::RetargetStatus> statuses(*participant, status_options);
  dds::ReaderOptions<msg::TorqueSchedule> schedule_options;
  schedule_options.vehicle_ids = vehicles;
  schedule_options.receive_durable_history = true;
  schedule_options.on_sample = [inbox](const msg::TorqueSchedule& s) {
    std::lock_guard<std::mutex> lock(inbox->mutex);
    inbox->schedules.push_back(s);
  };
  dds::Reader<msg::TorqueSchedule> schedules(*participant, schedule_options);

  if (!WaitForPlanner(args, writer, statuses, schedules)) return kExitEnvironment;

  const std::uint64_t request_id = RequestIdFor(args);
  std::vector<VehicleRequest> requests(vehicles.size());
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    requests[i].vehicle = vehicles[i];
    index.emplace(vehicles[i], i);
  }

  Clock::time_point first_send;  // set when sending starts
  auto print = [&](const VehicleRequest& r) {
    const double tf_planned = r.schedule ? r.schedule->final_time() : (r.last ? r.last->planned_time() : 0.0);
    if (args.json) {
      nlohmann::json j;
      j["vehicle"] = r.vehicle;
      j["request_id"] = request_id;
      j["state"] = r.state;
      j["reason"] = r.reason;
      j["tf_planned"] = tf_planned;
      j["time_executed"] = r.last ? r.last->achieved_time() : 0.0;
      j["pointing_error_rad"] = JsonNumber(r.last ? r.last->pointing_error_rad() : std::numeric_limits<double>::quiet_NaN());
      j["replan_count"] = r.last ? r.last->replan_count() : 0;
      if (r.schedule) j["solve_time_ms"] = r.schedule->solve_time_ms();
      j["sent_after_s"] = Seconds(r.sent_at - first_send);  // after the first request was sent
      j["request_to_received_s"] = OptionalSeconds(r.received_at, r.sent_at);
      j["request_to_planned_s"] = OptionalSeconds(r.planned_at, r.sent_at);
      j["request_to_final_s"] = OptionalSeconds(r.final_at, r.sent_at);
      std::cout << j.dump() << std::endl;
      return;
    }
    std::string detail;
    char part[160];
    if (r.state == "completed") {
      std::snprintf(part, sizeof part, "t_f %.6f, executed %.6f, error %.1e rad, re-plans %u; ", tf_planned,
                    r.last->achieved_time(), r.last->pointing_error_rad(), r.last->replan_count());
      detail += part;
    }
    if (r.planned_at) {
      std::snprintf(part, sizeof part, "planned after %.3f s", Seconds(*r.planned_at - r.sent_at));
      detail += part;
    }
    const auto end = r.final_at ? r.final_at : r.received_at;
    if (end && (r.final_at || !args.wait)) {
      std::snprintf(part, sizeof part, "%s%s after %.3f s", detail.empty() || detail.back() == ' ' ? "" : ", ",
                    r.final_at ? r.state.c_str() : "acknowledged", Seconds(*end - r.sent_at));
      detail += part;
    }
    std::printf("%-12s %-11s %s%s%s%s\n", r.vehicle.c_str(), r.state.c_str(), r.reason.c_str(),
                detail.empty() ? "" : " (", detail.c_str(), detail.empty() ? "" : ")");
    std::fflush(stdout);
  };

  std::size_t ended = 0;
  std::optional<Clock::time_point> last_end;  // the last final state (or acknowledgement)
  auto handle_status = [&](Clock::time_point at, const msg::RetargetStatus& s) {
    if (s.request_id() != request_id) return;  // another request's history
    if (s.source() == msg::StatusSource::SOURCE_PLANT_SIM) return;  // about commands, not the request
    const auto found = index.find(s.vehicle_id().to_string());
    if (found == index.end()) return;
    VehicleRequest& r = requests[found->second];
    if (r.done || !r.sent) return;
    r.last = s;
    if (s.state() == msg::RetargetState::RECEIVED && !r.received_at) r.received_at = at;
    if (s.state() == msg::RetargetState::PLANNED && !r.planned_at) r.planned_at = at;
    const bool final = dds::IsFinal(s.state());
    if (final) r.final_at = at;
    if (final || (!args.wait && s.state() == msg::RetargetState::RECEIVED)) {
      r.done = true;
      r.state = StateName(s.state());
      r.reason = s.reason().to_string();
      last_end = at;
      ++ended;
      print(r);
    }
  };
  auto drain = [&](std::chrono::milliseconds wait) {
    std::deque<std::pair<Clock::time_point, msg::RetargetStatus>> got;
    std::deque<msg::TorqueSchedule> plans;
    {
      std::unique_lock<std::mutex> lock(inbox->mutex);
      if (inbox->statuses.empty() && wait.count() > 0) inbox->changed.wait_for(lock, wait);
      got.swap(inbox->statuses);
      plans.swap(inbox->schedules);
    }
    for (const msg::TorqueSchedule& p : plans) {
      const auto found = index.find(p.vehicle_id().to_string());
      if (found != index.end() && p.request_id() == request_id) requests[found->second].schedule = p;
    }
    for (const auto& [at, s] : got) handle_status(at, s);
  };

  // Send every request (paced by --rate), taking statuses in between so none waits long.
  first_send = Clock::now();
  std::size_t refused = 0;
  for (std::size_t i = 0; i < requests.size() && !dds::ShutdownRequested(); ++i) {
    if (args.rate_per_s > 0.0) {
      const auto due = first_send + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(static_cast<double>(i) / args.rate_per_s));
      while (Clock::now() < due) {
        drain(std::chrono::milliseconds(0));
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(2)));
      }
    }
    VehicleRequest& r = requests[i];
    const msg::RetargetRequest request = MakeRequest(args, r.vehicle, request_id);
    r.sent_at = Clock::now();
    r.sent = writer.Write(request);
    if (!r.sent) {
      ++refused;
      r.done = true;
      r.state = "not_sent";
      r.reason = "DDS refused to publish the request";
      ++ended;
      print(r);
    }
    if (i % 64 == 63) drain(std::chrono::milliseconds(0));
  }
  const Clock::time_point last_send = Clock::now();
  if (!args.json) {
    std::fprintf(stderr, "requests %llu sent to %zu vehicles in %.3f s: %s\n",
                 static_cast<unsigned long long>(request_id), requests.size() - refused, Seconds(last_send - first_send),
                 Goal(args).c_str());
  }

  const auto deadline = last_send + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(args.timeout_s));
  while (ended < requests.size() && !dds::ShutdownRequested() && Clock::now() < deadline) {
    drain(std::chrono::milliseconds(20));
  }
  drain(std::chrono::milliseconds(0));

  // Those that did not end: as for one vehicle, "timeout" (with the state reached) or
  // "no_answer".
  for (VehicleRequest& r : requests) {
    if (r.done) continue;
    if (!r.last) {
      r.state = "no_answer";
      r.reason = dds::ShutdownRequested() ? "interrupted" : "no status within " + std::to_string(args.timeout_s) + " s";
    } else if (dds::ShutdownRequested()) {
      r.state = StateName(r.last->state());
      r.reason = r.last->reason().to_string();
    } else {
      r.state = "timeout";
      r.reason = "request still " + std::string(StateName(r.last->state())) + " after " +
                 std::to_string(args.timeout_s) + " s: " + r.last->reason().to_string();
    }
    print(r);
  }

  // The summary.
  std::map<std::string, int> by_state;
  Latencies to_planned, to_completed;
  int completed = 0, received = 0;
  for (const VehicleRequest& r : requests) {
    ++by_state[r.state];
    if (r.state == "completed") ++completed;
    if (r.received_at) ++received;
    if (r.planned_at) to_planned.values.push_back(Seconds(*r.planned_at - r.sent_at));
    if (r.state == "completed" && r.final_at) to_completed.values.push_back(Seconds(*r.final_at - r.sent_at));
  }
  to_planned.Finish();
  to_completed.Finish();
  const double span = last_end ? Seconds(*last_end - first_send) : std::numeric_limits<double>::quiet_NaN();
  const int total = static_cast<int>(requests.size());
  if (args.json) {
    nlohmann::json s;
    s["vehicles"] = total;
    s["sent"] = total - static_cast<int>(refused);
    s["completed"] = completed;
    s["received"] = received;
    s["states"] = by_state;
    s["wait"] = args.wait;
    s["send_duration_s"] = Seconds(last_send - first_send);
    s["first_send_to_last_end_s"] = JsonNumber(span);
    s["request_to_planned_s"] = to_planned.Json();
    s["request_to_completed_s"] = to_completed.Json();
    std::cout << nlohmann::json{{"summary", s}}.dump() << std::endl;
  } else {
    std::string states;
    for (const auto& [state, count] : by_state) states += (states.empty() ? "" : ", ") + state + " " + std::to_string(count);
    std::printf("\n%s of %d vehicles (%s), request %llu\n", args.stop ? "Stop" : "Retarget", total,
                Goal(args).c_str(), static_cast<unsigned long long>(request_id));
    if (args.wait) {
      std::printf("  completed                  %d/%d (%s)\n", completed, total, states.c_str());
    } else {
      std::printf("  received                   %d/%d (%s)\n", received, total, states.c_str());
    }
    std::printf("  sending took               %.3f s\n", Seconds(last_send - first_send));
    std::printf("  first send -> last %-8s %.3f s\n", args.wait ? "final" : "ack", span);
    std::printf("  request -> planned         %s\n", to_planned.Text().c_str());
    if (args.wait) std::printf("  request -> completed       %s\n", to_completed.Text().c_str());
  }
  if (args.wait) return completed == total ? kExitSuccess : kExitNegative;
  return by_state["received"] == total ? kExitSuccess : kExitNegative;
}

}  // namespace retarget::tools
