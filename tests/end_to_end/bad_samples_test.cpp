// Every reader validates what it takes (issue 9): samples the generated types would accept
// but that must not be acted on, sent with raw DDS writers. A bad request is answered with a
// REJECTED status and the reason, a bad command with the plant's COMMAND_REFUSED and its
// refusal kind; bad telemetry, schedules and statuses are dropped with a line on stderr and
// counted. Every process keeps running and a good request still completes.
#include "raw_writer.hpp"
#include "system_fixture.hpp"

#include <limits>

namespace retarget::e2e {
namespace {

using namespace std::chrono_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A vehicle whose id is exactly at the IDL bound: an id with more characters is cut to it on
// receipt by the generated fixed_string<64>, so without the reader's check a request or
// command for "<it>-intruder" would be taken for it.
const std::string kLongId(64, 'L');

void AddLongIdVehicle(const std::string& config_dir) {
  EditConfig(config_dir, "vehicles.yaml", "  - id: sc-d\n",
             "  - id: " + kLongId +
                 "\n    model: C\n    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
                 "    torque_limits: {shoulder: 1.0, elbow: 1.0}\n    initial_state: [0, 0, 0, 0]\n  - id: sc-d\n");
}

dds::ParticipantOptions RawOptions(const System& system) {
  dds::ParticipantOptions options;
  options.domain_id = system.domain();
  options.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
  options.name = "e2e-raw";
  return options;
}

msg::RetargetRequest Request(std::uint64_t id) {
  msg::RetargetRequest r;
  r.vehicle_id("sc-c");
  r.request_id(id);
  r.stamp_s(dds::WallClockSeconds());
  r.target_angle_rad(0.5);
  r.target_distance(100.0);
  r.initial_state(msg::InitialState::FROM_REST);
  return r;
}

template <class Message>
std::string Payload(const Message& m) {
  return PayloadWithVehicleId(m, std::string(m.vehicle_id()));
}

std::string BatchPayload(const msg::TelemetryBatch& batch) {
  dds::TopicTraits<msg::TelemetryBatch>::PubSubType type;
  msg::TelemetryBatch copy = batch;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) throw std::runtime_error("BatchPayload: does not serialise");
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Waits until `process`'s stderr contains `text`.
bool WaitForStderr(test::ChildProcess& process, const std::string& text, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (Contains(process.ReadStderr(), text)) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

// Every process keeps running and a good request still completes.
void ExpectEveryProcessStillServes(System& system) {
  const std::uint64_t good = system.Send("sc-c", 30.0);
  const auto final = system.WaitFinal("sc-c", good, 60s);
  ASSERT_TRUE(final) << system.Describe();
  EXPECT_EQ(final->state(), msg::RetargetState::COMPLETED) << Show(final);
  EXPECT_TRUE(system.plant().IsRunning());
  EXPECT_TRUE(system.planner().IsRunning());
  EXPECT_TRUE(system.executor().IsRunning());
}

template <class Writer>
void WaitMatched(Writer& writer, int readers) {
  for (int i = 0; i < 500 && writer.MatchedReaders() < readers; ++i) std::this_thread::sleep_for(20ms);
  ASSERT_GE(writer.MatchedReaders(), readers);
}

TEST(EndToEnd, BadRequestsAndCommandsAreAnsweredWithReasons) {
  System system(RETARGET_TEST_NAME, AddLongIdVehicle);
  RawWriter requests(RawOptions(system), "retarget/request", "retarget::msg::RetargetRequest", "request_writer");
  RawWriter commands(RawOptions(system), "retarget/command", "retarget::msg::TorqueCommand", "command_writer");
  WaitMatched(requests, 1);  // the planner
  WaitMatched(commands, 3);  // the plant (not durable: it must be matched), the planner, the test

  struct RequestCase {
    msg::RetargetRequest request;
    std::string sent_id;      // the id on the wire
    std::string answered_id;  // the id the status carries (cut to the bound)
    std::string reason;
  };
  std::vector<RequestCase> cases;
  {
    msg::RetargetRequest r = Request(910001);
    r.initial_state(static_cast<msg::InitialState>(7));
    cases.push_back({r, "sc-c", "sc-c", "invalid request: initial_state 7 is not a value of the enum"});
  }
  {
    msg::RetargetRequest r = Request(910002);
    r.stamp_s(kNaN);
    cases.push_back({r, "sc-c", "sc-c", "invalid request: stamp_s is not finite"});
  }
  // Cut to a vehicle of the fleet on receipt: without the check it would be planned and flown.
  cases.push_back({Request(910003), kLongId + "-intruder", kLongId,
                   "invalid request: vehicle id of 73 characters, more than the IDL bound of 64 (cut on receipt to '" +
                       kLongId + "')"});
  cases.push_back({Request(910004), std::string("sc-c\0-intruder", 14), "sc-c",
                   "invalid request: vehicle id holds a NUL character at position 5 (cut on receipt to 'sc-c')"});
  for (const RequestCase& c : cases) {
    ASSERT_TRUE(requests.Write(PayloadWithVehicleId(c.request, c.sent_id), c.sent_id));
    const auto s = system.WaitFinal(c.answered_id, c.request.request_id(), 10s);
    ASSERT_TRUE(s) << c.reason << "\n" << system.Describe();
    EXPECT_EQ(s->state(), msg::RetargetState::REJECTED) << Show(s);
    EXPECT_EQ(s->reason().to_string(), c.reason) << Show(s);
    // Nothing else was said about it: not received, not planned.
    for (const auto& other : system.History(c.answered_id, c.request.request_id()).statuses) {
      EXPECT_EQ(other.state(), msg::RetargetState::REJECTED) << Show(std::optional<msg::RetargetStatus>(other));
    }
  }

  struct CommandCase {
    std::string sent_id;
    std::string answered_id;
    msg::CommandRefusal refusal;
    std::string reason;
  };
  const std::vector<CommandCase> command_cases = {
      {kLongId + "-intruder", kLongId, msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID,
       "refused (bad_vehicle_id): vehicle id of 73 characters, more than the IDL bound of 64"},
      {"sc-d", "sc-d", msg::CommandRefusal::REFUSAL_TORQUE_BEYOND_LIMIT,
       "refused (torque_beyond_limit): segment 0: u1 = 2 is beyond the torque limit"},
  };
  const auto before = system.WaitTelemetry(kLongId, -1.0, 10s);
  ASSERT_TRUE(before) << system.Describe();
  std::uint64_t command_id = 5000;
  for (const CommandCase& c : command_cases) {
    const double now = system.LatestTelemetry("sc-d")->sim_time();
    msg::TorqueCommand command;
    command.command_id(++command_id);
    command.target_angle_rad(1.0);
    command.target_distance(100.0);
    msg::TorqueSegment s;
    s.start_time(now + 0.5);
    s.end_time(now + 1.5);
    s.u1(c.refusal == msg::CommandRefusal::REFUSAL_TORQUE_BEYOND_LIMIT ? 2.0 : 1.0);
    s.u2(0.0);
    command.segments().push_back(s);
    ASSERT_TRUE(commands.Write(PayloadWithVehicleId(command, c.sent_id), c.sent_id));
    std::optional<msg::RetargetStatus> refusal;
    for (int i = 0; i < 500 && !refusal; ++i) {
      for (const auto& st : system.AllStatuses()) {
        if (st.source() == msg::StatusSource::SOURCE_PLANT_SIM && st.command_id() == command_id) refusal = st;
      }
      std::this_thread::sleep_for(10ms);
    }
    if (!refusal) {
      std::string seen;
      for (const auto& st : system.AllStatuses()) {
        if (st.source() == msg::StatusSource::SOURCE_PLANT_SIM) seen += Show(std::optional<msg::RetargetStatus>(st)) + "\n";
      }
      FAIL() << c.reason << "\nthe plant's statuses:\n" << seen << system.Describe();
    }
    EXPECT_EQ(refusal->vehicle_id(), c.answered_id);
    EXPECT_EQ(refusal->state(), msg::RetargetState::COMMAND_REFUSED) << Show(refusal);
    EXPECT_EQ(refusal->refusal(), c.refusal) << Show(refusal);
    EXPECT_TRUE(Contains(refusal->reason().to_string(), c.reason)) << Show(refusal);
  }
  // An id no status can carry (every reader drops it): refused, logged, not answered.
  {
    msg::TorqueCommand command;
    command.command_id(++command_id);
    command.hold(true);
    command.target_distance(100.0);
    ASSERT_TRUE(commands.Write(PayloadWithVehicleId(command, "sc d"), "sc d"));
    EXPECT_TRUE(WaitForStderr(system.plant(),
                              "plant_sim: not answered (no reader takes a status for this vehicle id): 'sc d': command " +
                                  std::to_string(command_id) + " refused (bad_vehicle_id): vehicle id character 3 is not allowed",
                              10s))
        << system.Describe();
    ASSERT_TRUE(requests.Write(PayloadWithVehicleId(Request(910005), "sc c"), "sc c"));
    EXPECT_TRUE(WaitForStderr(system.planner(),
                              "planner: not answered (no reader takes a status for this vehicle id): request 910005 of 'sc "
                              "c': vehicle id character 3 is not allowed",
                              10s))
        << system.Describe();
  }
  // The vehicle at the bound never moved: the intruder's command was not flown on it.
  const auto after = system.WaitTelemetry(kLongId, before->sim_time() + 2.0, 10s);
  ASSERT_TRUE(after) << system.Describe();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(after->state()[i], before->state()[i]) << "x" << i + 1;
  EXPECT_EQ(after->active_command_id(), 0u);

  ExpectEveryProcessStillServes(system);
}

TEST(EndToEnd, BadTelemetrySchedulesAndStatusesAreDroppedLoggedAndCounted) {
  System system(RETARGET_TEST_NAME);
  RawWriter telemetry(RawOptions(system), "retarget/telemetry", "retarget::msg::TelemetryBatch", "telemetry_writer");
  RawWriter schedules(RawOptions(system), "retarget/schedule", "retarget::msg::TorqueSchedule", "schedule_writer");
  RawWriter statuses(RawOptions(system), "retarget/status", "retarget::msg::RetargetStatus", "status_writer");
  WaitMatched(telemetry, 3);  // planner, executor, the test
  WaitMatched(schedules, 2);  // executor, the test
  WaitMatched(statuses, 3);   // planner, executor, the test

  msg::Telemetry t;
  t.vehicle_id("sc-a");
  t.sim_time(1.0);
  t.model(msg::Model::MODEL_A);
  t.state({0.0, kNaN, 0.0, 0.0});
  // Telemetry travels in batches (one per group of vehicles): each sample is checked on its own.
  msg::TelemetryBatch batch;
  batch.group_id("sc-a");
  batch.samples({t});
  ASSERT_TRUE(telemetry.Write(BatchPayload(batch), "sc-a"));
  const std::string dropped_telemetry =
      "dropped an invalid sample on retarget/telemetry (vehicle 'sc-a'): the state is not finite (1 invalid so far)";
  EXPECT_TRUE(WaitForStderr(system.executor(), "executor: " + dropped_telemetry, 10s)) << system.Describe();
  EXPECT_TRUE(WaitForStderr(system.planner(), "planner: " + dropped_telemetry, 10s)) << system.Describe();
  // A vehicle id beyond the bound inside a batch is not cut on receipt (the type does not bound
  // it): it is refused by its length. (After the readers' 5 s between two logged invalid samples.)
  std::this_thread::sleep_for(5500ms);
  t.state({0.0, 0.0, 0.0, 0.0});
  t.vehicle_id(std::string(70, 'v'));
  batch.samples({t});
  ASSERT_TRUE(telemetry.Write(BatchPayload(batch), "sc-a"));
  // (The log shows an id of at most 64 characters.)
  const std::string long_id = "dropped an invalid sample on retarget/telemetry (vehicle '" + std::string(64, 'v') +
                              "...'): vehicle id is 70 characters long; at most 64 are allowed (the DDS key bound) (2 "
                              "invalid so far)";
  EXPECT_TRUE(WaitForStderr(system.executor(), "executor: " + long_id, 10s)) << system.Describe();

  // An "optimal" schedule with a torque beyond the limit for a request nobody made: the
  // executor must not start it.
  msg::TorqueSchedule s;
  s.vehicle_id("sc-c");
  s.request_id(920001);
  s.admission_seq(1000);
  s.optimal(true);
  s.status(msg::PlanStatus::PLAN_OPTIMAL);
  s.model(msg::Model::MODEL_C);
  s.target_angle_rad(0.5);
  s.target_distance(100.0);
  s.final_time(1.0);
  s.plan_start_sim_time(-1.0);
  msg::TorqueSegment segment;
  segment.start_time(0.0);
  segment.end_time(1.0);
  segment.u1(5.0);
  segment.u2(1.0);
  s.segments().push_back(segment);
  ASSERT_TRUE(schedules.Write(Payload(s), "sc-c"));
  EXPECT_TRUE(WaitForStderr(system.executor(),
                            "executor: dropped an invalid sample on retarget/schedule (vehicle 'sc-c'): segment 0: |u1| "
                            "and |u2| must be <= 1 (1 invalid so far)",
                            10s))
      << system.Describe();

  msg::RetargetStatus st;
  st.vehicle_id("sc-b");
  st.request_id(920002);
  st.source(msg::StatusSource::SOURCE_PLANNER);
  st.state(static_cast<msg::RetargetState>(99));
  st.reason("forged");
  ASSERT_TRUE(statuses.Write(Payload(st), "sc-b"));
  const std::string dropped_status =
      "dropped an invalid sample on retarget/status (vehicle 'sc-b'): state 99 is not a value of the enum (1 invalid "
      "so far)";
  EXPECT_TRUE(WaitForStderr(system.executor(), "executor: " + dropped_status, 10s)) << system.Describe();
  EXPECT_TRUE(WaitForStderr(system.planner(), "planner: " + dropped_status, 10s)) << system.Describe();

  std::this_thread::sleep_for(1s);
  for (const auto& status : system.History("sc-c", 920001).statuses) {
    ADD_FAILURE() << "the invalid schedule was acted on: " << Show(std::optional<msg::RetargetStatus>(status));
  }
  for (const auto& c : system.AllCommands()) EXPECT_NE(c.request_id(), 920001u) << "a command flew the invalid schedule";

  ExpectEveryProcessStillServes(system);
}

}  // namespace
}  // namespace retarget::e2e
