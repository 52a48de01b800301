// retarget plot: draw a CSV written by `retarget record` with Debian's matplotlib.
#include "dds_commands.hpp"
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "online_commands.hpp"

#include "retarget/common/install_paths.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace retarget::tools {
namespace {

struct PlotArgs {
  std::string csv;
  std::string out;
  std::string vehicle;
  std::string summary_json;
};

int RunPlot(const PlotArgs& args) {
  // Debian's python3 has numpy and matplotlib (python3-matplotlib); the python3 first on
  // PATH may be another one.
  const std::string python = "/usr/bin/python3";
  // share/retarget/plot/ of the install prefix or build tree, found relative to this executable.
  const std::string script = config::ShareFile("plot/plot_telemetry.py");
  std::vector<std::string> argv = {python, script, args.csv, "--out", args.out};
  if (!args.vehicle.empty()) {
    argv.push_back("--vehicle");
    argv.push_back(args.vehicle);
  }
  if (!args.summary_json.empty()) {
    argv.push_back("--summary-json");
    argv.push_back(args.summary_json);
  }
  std::vector<char*> raw;
  for (auto& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("retarget plot: fork");
    return kExitEnvironment;
  }
  if (pid == 0) {
    execv(python.c_str(), raw.data());
    std::perror("retarget plot: cannot run /usr/bin/python3 (install python3-matplotlib)");
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return kExitEnvironment;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return kExitSuccess;
  std::cerr << "retarget plot: the plot script failed ("
            << (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : std::string("killed by a signal"))
            << ")\n";
  return kExitEnvironment;
}

}  // namespace

void AddPlotCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plot", retarget::tools::DdsCommandDescription("plot"));
  cmd->add_option("csv", args->csv, "CSV written by `retarget record`")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "PNG file to write")->required();
  cmd->add_option("--vehicle", args->vehicle, "vehicle to plot (default: the first recorded)")
      ->check(VehicleIdValidator());
  cmd->add_option("--summary-json", args->summary_json,
                  "also write the panels drawn and their re-plan and identification marks to this JSON file");
  cmd->callback([args, &exit_code] { exit_code = RunPlot(*args); });
}

}  // namespace retarget::tools
