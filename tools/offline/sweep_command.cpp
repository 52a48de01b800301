// retarget sweep: solve a range of target angles per model, tabulate, and redraw the paper's
// figures.
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include "exit_codes.hpp"

#include "retarget/common/install_paths.hpp"
#include "retarget/planner/planner.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace retarget::tools::offline {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct SweepArgs {
  std::string models = "A,B,C,D";
  std::string range;
  std::string distance = "100";
  std::string csv;
  std::string plot_dir;
  bool cold = false;
  int samples = 801;
};

struct Row {
  core::Model model;
  double psi_deg;
  planner::PlanSummary summary;
};

std::string JoinTimes(const std::vector<double>& v) {
  std::ostringstream out;
  out.precision(12);
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ";" : "") << v[i];
  return out.str();
}

void Progress(std::size_t done, std::size_t total, const Row& row, bool tty) {
  if (!tty && done != total && done % std::max<std::size_t>(1, total / 10) != 0) return;
  const int width = 30;
  const int filled = static_cast<int>(width * done / std::max<std::size_t>(total, 1));
  std::fprintf(stderr, "%s[%s%s] %zu/%zu  model %s  Psi %8.3f deg  %-19s%s",
               tty ? "\r" : "", std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(), done, total,
               std::string(core::ModelName(row.model)).c_str(), row.psi_deg,
               std::string(planner::PlanStatusName(row.summary.status)).c_str(),
               tty && done != total ? "" : "\n");
  std::fflush(stderr);
}

bool WriteCsv(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream out(path);
  if (!out) return false;
  out << "model,psi_deg,distance,status,tf,u1_initial,u2_initial,n_u1,n_u2,u1_switch_times,"
         "u2_switch_times,boundary_residual,hamiltonian_max_abs,solve_time_ms,integrations,"
         "warm_started\n";
  out.precision(15);
  for (const Row& r : rows) {
    const planner::PlanSummary& s = r.summary;
    out << core::ModelName(r.model) << ',' << r.psi_deg << ','
        << (std::isinf(s.target_distance) ? std::string("inf") : std::to_string(s.target_distance))
        << ',' << planner::PlanStatusName(s.status) << ',' << s.final_time << ',' << s.u1_initial
        << ',' << s.u2_initial << ',' << s.u1_switch_times.size() << ','
        << s.u2_switch_times.size() << ',' << JoinTimes(s.u1_switch_times) << ','
        << JoinTimes(s.u2_switch_times) << ',' << s.boundary_residual << ','
        << s.hamiltonian_max_abs << ',' << s.solve_time_ms << ',' << s.integrations << ','
        << (s.warm_started ? 1 : 0) << '\n';
  }
  return static_cast<bool>(out);
}

void PrintTable(const std::vector<Row>& rows) {
  std::cout << "model  Psi deg        t_f   u1 (start: switches as % of t_f)       u2"
               "                       status\n";
  for (const Row& r : rows) {
    const planner::PlanSummary& s = r.summary;
    auto pattern = [&](double initial, const std::vector<double>& times) {
      std::ostringstream out;
      out << (initial > 0 ? "+" : initial < 0 ? "-" : "0") << ":";
      for (double t : times) out << ' ' << std::fixed << std::setprecision(1) << 100.0 * t / s.final_time;
      return out.str();
    };
    std::cout << std::left << std::setw(7) << core::ModelName(r.model) << std::right << std::fixed
              << std::setprecision(3) << std::setw(8) << r.psi_deg << std::setprecision(8)
              << std::setw(12) << s.final_time << "   " << std::left << std::setw(37)
              << pattern(s.u1_initial, s.u1_switch_times) << std::setw(25)
              << pattern(s.u2_initial, s.u2_switch_times) << planner::PlanStatusName(s.status)
              << std::right << '\n';
  }
  std::cout << std::defaultfloat;
}

int RunPython(const std::vector<std::string>& arguments) {
  // Debian's python3 has numpy and matplotlib; the python3 first on PATH may be another one.
  const std::string python = "/usr/bin/python3";
  std::vector<std::string> argv{python};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  std::vector<char*> raw;
  for (std::string& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    execv(python.c_str(), raw.data());
    std::perror("retarget sweep: cannot run /usr/bin/python3 (install python3-matplotlib)");
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int RunSweep(const SweepArgs& args) {
  std::vector<core::Model> models;
  std::vector<double> angles;
  double distance;
  try {
    models = ParseModels(args.models);
    angles = ParseAngleRange(args.range);
    distance = ParseDistance(args.distance);
  } catch (const std::exception& e) {
    std::cerr << "retarget sweep: " << e.what() << std::endl;
    return kExitUsage;
  }
  if (args.samples < 2 || args.samples > 100000) {
    std::cerr << "retarget sweep: --samples must be in [2, 100000]" << std::endl;
    return kExitUsage;
  }
  const bool tty = isatty(STDERR_FILENO);
  std::vector<Row> rows;
  const std::size_t total = models.size() * angles.size();
  planner::PlannerOptions options;
  options.trajectory_samples = 0;  // the table needs none; figures re-solve with samples
  for (core::Model model : models) {
    planner::Planner solver(options);  // one cache per model: continuation along Psi
    for (double deg : angles) {
      planner::PlanningProblem p;
      p.vehicle.model = model;
      p.target.angle_rad = deg * kPi / 180.0;
      p.target.distance = distance;
      Row row{model, deg, args.cold ? solver.SolveCold(p) : solver.Solve(p)};
      rows.push_back(std::move(row));
      Progress(rows.size(), total, rows.back(), tty);
    }
  }
  PrintTable(rows);
  int failed = 0;
  for (const Row& r : rows) failed += r.summary.IsOptimal() ? 0 : 1;
  if (failed) std::cerr << "retarget sweep: " << failed << " of " << rows.size() << " not optimal\n";
  if (!args.csv.empty() && !WriteCsv(args.csv, rows)) {
    std::cerr << "retarget sweep: cannot write " << args.csv << std::endl;
    return kExitEnvironment;
  }
  if (!args.plot_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(args.plot_dir, ec);
    const std::string dir = args.plot_dir;
    const std::string table = dir + "/sweep.csv";
    if (ec || !WriteCsv(table, rows)) {
      std::cerr << "retarget sweep: cannot write " << table << std::endl;
      return kExitEnvironment;
    }
    // The trajectories of Figs. 5, 6 (C at 45 and 180 deg), 10 (D at 180 deg) and
    // 7, 8 (C at 57.3 deg), sampled finely.
    planner::PlannerOptions fine;
    fine.trajectory_samples = args.samples;
    const struct {
      core::Model model;
      double deg;
      const char* name;
    } figures[] = {{core::Model::C, 45.0, "trajectory_C_45.csv"},
                   {core::Model::C, 180.0, "trajectory_C_180.csv"},
                   {core::Model::D, 180.0, "trajectory_D_180.csv"},
                   {core::Model::C, 57.3, "trajectory_C_57.3.csv"}};
    for (const auto& f : figures) {
      planner::PlanningProblem p;
      p.vehicle.model = f.model;
      p.target.angle_rad = f.deg * kPi / 180.0;
      p.target.distance = distance;
      const planner::PlanSummary s = planner::Solve(p, fine);
      if (!s.IsOptimal()) {
        std::cerr << "retarget sweep: figure case " << f.name << " not optimal: " << s.message << "\n";
      }
      if (!WriteTrajectoryCsv(dir + "/" + f.name, p, s)) {
        std::cerr << "retarget sweep: cannot write " << dir << "/" << f.name << std::endl;
        return kExitEnvironment;
      }
    }
    const int rc = RunPython({config::ShareFile("plot/paper_figures.py"), "--dir", dir});
    if (rc != 0) {
      std::cerr << "retarget sweep: the figure script failed (exit " << rc << ")" << std::endl;
      return kExitEnvironment;
    }
    std::cerr << "retarget sweep: figures written to " << dir << std::endl;
  }
  return failed ? kExitNegative : kExitSuccess;
}

}  // namespace

void AddSweepCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Solve a range of target angles per model, tabulate t_f and switching times, "
               "and redraw the paper's Figs. 3-10");
  cmd->add_option("--model", args->models, "Comma-separated models, e.g. A,B,C,D")
      ->capture_default_str();
  cmd->add_option("--psi-deg", args->range, "Target angles FROM:TO:STEP in degrees, e.g. 1:180:1")
      ->required();
  cmd->add_option("--distance", args->distance, "Target distance R (> 1) or 'inf'")
      ->capture_default_str();
  cmd->add_option("--csv", args->csv, "Write the table as CSV to this file");
  cmd->add_option("--plot", args->plot_dir,
                  "Write the figures (fig3.png ... fig10.png) and their data to this directory");
  cmd->add_flag("--cold", args->cold,
                "Solve every angle from a cold start (default: warm from the previous angle)");
  cmd->add_option("--samples", args->samples, "Trajectory samples of the figure cases")
      ->capture_default_str();
  cmd->callback([args, &exit_code] { exit_code = RunSweep(*args); });
}

}  // namespace retarget::tools::offline
