// Writes the seed corpus of the CDR harnesses (tests/fuzz/corpus/<harness>/seed-*): valid
// samples of each topic type serialised as a writer does, plus a few at the bounds. The YAML
// harnesses' seeds are the shipped config files and hand-written variants (committed as they
// are). Run once when the topic types change:
//   build/tests/fuzz/retarget_fuzz_make_seeds tests/fuzz/corpus
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

using namespace retarget;

namespace {

std::string g_root;

// A vehicle identified in flight: the paper's, 10 % heavier, T2 relative to T1.
msg::VehicleParameters Identified() {
  msg::VehicleParameters v;
  v.identified(true);
  v.inertias({0.275, 0.275, 1.1, 0.4125});
  v.torque_limits({1.0, 1.05});
  v.relative_std(1e-4);
  v.windows(40);
  return v;
}

// Every seed is a valid sample (so the fuzzer starts inside the consumers, past the
// reader-side validation): it must deserialise to a sample SampleProblem accepts.
template <class Message>
void Write(const std::string& harness, const std::string& name, const Message& sample) {
  const std::string bytes = fuzz::Serialize(sample);
  const auto back = fuzz::Deserialize<Message>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  if (!back) fuzz::Finding("seed " + harness + "/" + name + " does not deserialise");
  if (const std::string problem = dds::SampleProblem(*back); !problem.empty()) {
    fuzz::Finding("seed " + harness + "/" + name + " is invalid: " + problem);
  }
  const std::string dir = g_root + "/" + harness;
  mkdir(dir.c_str(), 0755);
  std::ofstream(dir + "/seed-" + name, std::ios::binary) << bytes;
}

msg::TorqueSegment Segment(double start, double end, double u1, double u2) {
  msg::TorqueSegment s;
  s.start_time(start);
  s.end_time(end);
  s.u1(u1);
  s.u2(u2);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  g_root = argv[1];
  mkdir(g_root.c_str(), 0755);

  for (int i = 0; i < 4; ++i) {
    msg::RetargetRequest r;
    r.vehicle_id(std::string("sc-") + static_cast<char>('a' + i));
    r.request_id(100 + i);
    r.stamp_s(1.7e9);
    r.target_angle_rad(0.5 * (i + 1) * (i % 2 ? -1 : 1));
    r.target_distance(i == 3 ? std::numeric_limits<double>::infinity() : 100.0);
    r.initial_state(i % 2 ? msg::InitialState::FROM_CURRENT : msg::InitialState::FROM_REST);
    r.replaces_request_id(i == 2 ? 99 : 0);
    Write("request", std::to_string(i), r);
  }
  {
    // An executor re-plan for the vehicle it identified in flight.
    msg::RetargetRequest r;
    r.vehicle_id("sc-c");
    r.request_id(0x8000000000000001ull);
    r.stamp_s(1.7e9);
    r.target_angle_rad(1.2);
    r.target_distance(100.0);
    r.initial_state(msg::InitialState::FROM_CURRENT);
    r.replaces_request_id(7);
    r.planning_lead_time(0.3);
    r.vehicle(Identified());
    Write("request", "identified", r);
  }
  {
    // `retarget stop`: no target (the CLI sends a direction of 0).
    msg::RetargetRequest r;
    r.vehicle_id("sc-d");
    r.request_id(200);
    r.stamp_s(1.7e9);
    r.target_angle_rad(0.0);
    r.target_distance(std::numeric_limits<double>::infinity());
    r.initial_state(msg::InitialState::FROM_CURRENT);
    r.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
    Write("request", "stop", r);
  }

  {
    msg::TorqueSchedule s;
    s.vehicle_id("sc-c");
    s.request_id(7);
    s.admission_seq(3);
    s.optimal(true);
    s.status(msg::PlanStatus::PLAN_OPTIMAL);
    s.reason("optimal: residual 1e-10");
    s.model(msg::Model::MODEL_C);
    s.target_angle_rad(0.785);
    s.target_distance(100);
    s.final_time(1.2);
    s.segments({Segment(0, 0.4, -1, 1), Segment(0.4, 0.9, 1, 1), Segment(0.9, 1.2, 1, -1)});
    s.u1_switch_times(std::vector<double>{0.4});
    s.u2_switch_times(std::vector<double>{0.9});
    Write("schedule", "0", s);
    s.plan_start_sim_time(12.5);
    s.initial_state({0.1, 0.2, -0.1, 0.05});
    Write("schedule", "1", s);
    std::vector<msg::TorqueSegment> many;
    for (std::size_t k = 0; k < dds::kMaxSegments; ++k) many.push_back(Segment(0.01 * k, 0.01 * (k + 1), 1, -1));
    s.segments(many);
    dds::SetReason(s, std::string(3000, 'r'));
    Write("schedule", "at-bounds", s);
  }
  {
    // A stop: the one-switch brake of model D, and a stop of a vehicle at rest (no segments).
    msg::TorqueSchedule s;
    s.vehicle_id("sc-d");
    s.request_id(200);
    s.admission_seq(4);
    s.optimal(true);
    s.status(msg::PlanStatus::PLAN_OPTIMAL);
    s.reason("stop: rates to zero in minimum time");
    s.model(msg::Model::MODEL_D);
    s.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
    s.target_angle_rad(0.0);
    s.target_distance(std::numeric_limits<double>::infinity());
    s.plan_start_sim_time(9.3);
    s.initial_state({-0.39, 0.24, 1.9, 2.8});
    s.final_time(0.545);
    s.segments({Segment(0, 0.3, -1, -1), Segment(0.3, 0.545, 1, -1)});
    s.u1_switch_times(std::vector<double>{0.3});
    Write("schedule", "stop", s);
    s.final_time(0.0);
    s.segments({});
    s.u1_switch_times(std::vector<double>{});
    Write("schedule", "stop-at-rest", s);
  }

  {
    msg::TorqueCommand c;
    c.vehicle_id("sc-d");
    c.command_id(1);
    c.request_id(7);
    c.target_angle_rad(1.0);
    c.target_distance(100);
    c.segments({Segment(0.2, 0.5, 1, -1), Segment(0.5, 0.8, -1, 1)});
    Write("command", "0", c);
    c.hold(true);
    c.segments({});
    Write("command", "hold", c);
    // A hold stops the torque whatever it carries: its segments are not checked (here
    // overlapping), by the reader as by the plant (a CI fuzz finding had the two disagree).
    c.segments({Segment(0.2, 0.5, 1, -1), Segment(0.4, 0.8, 2, 1)});
    Write("command", "hold-with-overlapping-segments", c);
    c.segments({});
    c.hold(false);
    c.vehicle_id("sc-a");
    c.segments({Segment(0.0, 0.03, 1, 0)});
    Write("command", "1", c);
  }

  {
    msg::Telemetry t;
    t.vehicle_id("sc-b");
    t.sim_time(3.25);
    t.model(msg::Model::MODEL_B);
    t.state({0, 0, 0.3, -0.2});
    t.applied_u({0, 1});
    t.active_request_id(3);
    // What the plant writes: a group's batch (here sc-a's group of the shipped fleet, 3 of them).
    msg::TelemetryBatch b;
    b.group_id("sc-a");
    msg::Telemetry a = t;
    a.vehicle_id("sc-a");
    a.model(msg::Model::MODEL_A);
    msg::Telemetry c = t;
    c.vehicle_id("sc-c");
    c.model(msg::Model::MODEL_C);
    b.samples({a, t, c});
    Write("telemetry", "0", b);
    b.group_id("sc-b");
    b.samples({t});
    Write("telemetry", "one", b);
  }

  {
    msg::RetargetStatus st;
    st.vehicle_id("sc-c");
    st.request_id(7);
    st.admission_seq(2);
    st.source(msg::StatusSource::SOURCE_PLANNER);
    st.state(msg::RetargetState::RECEIVED);
    st.reason("received");
    Write("status", "received", st);
    st.state(msg::RetargetState::PLAN_FAILED);
    st.reason("not converged");
    Write("status", "plan-failed", st);
    st.source(msg::StatusSource::SOURCE_PLANT_SIM);
    st.command_id(4);
    st.state(msg::RetargetState::COMMAND_REFUSED);
    Write("status", "refused", st);
    st.source(msg::StatusSource::SOURCE_EXECUTOR);
    st.state(msg::RetargetState::COMPLETED);
    st.refusal(msg::CommandRefusal::REFUSAL_NONE);
    st.reason("at rest and aligned");
    st.identified_vehicle(Identified());
    Write("status", "completed-identified", st);
  }
  std::printf("seeds written to %s\n", g_root.c_str());
  return 0;
}
