// security.pki: `retarget security init` and the checks every participant makes of its security
// files (issue 12): the folder and its modes, refusing to overwrite, every missing or invalid
// file named in the error (in-process, by each process and by the CLI), never an insecure
// participant, and Fast DDS itself refusing the same files without our check. No running system.
#include "security_test_support.hpp"

#include "retarget/dds/participant.hpp"
#include "retarget/dds/security.hpp"
#include "retarget/test/domain_id.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <string>

namespace retarget::security_test {
namespace {

namespace fs = std::filesystem;

const std::string kRetarget = RETARGET_PROCESS_RETARGET;

/// One PKI for the whole program (made once: key generation is the slow part).
class Pki : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = test::MakeTempDir("retarget-security-pki");
    dir_ = root_ + "/pki";
    init_ = RunToCompletion({kRetarget, "security", "init", dir_, "--name", "retarget-test"});
    other_ = root_ + "/other";
    RunToCompletion({kRetarget, "security", "init", other_, "--name", "retarget-test"});
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }

  /// A copy of the real folder to break on purpose.
  static std::string Copy(const std::string& name) {
    const std::string to = root_ + "/" + name;
    fs::copy(dir_, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    return to;
  }

  static dds::ParticipantOptions Options(const std::string& dir, const std::string& identity) {
    dds::ParticipantOptions o;
    o.domain_id = test::UniqueDomainId(RETARGET_TEST_NAME);
    o.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    o.security_dir = dir;
    o.security_identity = identity;
    return o;
  }

  /// The DdsError message of creating a participant with these files ("" if it was created).
  static std::string ParticipantError(const std::string& dir, const std::string& identity) {
    try {
      dds::Participant participant(Options(dir, identity));
      return "";
    } catch (const dds::DdsError& e) {
      return e.what();
    }
  }

  static std::string root_, dir_, other_;
  static Outcome init_;
};
std::string Pki::root_, Pki::dir_, Pki::other_;
Outcome Pki::init_;

TEST_F(Pki, InitMakesEveryFileSignedWithPrivateKeys) {
  ASSERT_EQ(init_.code(), 0) << init_.describe;
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.xml", "governance.p7s", "ca/identity_ca.key",
                        "ca/permissions_ca.key"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ + "/" + f)) << f;
  }
  for (const char* key : {"ca/identity_ca.key", "ca/permissions_ca.key"}) {
    EXPECT_EQ(fs::status(dir_ + "/" + key).permissions() & fs::perms::mask, fs::perms::owner_read | fs::perms::owner_write)
        << key;
  }
  EXPECT_EQ(fs::status(dir_ + "/ca").permissions() & (fs::perms::group_all | fs::perms::others_all), fs::perms::none);
  for (auto role : dds::kSecurityRoles) {
    const std::string id = dir_ + "/" + std::string(role);
    for (const char* f : {"cert.pem", "key.pem", "permissions.xml", "permissions.p7s"}) {
      EXPECT_TRUE(fs::is_regular_file(id + "/" + f)) << role << "/" << f;
    }
    EXPECT_EQ(fs::status(id + "/key.pem").permissions() & fs::perms::mask, fs::perms::owner_read | fs::perms::owner_write)
        << role;
    EXPECT_NE(test::ReadFile(id + "/permissions.xml").find("<subject_name>CN=" + std::string(role) +
                                                             ",OU=retarget-test,O=retarget</subject_name>"),
              std::string::npos)
        << role;
    // Each role's files pass the check each participant makes.
    EXPECT_NO_THROW(dds::CheckSecurityFiles(dds::SecurityFilesIn(dir_, std::string(role)))) << role;
  }
  const Outcome check = RunToCompletion({kRetarget, "security", "check", dir_});
  EXPECT_EQ(check.code(), 0) << check.describe;
  for (auto role : dds::kSecurityRoles) EXPECT_NE(check.out.find(std::string(role) + ": ok"), std::string::npos) << role;
}

TEST_F(Pki, TheOperatorMayNeverPublishACommand) {
  // Least privilege as written: the operator publishes requests only.
  const std::string p = test::ReadFile(dir_ + "/operator/permissions.xml");
  const std::string publish = p.substr(p.find("<publish>"), p.find("</publish>") - p.find("<publish>"));
  EXPECT_NE(publish.find("retarget/request"), std::string::npos);
  for (const char* topic : {"retarget/command", "retarget/schedule", "retarget/telemetry", "retarget/status"}) {
    EXPECT_EQ(publish.find(topic), std::string::npos) << topic;
  }
  const std::string g = test::ReadFile(dir_ + "/governance.xml");
  for (const char* setting : {"<allow_unauthenticated_participants>false<", "<enable_join_access_control>true<",
                              "<rtps_protection_kind>SIGN<", "<discovery_protection_kind>ENCRYPT<"}) {
    EXPECT_NE(g.find(setting), std::string::npos) << setting;
  }
}

TEST_F(Pki, InitRefusesAnExistingFolderUnlessForced) {
  ASSERT_EQ(init_.code(), 0) << init_.describe;
  const std::string before = test::ReadFile(dir_ + "/planner/cert.pem");
  const Outcome again = RunToCompletion({kRetarget, "security", "init", dir_});
  EXPECT_EQ(again.code(), 3) << again.describe;
  EXPECT_NE(again.err.find("already exists"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(test::ReadFile(dir_ + "/planner/cert.pem"), before) << "the folder was changed";

  // A folder that init did not make is never replaced, even with --force.
  const std::string stranger = root_ + "/stranger";
  WriteFile(stranger + "/notes.txt", "mine");
  const Outcome forced_stranger = RunToCompletion({kRetarget, "security", "init", stranger, "--force"});
  EXPECT_EQ(forced_stranger.code(), 3) << forced_stranger.describe;
  EXPECT_EQ(test::ReadFile(stranger + "/notes.txt"), "mine");

  // --force replaces a folder made by init (on a copy: the others are used by later tests).
  const std::string copy = Copy("forced");
  const Outcome forced = RunToCompletion({kRetarget, "security", "init", copy, "--force", "--name", "retarget-test"});
  EXPECT_EQ(forced.code(), 0) << forced.describe;
  EXPECT_NE(test::ReadFile(copy + "/planner/cert.pem"), before) << "not replaced";
}

// Every broken file is named by the error, in the participant, in each process and in the CLI.
TEST_F(Pki, AMissingOrInvalidFileIsAnErrorNamingIt) {
  ASSERT_EQ(init_.code(), 0) << init_.describe;
  struct Case {
    std::string name;
    std::function<void(const std::string& dir)> breakit;
    std::string file;      // relative path the message must name
    std::string problem;   // text the message must hold
  };
  const std::vector<Case> cases = {
      {"missing-key", [](const std::string& d) { fs::remove(d + "/operator/key.pem"); }, "operator/key.pem", "does not exist"},
      {"key-mode", [](const std::string& d) { ::chmod((d + "/operator/key.pem").c_str(), 0644); }, "operator/key.pem",
       "chmod 600"},
      {"other-ca-cert",
       [](const std::string& d) {
         CopyFile(other_ + "/operator/cert.pem", d + "/operator/cert.pem");
         CopyFile(other_ + "/operator/key.pem", d + "/operator/key.pem");
         ::chmod((d + "/operator/key.pem").c_str(), 0600);
       },
       "operator/cert.pem", "not accepted by the identity CA"},
      {"foreign-key",
       [](const std::string& d) {
         CopyFile(d + "/planner/key.pem", d + "/operator/key.pem");
         ::chmod((d + "/operator/key.pem").c_str(), 0600);
       },
       "operator/key.pem", "does not belong to the certificate"},
      {"unsigned-governance", [](const std::string& d) { CopyFile(d + "/governance.xml", d + "/governance.p7s"); },
       "governance.p7s", "not an S/MIME signed document"},
      {"governance-of-other-ca", [](const std::string& d) { CopyFile(other_ + "/governance.p7s", d + "/governance.p7s"); },
       "governance.p7s", "not signed by the permissions CA"},
      {"permissions-of-another-identity",
       [](const std::string& d) { CopyFile(d + "/planner/permissions.p7s", d + "/operator/permissions.p7s"); },
       "operator/permissions.p7s", "no grant for subject 'CN=operator"},
      {"expired-permissions",
       [](const std::string& d) {
         const std::time_t now = std::time(nullptr);
         MustRun({kRetarget, "security", "permissions", d, "operator", "--not-before", LocalTime(now - 3 * 86400),
                  "--not-after", LocalTime(now - 86400)});
       },
       "operator/permissions.p7s", "expired at"},
      {"future-permissions",
       [](const std::string& d) {
         const std::time_t now = std::time(nullptr);
         MustRun({kRetarget, "security", "permissions", d, "operator", "--not-before", LocalTime(now + 86400),
                  "--not-after", LocalTime(now + 3 * 86400)});
       },
       "operator/permissions.p7s", "not valid before"},
      {"missing-identity", [](const std::string& d) { fs::remove_all(d + "/operator"); }, "operator", "has no identity"},
  };
  for (const Case& c : cases) {
    const std::string dir = Copy(c.name);
    c.breakit(dir);
    const std::string error = ParticipantError(dir, "operator");
    EXPECT_NE(error.find(dir + "/" + c.file), std::string::npos) << c.name << ": " << error;
    EXPECT_NE(error.find(c.problem), std::string::npos) << c.name << ": " << error;
  }
  // The intact folder makes a secure participant.
  EXPECT_EQ(ParticipantError(dir_, "operator"), "");
  {
    dds::Participant secure(Options(dir_, "operator"));
    EXPECT_TRUE(secure.secure());
  }
  // An empty folder name is an error, not a participant without security.
  EXPECT_NE(ParticipantError("", "operator").find("no security folder"), std::string::npos);
}

TEST_F(Pki, EachProcessAndTheCliRefuseABrokenFolderNamingTheFile) {
  ASSERT_EQ(init_.code(), 0) << init_.describe;
  const std::string dir = Copy("broken-processes");
  fs::remove(dir + "/planner/key.pem");
  const std::time_t now = std::time(nullptr);
  MustRun({kRetarget, "security", "permissions", dir, "plant_sim", "--not-before", LocalTime(now - 3 * 86400),
           "--not-after", LocalTime(now - 86400)});
  const std::string domain = std::to_string(test::UniqueDomainId(RETARGET_TEST_NAME));
  const std::string state = test::MakeTempDir("retarget-security-state");

  const Outcome planner = RunToCompletion({RETARGET_PROCESS_PLANNER, "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR,
                                       "--state-dir", state + "/planner", "--duration", "20", "--security", dir});
  EXPECT_EQ(planner.code(), 1) << planner.describe;
  EXPECT_NE(planner.err.find(dir + "/planner/key.pem' does not exist"), std::string::npos) << planner.describe;
  EXPECT_EQ(planner.out.find("planner: ready"), std::string::npos) << "started without its key";

  const Outcome plant = RunToCompletion({RETARGET_PROCESS_PLANT_SIM, "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR,
                                     "--duration", "20", "--security", dir});
  EXPECT_EQ(plant.code(), 1) << plant.describe;
  EXPECT_NE(plant.err.find(dir + "/plant_sim/permissions.p7s"), std::string::npos) << plant.describe;
  EXPECT_NE(plant.err.find("expired at"), std::string::npos) << plant.describe;
  EXPECT_EQ(plant.out.find("plant_sim: ready"), std::string::npos) << "started with expired permissions";

  // --security with an empty value is an error, never a process without security.
  const Outcome empty = RunToCompletion({RETARGET_PROCESS_PLANT_SIM, "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR,
                                     "--duration", "20", "--security", ""});
  EXPECT_EQ(empty.code(), 1) << empty.describe;
  EXPECT_NE(empty.err.find("no security folder"), std::string::npos) << empty.describe;

  // `retarget up` checks every role before starting anything; the DDS subcommands exit 3.
  const Outcome up = RunToCompletion({kRetarget, "up", "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR, "--security", dir,
                                    "--duration", "20"});
  EXPECT_EQ(up.code(), 3) << up.describe;
  EXPECT_NE(up.err.find(dir + "/plant_sim/permissions.p7s"), std::string::npos) << up.describe;
  EXPECT_EQ(up.out.find("[plant_sim]"), std::string::npos) << "a process was started";
  fs::remove(dir + "/operator/key.pem");
  const Outcome echo = RunToCompletion({kRetarget, "echo", "telemetry", "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR,
                                      "--security", dir, "--count", "1"});
  EXPECT_EQ(echo.code(), 3) << echo.describe;
  EXPECT_NE(echo.err.find(dir + "/operator/key.pem"), std::string::npos) << echo.describe;
  const Outcome request = RunToCompletion({kRetarget, "request", "--domain-id", domain, "--config", RETARGET_TEST_CONFIG_DIR,
                                         "--security", dir, "--vehicle", "sc-c", "--psi-deg", "10"});
  EXPECT_EQ(request.code(), 3) << request.describe;
  EXPECT_NE(request.err.find(dir + "/operator/key.pem"), std::string::npos) << request.describe;
  std::error_code ignored;
  fs::remove_all(state, ignored);
}

// Defence in depth: Fast DDS itself refuses the same files when given them directly (our check
// only makes the error readable).
TEST_F(Pki, FastDdsItselfRefusesAnExpiredPermissionsDocumentOrAForeignCertificate) {
  ASSERT_EQ(init_.code(), 0) << init_.describe;
  namespace fdds = eprosima::fastdds::dds;
  const auto create = [](const dds::SecurityFiles& files) {
    fdds::DomainParticipantQos qos;
    for (const auto& [name, value] : dds::SecurityProperties(files)) qos.properties().properties().emplace_back(name, value);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipant* p =
        factory->create_participant(static_cast<fdds::DomainId_t>(test::UniqueDomainId(RETARGET_TEST_NAME)), qos);
    const bool created = p != nullptr;
    if (p != nullptr) factory->delete_participant(p);
    return created;
  };
  EXPECT_TRUE(create(dds::SecurityFilesIn(dir_, "operator"))) << "the intact files must work";

  const std::string expired = Copy("raw-expired");
  const std::time_t now = std::time(nullptr);
  MustRun({kRetarget, "security", "permissions", expired, "operator", "--not-before", LocalTime(now - 3 * 86400),
           "--not-after", LocalTime(now - 86400)});
  EXPECT_FALSE(create(dds::SecurityFilesIn(expired, "operator"))) << "Fast DDS accepted expired permissions";

  const std::string foreign = Copy("raw-foreign");
  CopyIdentity(other_, foreign, "operator");
  CopyFile(dir_ + "/operator/permissions.p7s", foreign + "/operator/permissions.p7s");
  EXPECT_FALSE(create(dds::SecurityFilesIn(foreign, "operator"))) << "Fast DDS accepted a certificate of another CA";
}

}  // namespace
}  // namespace retarget::security_test
