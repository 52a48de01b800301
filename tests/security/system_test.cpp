// security.system (issue 12): the three processes with DDS Security on their own domain, the
// test's client authenticated as the operator, and intruders run as separate processes
// (retarget_security_probe) that meet the system only over the network:
//   - a secure nominal retarget completes;
//   - a participant without credentials sees no telemetry, and its request and its forged
//     TorqueCommand have no effect (nothing planned, the vehicle does not move);
//   - the operator identity cannot publish a TorqueCommand: its writer is refused, and an
//     operator whose host lies about the governance gets a writer that no plant matches;
//   - an identity signed by another CA (same subject names) is refused;
//   - an expired permissions document is refused, locally and by the participants that meet
//     its holder after the expiry;
//   - a revoked identity is refused by the participants that load the CRL.
// One PKI and one system for the whole program (each test uses its own vehicle).
//
// Each protection can be removed on purpose to see its test fail (docs/SECURITY.md):
//   RETARGET_SECURITY_TEST_WEAKEN=insecure | operator-commands | no-command-access-control |
//                                 trust-other-ca | valid-permissions | no-revocation
#include "security_test_support.hpp"

#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/security.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/domain_id.hpp"

#include <gtest/gtest.h>

#include <signal.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

namespace retarget::security_test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr double kPi = 3.14159265358979323846;
// How long every probe listens, the control probe with the operator's identity and each
// intruder alike, so that the control shows the window is long enough. 6 s was not always:
// clean-clone CI (c8c62c7, an idle machine) saw the control hear status and schedules but no
// telemetry in 6 s, its secure handshake with the plant not yet done (Fast DDS 2.9.1 resends
// lost handshake messages at doubling intervals: 1, 2, 4, 8 s ...).
constexpr int kProbeListenS = 20;
const std::string kRetarget = RETARGET_PROCESS_RETARGET;
const std::string kProbe = RETARGET_PROCESS_RETARGET_SECURITY_PROBE;

std::string Weakening() {
  const char* w = std::getenv("RETARGET_SECURITY_TEST_WEAKEN");
  return w == nullptr ? "" : w;
}
bool Weakened(const char* mode) { return Weakening() == mode; }

/// The test's own participant: the operator (or no security when weakened to "insecure").
class Client {
 public:
  Client(int domain, const std::string& security_dir) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    o.name = "security-test-operator";
    if (!security_dir.empty()) {
      o.security_dir = security_dir;
      o.security_identity = "operator";
    }
    participant = std::make_unique<dds::Participant>(o);
    requests = std::make_unique<dds::Writer<msg::RetargetRequest>>(*participant);
    dds::ReaderOptions<msg::RetargetStatus> so;
    so.on_sample = [this](const msg::RetargetStatus& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      statuses_.push_back(s);
    };
    status = std::make_unique<dds::Reader<msg::RetargetStatus>>(*participant, so);
    dds::ReaderOptions<msg::TorqueSchedule> sc;
    sc.on_sample = [this](const msg::TorqueSchedule& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      schedules_.push_back(s);
    };
    schedules = std::make_unique<dds::Reader<msg::TorqueSchedule>>(*participant, sc);
    dds::ReaderOptions<msg::Telemetry> to;
    to.on_sample = [this](const msg::Telemetry& t) {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_[t.vehicle_id()] = t;
      active_commands_[t.vehicle_id()].insert(t.active_command_id());
      ++telemetry_count_;
    };
    telemetry = std::make_unique<dds::Reader<msg::Telemetry>>(*participant, to);
  }

  std::uint64_t Send(const std::string& vehicle, double psi_deg, std::uint64_t id) {
    msg::RetargetRequest r;
    r.vehicle_id(vehicle);
    r.request_id(id);
    r.stamp_s(dds::WallClockSeconds());
    r.target_angle_rad(psi_deg * kPi / 180.0);
    r.target_distance(100.0);
    r.initial_state(msg::InitialState::FROM_REST);
    EXPECT_TRUE(requests->Write(r));
    return id;
  }

  /// Every status about request `id` of `vehicle`, or about command `command_id` (if non-zero).
  std::vector<msg::RetargetStatus> StatusesAbout(const std::string& vehicle, std::uint64_t id,
                                                 std::uint64_t command_id = 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<msg::RetargetStatus> out;
    for (const auto& s : statuses_) {
      if (s.vehicle_id() == vehicle && ((id != 0 && s.request_id() == id) || (command_id != 0 && s.command_id() == command_id))) {
        out.push_back(s);
      }
    }
    return out;
  }
  bool ScheduleFor(const std::string& vehicle, std::uint64_t id) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& s : schedules_) {
      if (s.vehicle_id() == vehicle && s.request_id() == id) return true;
    }
    return false;
  }
  std::optional<msg::RetargetStatus> WaitFinal(const std::string& vehicle, std::uint64_t id, std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      for (const auto& s : StatusesAbout(vehicle, id)) {
        if (dds::IsFinal(s.state())) return s;
      }
      std::this_thread::sleep_for(10ms);
    }
    return std::nullopt;
  }
  std::optional<msg::Telemetry> Latest(const std::string& vehicle) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = latest_.find(vehicle);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }
  std::optional<msg::Telemetry> WaitTelemetry(const std::string& vehicle, double after, std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      auto t = Latest(vehicle);
      if (t && t->sim_time() > after) return t;
      std::this_thread::sleep_for(10ms);
    }
    return std::nullopt;
  }
  bool CommandEverActive(const std::string& vehicle, std::uint64_t command_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    return active_commands_[vehicle].count(command_id) > 0;
  }

  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<msg::RetargetRequest>> requests;
  std::unique_ptr<dds::Reader<msg::RetargetStatus>> status;
  std::unique_ptr<dds::Reader<msg::TorqueSchedule>> schedules;
  std::unique_ptr<dds::Reader<msg::Telemetry>> telemetry;

 private:
  std::mutex mutex_;
  std::vector<msg::RetargetStatus> statuses_;
  std::vector<msg::TorqueSchedule> schedules_;
  std::map<std::string, msg::Telemetry> latest_;
  std::map<std::string, std::set<std::uint64_t>> active_commands_;
  int telemetry_count_ = 0;
};

/// The PKI, the forged folders, the running secure system and the client.
struct Environment {
  std::string root, pki, other, rogue, tampered, config, state;
  int domain = 0;
  std::unique_ptr<Client> client;
  std::unique_ptr<test::ChildProcess> plant, planner, executor;

  Environment() {
    root = test::MakeTempDir("retarget-security-system");
    pki = root + "/pki";
    other = root + "/other";
    // The other PKI uses the same name: every subject (CAs included) is the same as ours, only
    // the keys differ. That is what an intruder who copied our public certificates can make.
    MustRun({kRetarget, "security", "init", pki, "--name", "retarget-test"});
    MustRun({kRetarget, "security", "init", other, "--name", "retarget-test"});
    MustRun({kRetarget, "security", "add-operator", pki, "expired"});
    const std::time_t now = std::time(nullptr);
    if (!Weakened("valid-permissions")) {
      MustRun({kRetarget, "security", "permissions", pki, "operator-expired", "--not-before", LocalTime(now - 3 * 86400),
               "--not-after", LocalTime(now - 86400)});
    }

    // An identity of the other CA with our operator's subject, our permissions CA, governance
    // and operator permissions (public documents: they travel in every handshake). It trusts
    // both identity CAs, so only our side's check can refuse it.
    rogue = root + "/rogue";
    WriteFile(rogue + "/identity_ca.pem", test::ReadFile(other + "/identity_ca.pem") + test::ReadFile(pki + "/identity_ca.pem"));
    CopyFile(pki + "/permissions_ca.pem", rogue + "/permissions_ca.pem");
    CopyFile(pki + "/governance.p7s", rogue + "/governance.p7s");
    CopyIdentity(other, rogue, "operator");
    CopyFile(pki + "/operator/permissions.p7s", rogue + "/operator/permissions.p7s");

    // A compromised operator host: the real operator identity and permissions, but a local
    // governance (signed by a CA of its own, which it added to its own trust file after ours,
    // so our permissions still verify and still name our CA) that turns off write access
    // control on retarget/command, so Fast DDS lets it create the command writer.
    tampered = root + "/tampered";
    MustRun({"/usr/bin/openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
             "-keyout", root + "/host_ca.key", "-out", root + "/host_ca.pem", "-days", "30", "-subj",
             "/O=compromised host/CN=host CA", "-addext", "keyUsage=critical,digitalSignature,keyCertSign"});
    CopyFile(pki + "/identity_ca.pem", tampered + "/identity_ca.pem");
    WriteFile(tampered + "/permissions_ca.pem",
              test::ReadFile(pki + "/permissions_ca.pem") + test::ReadFile(root + "/host_ca.pem"));
    WriteFile(tampered + "/governance.xml", WithoutCommandWriteAccessControl(test::ReadFile(pki + "/governance.xml")));
    Sign(tampered + "/governance.xml", tampered + "/governance.p7s", root + "/host_ca.pem", root + "/host_ca.key");
    CopyIdentity(pki, tampered, "operator");

    ApplyWeakening();

    domain = test::UniqueDomainId(RETARGET_TEST_NAME);
    config = test::MakeTempDir("retarget-security-config");
    state = test::MakeTempDir("retarget-security-state");
    for (const char* file : {"vehicles.yaml", "plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
      CopyFile(std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file, config + "/" + file);
    }
    const std::string security = Weakened("insecure") ? "" : pki;
    client = std::make_unique<Client>(domain, security);
    plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM);
    planner = Start("planner", RETARGET_PROCESS_PLANNER);
    executor = Start("executor", RETARGET_PROCESS_EXECUTOR);
    if (!client->requests->WaitForReaders(1, 30s)) throw std::runtime_error("the planner never matched\n" + Describe());
    for (const char* vehicle : {"sc-a", "sc-b", "sc-c", "sc-d"}) {
      if (!client->WaitTelemetry(vehicle, -1.0, 30s)) throw std::runtime_error(std::string("no telemetry of ") + vehicle + "\n" + Describe());
    }
    // Every pair of processes must have authenticated before the tests start. Fast DDS 2.9.1
    // sends handshake messages best-effort and resends a lost one after 0.5 s (each later step
    // after twice the previous step's period), so under load one pair (seen: executor-plant)
    // can take more than 5 s after "ready"; after several lost messages in a row the gaps are
    // tens of seconds (seen once in a clean-clone CI run while netns.multihost loaded the
    // machine: the client had not heard the executor's statuses 60 s after start, though the
    // executor completed the warm-up retargets with the secure plant and planner). A warm-up
    // retarget on sc-c shows the whole chain works; it is retried while it ends for lack of a
    // connection, for at most 150 s (a setup bound: no test below asserts on handshake time).
    const auto give_up = std::chrono::steady_clock::now() + 150s;
    for (std::uint64_t id = 1;; ++id) {
      client->Send("sc-c", 10.0 * static_cast<double>(id), id);
      const auto final_status = client->WaitFinal("sc-c", id, 20s);
      if (final_status && final_status->state() == msg::RetargetState::COMPLETED) break;
      if (std::chrono::steady_clock::now() > give_up) {
        throw std::runtime_error("the warm-up retarget never completed: " +
                                 (final_status ? final_status->reason().to_string() : std::string("no final status")) +
                                 "\n" + Describe());
      }
      std::fprintf(stderr, "security.system: warm-up retarget %llu ended '%s'; the system is still connecting, again\n",
                   static_cast<unsigned long long>(id),
                   final_status ? final_status->reason().to_string().c_str() : "without a final status");
    }
  }

  ~Environment() {
    for (auto* p : {&executor, &planner, &plant}) {
      if (*p) (*p)->Stop();
    }
    client.reset();
    std::error_code ignored;
    for (const std::string* dir : {&root, &config, &state}) {
      if (!dir->empty()) fs::remove_all(*dir, ignored);
    }
  }

  static std::string WithoutCommandWriteAccessControl(const std::string& governance) {
    const auto rule = governance.find("<topic_expression>retarget/command</topic_expression>");
    if (rule == std::string::npos) throw std::runtime_error("no retarget/command rule in the governance");
    const std::string on = "<enable_write_access_control>true</enable_write_access_control>";
    const auto at = governance.find(on, rule);
    if (at == std::string::npos) throw std::runtime_error("retarget/command has no write access control");
    std::string out = governance;
    return out.replace(at, on.size(), "<enable_write_access_control>false</enable_write_access_control>");
  }

  void ApplyWeakening() {
    const std::string w = Weakening();
    if (w.empty() || w == "insecure" || w == "valid-permissions" || w == "no-revocation") return;
    if (w == "operator-commands") {
      // The operator's permissions also grant publishing commands.
      const std::string templ = root + "/operator-commands.xml";
      WriteFile(templ, Replace(test::ReadFile(std::string(RETARGET_SECURITY_TEMPLATES) + "/permissions/operator.xml"),
                               "<topic>retarget/request</topic>",
                               "<topic>retarget/request</topic><topic>retarget/command</topic>"));
      MustRun({"/bin/bash", RETARGET_SECURITY_SCRIPT, "permissions", pki, "operator", "--template", templ});
    } else if (w == "no-command-access-control") {
      WriteFile(pki + "/governance.xml", WithoutCommandWriteAccessControl(test::ReadFile(pki + "/governance.xml")));
      Sign(pki + "/governance.xml", pki + "/governance.p7s", pki + "/permissions_ca.pem", pki + "/ca/permissions_ca.key");
    } else if (w == "trust-other-ca") {
      WriteFile(pki + "/identity_ca.pem", test::ReadFile(pki + "/identity_ca.pem") + test::ReadFile(other + "/identity_ca.pem"));
    } else {
      throw std::runtime_error("unknown RETARGET_SECURITY_TEST_WEAKEN '" + w + "'");
    }
    std::fprintf(stderr, "security.system: WEAKENED ON PURPOSE (%s): some tests must fail\n", w.c_str());
  }

  // The executor takes its security folder from the settings key security_dir (a path
  // relative to the config folder), the others from --security: both ways are exercised by
  // every test below.
  std::unique_ptr<test::ChildProcess> Start(const std::string& name, const std::string& binary) {
    std::vector<std::string> argv{binary, "--domain-id", std::to_string(domain), "--config", config, "--duration", "200"};
    if (name != "plant_sim") argv.insert(argv.end(), {"--state-dir", state + "/" + name});
    if (!Weakened("insecure")) {
      if (name == "executor") {
        const std::string relative = std::filesystem::relative(pki, config).string();
        const std::string yaml = config + "/executor.yaml";
        std::string text = test::ReadFile(yaml);
        const std::string key = "\nsecurity_dir: \"\"\n";
        if (text.find(key) == std::string::npos) throw std::runtime_error("no empty security_dir in " + yaml);
        text.replace(text.find(key), key.size(), "\nsecurity_dir: \"" + relative + "\"\n");
        WriteFile(yaml, text);
      } else {
        argv.insert(argv.end(), {"--security", pki});
      }
    }
    auto child = std::make_unique<test::ChildProcess>(argv);
    if (!child->WaitForStdout(name + ": ready", 30s)) throw std::runtime_error(name + " not ready\n" + child->Describe());
    return child;
  }

  std::string Describe() const {
    std::string d;
    for (const auto* p : {&plant, &planner, &executor}) {
      if (*p) d += (*p)->Describe() + "\n";
    }
    return d;
  }

  /// Runs the probe on the system's domain to completion.
  Outcome Probe(std::vector<std::string> args, int listen_s = kProbeListenS) const {
    std::vector<std::string> argv{kProbe, "--domain-id", std::to_string(domain), "--config", config, "--listen",
                                  std::to_string(listen_s)};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunToCompletion(argv, std::chrono::seconds(listen_s + 60));
  }
};

Environment* g_env = nullptr;
std::string g_env_error;

class SecureSystem : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      g_env = new Environment();
    } catch (const std::exception& e) {
      g_env_error = e.what();
    }
  }
  static void TearDownTestSuite() {
    delete g_env;
    g_env = nullptr;
  }
  void SetUp() override { ASSERT_NE(g_env, nullptr) << "the secure system did not come up: " << g_env_error; }

  /// The vehicle has not moved and never ran `command_id` while we watched.
  static void ExpectUntouched(const std::string& vehicle, const msg::Telemetry& before, std::uint64_t command_id) {
    Client& c = *g_env->client;
    const auto after = c.WaitTelemetry(vehicle, before.sim_time() + 0.5, 5s);
    ASSERT_TRUE(after) << "no telemetry of " << vehicle;
    for (int i = 0; i < 4; ++i) EXPECT_EQ(after->state()[i], before.state()[i]) << vehicle << " moved: x" << i + 1;
    EXPECT_EQ(after->applied_u()[0], 0.0) << vehicle;
    EXPECT_EQ(after->applied_u()[1], 0.0) << vehicle;
    EXPECT_FALSE(c.CommandEverActive(vehicle, command_id)) << "the plant flew forged command " << command_id;
    EXPECT_TRUE(c.StatusesAbout(vehicle, 0, command_id).empty())
        << "the plant received forged command " << command_id << " (it reported on it)";
  }
};

// The settings key names a folder that is not there: the process stops with an error naming
// the folder, never starts without security.
TEST(SecuritySettings, AMissingSecurityDirInTheSettingsIsAnErrorNamingIt) {
  const std::string config = test::MakeTempDir("retarget-security-missing");
  for (const char* file : {"vehicles.yaml", "executor.yaml", "dds_profiles.xml"}) {
    CopyFile(std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file, config + "/" + file);
  }
  const std::string yaml = config + "/executor.yaml";
  std::string text = test::ReadFile(yaml);
  const std::string key = "\nsecurity_dir: \"\"\n";
  ASSERT_NE(text.find(key), std::string::npos) << yaml;
  text.replace(text.find(key), key.size(), "\nsecurity_dir: no-such-pki\n");
  WriteFile(yaml, text);
  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME);
  const Outcome o = RunToCompletion({RETARGET_PROCESS_EXECUTOR, "--domain-id", std::to_string(domain), "--config", config,
                                     "--state-dir", config + "/state", "--duration", "5"},
                                    std::chrono::seconds(30));
  EXPECT_EQ(o.code(), 1) << o.describe;
  EXPECT_NE(o.err.find(config + "/no-such-pki"), std::string::npos) << o.describe;
  EXPECT_EQ(o.out.find("executor: ready"), std::string::npos) << o.describe;
  std::error_code ignored;
  std::filesystem::remove_all(config, ignored);
}

TEST_F(SecureSystem, ASecureNominalRetargetCompletes) {
  Client& c = *g_env->client;
  EXPECT_EQ(c.participant->secure(), !Weakened("insecure"));
  const std::uint64_t id = c.Send("sc-c", 90.0, 100);
  const auto final_status = c.WaitFinal("sc-c", id, 60s);
  ASSERT_TRUE(final_status) << g_env->Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << final_status->reason().to_string();
  EXPECT_LE(std::abs(final_status->pointing_error_rad()), 1e-6);
  // achieved_time is measured on telemetry (20 per time unit): at most one period after t_f.
  EXPECT_GT(final_status->achieved_time(), final_status->planned_time());
  EXPECT_LE(final_status->achieved_time(), final_status->planned_time() + 0.05 + 1e-9);
  EXPECT_TRUE(c.ScheduleFor("sc-c", id)) << "the operator reads schedules";
}

// The probe and its listening window work: with the operator's identity it hears the system.
// (So the zeros of the intruders below mean refusal, not a window too short.)
TEST_F(SecureSystem, ControlTheProbeWithTheOperatorIdentityHearsTheSystem) {
  const Outcome probe = g_env->Probe({"--security", g_env->pki, "--identity", "operator"});
  ASSERT_EQ(probe.code(), 0) << probe.describe;
  const auto counts = ProbeCounts(probe.out);
  EXPECT_GT(counts.at("telemetry"), 10) << probe.out;
}

TEST_F(SecureSystem, AParticipantWithoutCredentialsSeesNothingAndCommandsNothing) {
  Client& c = *g_env->client;
  const auto before = c.WaitTelemetry("sc-d", -1.0, 5s);
  ASSERT_TRUE(before);
  const std::string start = std::to_string(before->sim_time() + 1.0);  // inside the probe's window
  const Outcome probe = g_env->Probe({"--request", "sc-d,777001", "--command", "sc-d,888001," + start});
  ASSERT_EQ(probe.code(), 0) << probe.describe;
  const auto counts = ProbeCounts(probe.out);
  EXPECT_EQ(counts.at("telemetry"), 0) << "an unauthenticated participant read telemetry";
  EXPECT_EQ(counts.at("status"), 0);
  EXPECT_EQ(counts.at("schedule"), 0);
  EXPECT_EQ(counts.at("request_readers"), 0) << "the planner matched an unauthenticated writer";
  EXPECT_EQ(counts.at("command_readers"), 0) << "the plant matched an unauthenticated writer";
  std::this_thread::sleep_for(1s);
  EXPECT_TRUE(c.StatusesAbout("sc-d", 777001).empty()) << "the planner answered an unauthenticated request";
  EXPECT_FALSE(c.ScheduleFor("sc-d", 777001)) << "an unauthenticated request was planned";
  ExpectUntouched("sc-d", *before, 888001);
}

TEST_F(SecureSystem, TheOperatorIdentityCannotPublishATorqueCommand) {
  Client& c = *g_env->client;
  const auto before = c.WaitTelemetry("sc-b", -1.0, 5s);
  ASSERT_TRUE(before);
  // 1. Fast DDS refuses the writer (the operator's permissions do not grant publishing it).
  std::optional<dds::Writer<msg::TorqueCommand>> writer;
  std::string refusal;
  try {
    writer.emplace(*c.participant);
  } catch (const dds::DdsError& e) {
    refusal = e.what();
  }
  EXPECT_FALSE(writer.has_value()) << "the operator created a TorqueCommand writer";
  if (!writer) {
    EXPECT_NE(refusal.find("do not allow publishing"), std::string::npos) << refusal;
  }
  if (writer) {  // only when weakened: see whether the plant takes it
    writer->WaitForReaders(2, 10s);  // plant and planner; the plant's command reader is VOLATILE
    const double now = c.Latest("sc-b")->sim_time();
    msg::TorqueCommand command;
    command.vehicle_id("sc-b");
    command.command_id(888002);
    command.target_distance(100.0);
    msg::TorqueSegment segment;
    segment.start_time(now + 0.5);
    segment.end_time(now + 2.5);
    segment.u1(1.0);
    segment.u2(1.0);
    command.segments().push_back(segment);
    writer->Write(command);
    std::this_thread::sleep_for(3s);
  }
  // 2. An operator whose own host lies about the governance gets its writer, but no plant
  //    matches it: the plant applies its own governance and the operator's permissions.
  const std::string start = std::to_string(before->sim_time() + 1.5);
  const Outcome probe = g_env->Probe({"--security", g_env->tampered, "--identity", "operator", "--command", "sc-b,888003," + start});
  ASSERT_EQ(probe.code(), 0) << probe.describe;
  EXPECT_NE(probe.out.find("probe: command writer created"), std::string::npos) << probe.out;
  const auto counts = ProbeCounts(probe.out);
  EXPECT_GT(counts.at("telemetry"), 10) << "the compromised operator is still an authenticated operator:\n" << probe.out;
  EXPECT_EQ(counts.at("command_readers"), 0) << "a plant matched the operator's command writer";
  std::this_thread::sleep_for(1s);
  ExpectUntouched("sc-b", *before, 888002);
  ExpectUntouched("sc-b", *before, 888003);
}

TEST_F(SecureSystem, AnIdentityOfAnotherCaIsRefused) {
  Client& c = *g_env->client;
  const Outcome probe = g_env->Probe({"--security", g_env->rogue, "--identity", "operator", "--request", "sc-a,777003"});
  ASSERT_EQ(probe.code(), 0) << probe.describe;
  EXPECT_NE(probe.out.find("participant created (secure: operator)"), std::string::npos) << probe.out;
  const auto counts = ProbeCounts(probe.out);
  EXPECT_EQ(counts.at("telemetry"), 0) << "an identity of another CA read telemetry";
  EXPECT_EQ(counts.at("status"), 0);
  EXPECT_EQ(counts.at("request_readers"), 0) << "the planner matched an identity of another CA";
  std::this_thread::sleep_for(1s);
  EXPECT_TRUE(c.StatusesAbout("sc-a", 777003).empty()) << "the planner answered an identity of another CA";
}

TEST_F(SecureSystem, AnExpiredPermissionsDocumentIsRefused) {
  // 1. Its holder cannot even join: the error names the document and says it expired.
  std::string error;
  try {
    dds::ParticipantOptions o;
    o.domain_id = g_env->domain;
    o.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    o.security_dir = g_env->pki;
    o.security_identity = "operator-expired";
    dds::Participant p(o);
  } catch (const dds::DdsError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find(g_env->pki + "/operator-expired/permissions.p7s"), std::string::npos) << error;
  EXPECT_NE(error.find("expired at"), std::string::npos) << error;

  // 2. A participant that joined while its permissions were valid and kept running past their
  //    end is refused by every participant that meets it afterwards: a plant started after the
  //    expiry (on a domain of its own) never talks to it, while a valid operator hears the plant.
  MustRun({kRetarget, "security", "add-operator", g_env->pki, "shortlived"});
  const std::time_t not_after = std::time(nullptr) + 8;
  MustRun({kRetarget, "security", "permissions", g_env->pki, "operator-shortlived", "--not-after",
           LocalTime(Weakened("valid-permissions") ? not_after + 86400 : not_after)});
  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME "-expiry");
  test::ChildProcess probe({kProbe, "--domain-id", std::to_string(domain), "--config", g_env->config, "--security",
                            g_env->pki, "--identity", "operator-shortlived", "--listen", "240"});
  ASSERT_TRUE(probe.WaitForStdout("probe: ready", 20s)) << probe.Describe();
  ASSERT_LT(std::time(nullptr), not_after) << "the probe started too late to test this (machine too slow)";
  while (std::time(nullptr) <= not_after + 1) std::this_thread::sleep_for(100ms);
  std::vector<std::string> argv{RETARGET_PROCESS_PLANT_SIM, "--domain-id", std::to_string(domain), "--config",
                                g_env->config, "--duration", "240"};
  if (!Weakened("insecure")) argv.insert(argv.end(), {"--security", g_env->pki});
  test::ChildProcess plant(argv);
  ASSERT_TRUE(plant.WaitForStdout("plant_sim: ready", 30s)) << plant.Describe();
  Client control(domain, Weakened("insecure") ? "" : g_env->pki);
  // A setup bound, not a figure: the secure handshake of a new participant pair can take over a
  // minute under a loaded CI run (Fast DDS 2.9.1 resends lost handshake messages at doubling
  // intervals; clean-clone CI once saw no telemetry within 20 s here).
  EXPECT_TRUE(control.WaitTelemetry("sc-a", -1.0, 150s)) << "control: a valid operator hears the plant\n" << plant.Describe();
  std::this_thread::sleep_for(std::chrono::seconds(kProbeListenS));  // as long as the other probes listen
  probe.SendSignal(SIGTERM);
  ASSERT_TRUE(probe.WaitForExit(20s)) << probe.Describe();
  const auto counts = ProbeCounts(probe.ReadStdout());
  ASSERT_FALSE(counts.empty()) << probe.Describe();
  EXPECT_EQ(counts.at("telemetry"), 0) << "a participant with expired permissions read telemetry";
  plant.Stop();
}

// Revocation as docs/SECURITY.md describes it: `retarget security revoke` writes the CRL into the
// folder, the participants load it when they start, and the revoked identity (which keeps its
// old files, without the CRL) is refused by them; a valid operator still hears the plant.
TEST_F(SecureSystem, ARevokedIdentityIsRefusedByParticipantsThatLoadTheCrl) {
  const std::string dir = g_env->root + "/pki-revocation";
  fs::copy(g_env->pki, dir, fs::copy_options::recursive);
  MustRun({kRetarget, "security", "add-operator", dir, "leaver"});
  const std::string leaver = g_env->root + "/leaver";  // what the revoked operator keeps
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s"}) CopyFile(dir + "/" + f, leaver + "/" + f);
  CopyIdentity(dir, leaver, "operator-leaver");
  if (!Weakened("no-revocation")) MustRun({kRetarget, "security", "revoke", dir, "operator-leaver"});
  EXPECT_EQ(fs::exists(dir + "/identity_crl.pem"), !Weakened("no-revocation"));

  const int domain = test::UniqueDomainId(RETARGET_TEST_NAME "-revocation");
  std::vector<std::string> argv{RETARGET_PROCESS_PLANT_SIM, "--domain-id", std::to_string(domain), "--config",
                                g_env->config, "--duration", "240"};
  if (!Weakened("insecure")) argv.insert(argv.end(), {"--security", dir});
  test::ChildProcess plant(argv);
  ASSERT_TRUE(plant.WaitForStdout("plant_sim: ready", 30s)) << plant.Describe();
  Client control(domain, Weakened("insecure") ? "" : dir);
  // A setup bound, not a figure: the secure handshake of a new participant pair can take over a
  // minute under a loaded CI run (Fast DDS 2.9.1 resends lost handshake messages at doubling
  // intervals; clean-clone CI once saw no telemetry within 20 s here).
  EXPECT_TRUE(control.WaitTelemetry("sc-a", -1.0, 150s)) << "control: a valid operator hears the plant\n" << plant.Describe();
  const Outcome probe = RunToCompletion({kProbe, "--domain-id", std::to_string(domain), "--config", g_env->config,
                                         "--security", leaver, "--identity", "operator-leaver", "--listen",
                                         std::to_string(kProbeListenS)},
                                        std::chrono::seconds(kProbeListenS + 60));
  ASSERT_EQ(probe.code(), 0) << probe.describe;
  EXPECT_NE(probe.out.find("participant created (secure: operator-leaver)"), std::string::npos) << probe.out;
  EXPECT_EQ(ProbeCounts(probe.out).at("telemetry"), 0) << "a revoked identity read telemetry";
  // Its own folder, once it has the CRL, refuses it locally too.
  std::string error;
  try {
    dds::CheckSecurityFiles(dds::SecurityFilesIn(dir, "operator-leaver"));
  } catch (const dds::DdsError& e) {
    error = e.what();
  }
  if (!Weakened("no-revocation")) {
    EXPECT_NE(error.find("certificate revoked"), std::string::npos) << error;
  }
  plant.Stop();
}

}  // namespace
}  // namespace retarget::security_test
