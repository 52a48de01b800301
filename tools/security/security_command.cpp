// retarget security: the PKI of the subsystem's DDS Security (docs/SECURITY.md).
//   init DIR          two CAs, an identity per role, governance and permissions, all signed
//   add-operator DIR NAME   a further operator identity (DIR/operator-NAME)
//   permissions DIR IDENTITY   (re)issue an identity's permissions (renewal, another period)
//   revoke DIR IDENTITY     revoke an identity's certificate (DIR/identity_crl.pem)
//   check DIR         check every identity's files as the processes do before they start
// The first four run tools/security/retarget-security.sh (OpenSSL); `check` is
// retarget::dds::CheckSecurityFiles, the check every participant makes.
#include "dds_commands.hpp"
#include "security_command.hpp"

#include "exit_codes.hpp"
#include "retarget/common/install_paths.hpp"
#include "retarget/dds/security.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace retarget::tools {
namespace {

struct SecurityArgs {
  std::string dir;
  std::string name;      // init: PKI name; add-operator: operator name
  std::string identity;  // permissions, revoke, check
  bool force = false;
  int days = 365;
  int ca_days = 3650;
  std::string not_before;
  std::string not_after;
  std::string role;
  // The templates of the default config folder (installed: share/retarget/config/security).
  std::string templates = config::DefaultConfigDir() + "/security";
};

// Runs the PKI script (share/retarget/security/retarget-security.sh, found relative to this
// executable: installed or in the build tree) with `args`; its exit status follows the CLI's
// table (0, 2, 3).
int RunScript(const std::vector<std::string>& script_args) {
  const std::string script = config::ShareFile("security/retarget-security.sh");
  if (!std::filesystem::is_regular_file(script)) {
    std::cerr << "retarget security: the PKI script '" << script << "' is missing (a broken installation?)\n";
    return kExitEnvironment;
  }
  std::vector<std::string> argv = {"/bin/bash", script};
  argv.insert(argv.end(), script_args.begin(), script_args.end());
  std::vector<char*> raw;
  for (auto& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("retarget security: fork");
    return kExitEnvironment;
  }
  if (pid == 0) {
    execv(raw[0], raw.data());
    std::perror("retarget security: cannot run /bin/bash");
    _exit(kExitEnvironment);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return kExitEnvironment;
  if (!WIFEXITED(status)) return kExitEnvironment;
  const int code = WEXITSTATUS(status);
  return code == kExitSuccess || code == kExitUsage ? code : kExitEnvironment;
}

int RunCheck(const SecurityArgs& args) {
  std::vector<std::string> identities;
  if (!args.identity.empty()) {
    identities.push_back(args.identity);
  } else {
    for (auto role : dds::kSecurityRoles) identities.emplace_back(role);
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(args.dir, error)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && name.rfind("operator-", 0) == 0) identities.push_back(name);
    }
  }
  int result = kExitSuccess;
  for (const auto& identity : identities) {
    try {
      dds::CheckSecurityFiles(dds::SecurityFilesIn(args.dir, identity));
      std::cout << "retarget security check: " << identity << ": ok\n";
    } catch (const std::exception& e) {
      std::cerr << "retarget security check: " << e.what() << "\n";
      result = kExitNegative;
    }
  }
  return result;
}

}  // namespace

void AddSecurityCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SecurityArgs>();
  CLI::App* security = app.add_subcommand(
      "security", retarget::tools::DdsCommandDescription("security"));
  security->require_subcommand(1);

  CLI::App* init = security->add_subcommand(
      "init", "make DIR: identity and permissions CAs, an identity per role (planner, executor, plant_sim, "
              "operator), the governance and each role's permissions, signed; keys mode 0600");
  init->add_option("dir", args->dir, "folder to make (refused if it exists, unless --force)")->required();
  init->add_flag("--force", args->force, "replace DIR if it is a folder made by init (or empty)");
  init->add_option("--days", args->days, "validity of the identity certificates and permissions, in days")
      ->check(CLI::Range(1, 999999));
  init->add_option("--ca-days", args->ca_days, "validity of the two CA certificates, in days")->check(CLI::Range(1, 999999));
  init->add_option("--name", args->name, "name of this PKI (the certificates' OU; default retarget-<random>)");
  init->callback([args, &exit_code] {
    std::vector<std::string> a = {"init", args->dir, "--days", std::to_string(args->days), "--ca-days",
                                  std::to_string(args->ca_days), "--templates", args->templates};
    if (args->force) a.push_back("--force");
    if (!args->name.empty()) a.insert(a.end(), {"--name", args->name});
    exit_code = RunScript(a);
  });

  CLI::App* add = security->add_subcommand(
      "add-operator", "add an operator identity DIR/operator-NAME with the operator's permissions (needs DIR/ca)");
  add->add_option("dir", args->dir, "security folder made by init")->required()->check(CLI::ExistingDirectory);
  add->add_option("name", args->name, "the operator's name (letters, digits, '.', '_', '-')")->required();
  add->add_option("--days", args->days, "validity of its certificate and permissions, in days")->check(CLI::Range(1, 999999));
  add->callback([args, &exit_code] {
    exit_code = RunScript({"add-operator", args->dir, args->name, "--days", std::to_string(args->days), "--templates",
                           args->templates});
  });

  CLI::App* perms = security->add_subcommand(
      "permissions", "(re)issue DIR/IDENTITY/permissions.p7s from its role's template: renewal, or another period");
  perms->add_option("dir", args->dir, "security folder made by init")->required()->check(CLI::ExistingDirectory);
  perms->add_option("identity", args->identity, "identity folder (planner, operator, operator-NAME, ...)")->required();
  perms->add_option("--days", args->days, "valid from a day ago until this many days from now")->check(CLI::Range(1, 999999));
  perms->add_option("--not-before", args->not_before, "start of validity, local time YYYY-MM-DDTHH:MM:SS");
  perms->add_option("--not-after", args->not_after, "end of validity, local time YYYY-MM-DDTHH:MM:SS");
  perms->add_option("--role", args->role, "role whose template to use (default: from the identity's name)")
      ->check(CLI::IsMember({"planner", "executor", "plant_sim", "operator"}));
  perms->callback([args, &exit_code] {
    std::vector<std::string> a = {"permissions", args->dir, args->identity, "--days", std::to_string(args->days),
                                  "--templates", args->templates};
    if (!args->not_before.empty()) a.insert(a.end(), {"--not-before", args->not_before});
    if (!args->not_after.empty()) a.insert(a.end(), {"--not-after", args->not_after});
    if (!args->role.empty()) a.insert(a.end(), {"--role", args->role});
    exit_code = RunScript(a);
  });

  CLI::App* revoke = security->add_subcommand(
      "revoke", "revoke IDENTITY's certificate: DIR/identity_crl.pem, read by every participant when it starts");
  revoke->add_option("dir", args->dir, "security folder made by init")->required()->check(CLI::ExistingDirectory);
  revoke->add_option("identity", args->identity, "identity folder to revoke (e.g. operator-alice)")->required();
  revoke->callback([args, &exit_code] { exit_code = RunScript({"revoke", args->dir, args->identity}); });

  CLI::App* check = security->add_subcommand(
      "check", "check each identity's files as every process does before joining (exit 1 if one is unusable)");
  check->add_option("dir", args->dir, "security folder")->required()->check(CLI::ExistingDirectory);
  check->add_option("--identity", args->identity, "only this identity (default: the four roles and operator-*)");
  check->callback([args, &exit_code] { exit_code = RunCheck(*args); });
}

}  // namespace retarget::tools
