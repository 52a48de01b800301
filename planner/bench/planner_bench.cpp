// retarget_bench_planner: convergence and speed of the minimum-time pointing planner
// (planner.hpp), issue 3's benchmark. Not a test: it prints what it measures.
//
// Per model, two target sets:
//   sweep  - Psi = 1, 2, ..., 180 deg at R = 100 (the paper's Fig. 3 grid);
//   random - N targets (default 1000, fixed seed): Psi uniform in [-180, 180] deg, R
//            log-uniform in [1.5, 1000] or, one time in five, infinite (a pure direction);
//   rest_angle - N random targets (as above) from rest at random joint angles (x1, x3 uniform
//            in [-180, 180] deg; for model A the elbow angle is still random but locked);
//   moving   - N random targets from random angles and random rates, each joint's rate
//            uniform within +-the peak rate that joint reaches in this model's 180 deg slew
//            from rest (issue 8; the locked joint of A or B at rest);
// each solved two ways (rest_angle and moving: cold only):
//   cold - a fresh solve with no cache (planner::Solve);
//   warm - the planner's cache holds the solution of a neighbouring target: for the sweep one
//          Planner solves the angles in order (its predecessor 1 deg away is cached); for the
//          random set the cache is cleared, the same target 1 deg away is solved untimed, then
//          the target is solved and timed.
// Figures: convergence rate (PlanSummary::IsOptimal), the flyable share (PlanSummary::IsFlyable:
// optimal, or a singular_arc plan whose schedule meets the end conditions), median / 99th
// percentile / max solve time (PlanSummary::solve_time_ms), integrations per solve, and the
// ratio of solve time to
// one integration of the state-costate system (IntegrateExtremal from the solution's
// initial costate over [0, t_f], timed here, best of 3). Every failure is listed.
//
//   retarget_bench_planner [--quick] [--models A,B,C,D] [--sets sweep,random,rest_angle,moving]
//                          [--random N] [--seed S] [--csv FILE]
#include "retarget/planner/extremal.hpp"
#include "retarget/planner/planner.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using retarget::core::Model;
namespace planner = retarget::planner;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Target {
  double psi_deg = 0.0;
  double distance = 100.0;
  retarget::core::State initial_state = retarget::core::State::Zero();
};

struct Record {
  std::string set;  // "sweep" or "random"
  std::string mode; // "cold" or "warm"
  Target target;
  bool optimal = false;
  bool flyable = false;  // PlanSummary::IsFlyable: optimal, or a singular_arc plan with segments
  std::string status;
  std::string message;
  double solve_ms = 0.0;  // PlanSummary::solve_time_ms
  double wall_ms = 0.0;   // the call, timed from outside
  int integrations = 0;
  bool warm_started = false;
  double final_time = 0.0;
  double integration_us = std::nan("");  // one state-costate integration at the solution
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

planner::PlanningProblem MakeProblem(Model model, const Target& t) {
  planner::PlanningProblem p;
  p.vehicle.model = model;
  p.target.angle_rad = t.psi_deg * kPi / 180.0;
  p.target.distance = t.distance;
  p.initial_state = t.initial_state;
  return p;
}

// Wall time of one integration of the state-costate system along the solution, microseconds
// (best of three, so that a preempted run does not count).
double TimeOneIntegration(const planner::PlanningProblem& p, const planner::PlanSummary& s) {
  double best = kInf;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const planner::ExtremalTrajectory traj =
        planner::IntegrateExtremal(p.vehicle, p.initial_state, s.initial_costate, s.final_time);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    if (!traj.ok) return std::nan("");
    best = std::min(best, us);
  }
  return best;
}

// A solve and its wall time seen from outside the planner (ms).
struct TimedSolve {
  planner::PlanSummary summary;
  double wall_ms = 0.0;
};
template <class Solve>
TimedSolve Timed(Solve&& solve) {
  const auto start = std::chrono::steady_clock::now();
  TimedSolve out{solve(), 0.0};
  out.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Record MakeRecord(const std::string& set, const std::string& mode, const Target& t,
                  const planner::PlanningProblem& p, const TimedSolve& timed) {
  const planner::PlanSummary& s = timed.summary;
  Record r;
  r.set = set;
  r.mode = mode;
  r.target = t;
  r.optimal = s.IsOptimal();
  r.flyable = s.IsFlyable();
  r.status = std::string(planner::PlanStatusName(s.status));
  r.message = s.message;
  r.solve_ms = s.solve_time_ms;
  r.wall_ms = timed.wall_ms;
  r.integrations = s.integrations;
  r.warm_started = s.warm_started;
  r.final_time = s.final_time;
  if (r.optimal) r.integration_us = TimeOneIntegration(p, s);
  return r;
}

struct Row {
  std::string label;
  int n = 0, optimal = 0, flyable = 0, warm_hits = 0, time_limit = 0;
  double median_ms = 0, p99_ms = 0, max_ms = 0, integrations = 0, integration_us = 0, ratio = 0;
  double max_wall_ms = 0;  // the slowest call timed from outside
};

Row Summarise(const std::string& label, const std::vector<Record>& records) {
  Row row;
  row.label = label;
  std::vector<double> ms, integration_us, ratio;
  double integrations = 0;
  for (const Record& r : records) {
    ++row.n;
    row.optimal += r.optimal ? 1 : 0;
    row.flyable += r.flyable ? 1 : 0;
    row.warm_hits += r.warm_started ? 1 : 0;
    row.time_limit += r.status == "time_limit" ? 1 : 0;
    row.max_wall_ms = std::max(row.max_wall_ms, r.wall_ms);
    ms.push_back(r.solve_ms);
    integrations += r.integrations;
    if (std::isfinite(r.integration_us) && r.integration_us > 0) {
      integration_us.push_back(r.integration_us);
      ratio.push_back(1000.0 * r.solve_ms / r.integration_us);
    }
  }
  row.median_ms = Percentile(ms, 0.5);
  row.p99_ms = Percentile(ms, 0.99);
  row.max_ms = ms.empty() ? std::nan("") : *std::max_element(ms.begin(), ms.end());
  row.integrations = row.n ? integrations / row.n : 0.0;
  row.integration_us = Percentile(integration_us, 0.5);
  row.ratio = Percentile(ratio, 0.5);
  return row;
}

void PrintRow(const Row& r) {
  std::printf("  %-14s %6d %8.2f%% %8.2f%% %9.3f %9.3f %9.3f %10.1f %10.1f %9.0f %7d\n", r.label.c_str(), r.n,
              r.n ? 100.0 * r.optimal / r.n : 0.0, r.n ? 100.0 * r.flyable / r.n : 0.0, r.median_ms, r.p99_ms, r.max_ms, r.integrations,
              r.integration_us, r.ratio, r.warm_hits);
}

std::string DistanceText(double d) {
  if (std::isinf(d)) return "inf";
  std::ostringstream out;
  out.precision(6);
  out << d;
  return out.str();
}

}  // namespace

int Run(int argc, char** argv);

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_planner: %s\n", e.what());
    return 1;
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"Convergence and speed of the minimum-time pointing planner (issue 3 benchmark)"};
  bool quick = false;
  std::string models_text = "A,B,C,D";
  int random_count = 1000;
  unsigned seed = 12345u;
  std::string csv_path;
  std::string sets_text = "sweep,random,rest_angle,moving";
  double budget_ms = -1.0;
  app.add_flag("--quick", quick, "sweep every 10 deg and 50 random targets (a smoke run)");
  app.add_option("--models", models_text, "comma-separated models to run (A,B,C,D)");
  app.add_option("--random", random_count, "number of random targets")->check(CLI::Range(0, 1000000));
  app.add_option("--seed", seed, "seed of the random targets");
  app.add_option("--sets", sets_text, "comma-separated target sets to run (sweep,random,rest_angle,moving)");
  app.add_option("--csv", csv_path, "also write one row per solve to this CSV file");
  app.add_option("--budget-ms", budget_ms,
                 "PlannerOptions::max_solve_time_ms of every solve (default: the planner's own, 2000; 0: none); "
                 "the summary gives how far past it the slowest solve returned")
      ->check(CLI::Range(0.0, 1e7));
  CLI11_PARSE(app, argc, argv);

  std::vector<Model> models;
  {
    std::stringstream in(models_text);
    std::string item;
    while (std::getline(in, item, ',')) {
      try {
        models.push_back(retarget::core::ParseModel(item));
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "retarget_bench_planner: --models: %s\n", e.what());
        return 2;
      }
    }
  }
  bool run_sweep = false, run_random = false, run_rest_angle = false, run_moving = false;
  {
    std::stringstream in(sets_text);
    std::string item;
    while (std::getline(in, item, ',')) {
      if (item == "sweep") run_sweep = true;
      else if (item == "random") run_random = true;
      else if (item == "rest_angle") run_rest_angle = true;
      else if (item == "moving") run_moving = true;
      else {
        std::fprintf(stderr, "retarget_bench_planner: --sets: unknown set '%s' (sweep, random, rest_angle, moving)\n",
                     item.c_str());
        return 2;
      }
    }
  }
  if (quick) random_count = std::min(random_count, 50);
  const int sweep_step = quick ? 10 : 1;

  std::vector<Target> sweep;
  if (run_sweep) {
    for (int deg = 1; deg <= 180; deg += sweep_step) sweep.push_back({static_cast<double>(deg), 100.0});
  }
  // Random targets, one stream per set so that adding a set does not change another's cases.
  auto random_targets = [&](unsigned stream) {
    std::vector<Target> targets;
    std::mt19937 rng(seed + stream);
    std::uniform_real_distribution<double> angle(-180.0, 180.0);
    std::uniform_real_distribution<double> log_distance(std::log(1.5), std::log(1000.0));
    std::uniform_int_distribution<int> pick(0, 4);
    for (int i = 0; i < random_count; ++i) {
      const double psi = angle(rng);
      const double d = pick(rng) == 0 ? kInf : std::exp(log_distance(rng));
      targets.push_back({psi, d});
    }
    return targets;
  };
  const std::vector<Target> random = run_random ? random_targets(0) : std::vector<Target>{};

  planner::PlannerOptions options;
  if (budget_ms >= 0.0) options.max_solve_time_ms = budget_ms;
  std::printf("retarget_bench_planner: sets %s; sweep Psi = 1..180 deg step %d (R = 100), %d random targets per "
              "random set (seed %u), default PlannerOptions with max_solve_time_ms %g\n", sets_text.c_str(),
              sweep_step, random_count, seed, options.max_solve_time_ms);
  std::vector<Record> all;
  struct ModelRows {
    Model model;
    Row sweep_cold, sweep_warm, random_cold, random_warm, rest_angle_cold, moving_cold;
    double peak_rate_1 = 0.0, peak_rate_2 = 0.0;
  };
  std::vector<ModelRows> summary;
  for (Model model : models) {
    // Random starting states: angles uniform in [-pi, pi]; for the moving set, rates within
    // the peak rates of this model's 180 deg slew from rest (the locked joint's rate zero).
    const planner::PlanSummary slew = planner::Solve(MakeProblem(model, {180.0, 100.0}));  // default budget
    double peak1 = 0.0, peak2 = 0.0;
    for (const planner::TrajectorySample& sample : slew.trajectory) {
      peak1 = std::max(peak1, std::abs(sample.state(1)));
      peak2 = std::max(peak2, std::abs(sample.state(3)));
    }
    auto with_states = [&](std::vector<Target> targets, unsigned stream, bool moving) {
      std::mt19937 rng(seed + 1000u * (1u + static_cast<unsigned>(model)) + stream);
      std::uniform_real_distribution<double> angle(-kPi, kPi), unit(-1.0, 1.0);
      for (Target& t : targets) {
        t.initial_state(0) = angle(rng);
        t.initial_state(2) = angle(rng);
        if (moving) {
          t.initial_state(1) = peak1 * unit(rng);
          t.initial_state(3) = peak2 * unit(rng);
        }
      }
      return targets;
    };
    const std::vector<Target> rest_angle =
        run_rest_angle ? with_states(random_targets(1), 1, false) : std::vector<Target>{};
    const std::vector<Target> moving = run_moving ? with_states(random_targets(2), 2, true) : std::vector<Target>{};

    std::vector<Record> sweep_cold, sweep_warm, random_cold, random_warm, rest_angle_cold, moving_cold;
    for (const Target& t : sweep) {
      const planner::PlanningProblem p = MakeProblem(model, t);
      sweep_cold.push_back(MakeRecord("sweep", "cold", t, p, Timed([&] { return planner::Solve(p, options); })));
    }
    {
      planner::Planner warm(options);
      for (const Target& t : sweep) {
        const planner::PlanningProblem p = MakeProblem(model, t);
        sweep_warm.push_back(MakeRecord("sweep", "warm", t, p, Timed([&] { return warm.Solve(p); })));
      }
    }
    for (const Target& t : random) {
      const planner::PlanningProblem p = MakeProblem(model, t);
      random_cold.push_back(MakeRecord("random", "cold", t, p, Timed([&] { return planner::Solve(p, options); })));
    }
    if (!random.empty()) {
      planner::Planner warm(options);
      for (const Target& t : random) {
        warm.ClearCache();
        Target neighbour = t;
        neighbour.psi_deg = t.psi_deg < 179.0 ? t.psi_deg + 1.0 : t.psi_deg - 1.0;
        (void)warm.Solve(MakeProblem(model, neighbour));
        const planner::PlanningProblem p = MakeProblem(model, t);
        random_warm.push_back(MakeRecord("random", "warm", t, p, Timed([&] { return warm.Solve(p); })));
      }
    }
    for (const Target& t : rest_angle) {
      const planner::PlanningProblem p = MakeProblem(model, t);
      rest_angle_cold.push_back(MakeRecord("rest_angle", "cold", t, p, Timed([&] { return planner::Solve(p, options); })));
    }
    for (const Target& t : moving) {
      const planner::PlanningProblem p = MakeProblem(model, t);
      moving_cold.push_back(MakeRecord("moving", "cold", t, p, Timed([&] { return planner::Solve(p, options); })));
    }
    ModelRows rows{model,
                   Summarise("sweep cold", sweep_cold),
                   Summarise("sweep warm", sweep_warm),
                   Summarise("random cold", random_cold),
                   Summarise("random warm", random_warm),
                   Summarise("rest_angle cold", rest_angle_cold),
                   Summarise("moving cold", moving_cold),
                   peak1,
                   peak2};
    std::printf("\nModel %s (peak rates of the 180 deg slew: %.4f, %.4f)\n",
                std::string(retarget::core::ModelName(model)).c_str(), peak1, peak2);
    std::printf("  %-16s %6s %9s %9s %9s %9s %9s %10s %10s %9s %7s\n", "set", "solves", "optimal", "flyable",
                "median", "p99", "max", "integr.", "1 integr.", "solve /", "warm");
    std::printf("  %-16s %6s %9s %9s %9s %9s %9s %10s %10s %9s %7s\n", "", "", "", "", "ms", "ms", "ms", "/solve",
                "us", "1 integr.", "starts");
    for (const Row* r : {&rows.sweep_cold, &rows.sweep_warm, &rows.random_cold, &rows.random_warm,
                         &rows.rest_angle_cold, &rows.moving_cold}) {
      if (r->n > 0) PrintRow(*r);
    }
    if (options.max_solve_time_ms > 0.0) {
      // The budget as a contract (issue 8): every call returns within it plus a small margin.
      for (const Row* r : {&rows.sweep_cold, &rows.sweep_warm, &rows.random_cold, &rows.random_warm,
                           &rows.rest_angle_cold, &rows.moving_cold}) {
        if (r->n == 0) continue;
        std::printf("  budget %g ms, %-16s %4d time_limit; slowest call %9.3f ms wall, %+8.3f ms past the budget\n",
                    options.max_solve_time_ms, r->label.c_str(), r->time_limit, r->max_wall_ms,
                    r->max_wall_ms - options.max_solve_time_ms);
      }
    }
    summary.push_back(rows);
    for (auto* set : {&sweep_cold, &sweep_warm, &random_cold, &random_warm, &rest_angle_cold, &moving_cold}) {
      for (const Record& r : *set) {
        if (!r.optimal) {
          const retarget::core::State& x = r.target.initial_state;
          std::printf("  %s %s %s %s Psi=%.6f deg R=%s x0=%.17g,%.17g,%.17g,%.17g: %s (%.1f ms) -- %s\n",
                      r.flyable ? "NOT OPTIMAL, FLYABLE" : "FAILURE", std::string(retarget::core::ModelName(model)).c_str(), r.set.c_str(), r.mode.c_str(),
                      r.target.psi_deg, DistanceText(r.target.distance).c_str(), x(0), x(1), x(2), x(3),
                      r.status.c_str(), r.solve_ms, r.message.c_str());
        }
        all.push_back(r);
        all.back().set = std::string(retarget::core::ModelName(model)) + "," + r.set;
      }
    }
  }

  auto rate = [](const Row& r) { return r.n ? 100.0 * r.optimal / r.n : 0.0; };
  auto verdict = [](bool ok) { return ok ? "met" : "NOT met"; };
  std::printf("\nAgainst issue 3's and issue 8's targets (2-core machine; a set not run is skipped):\n");
  for (const ModelRows& m : summary) {
    const std::string name(retarget::core::ModelName(m.model));
    if (m.sweep_cold.n > 0) {
      std::printf("  %s: sweep convergence 100%%: cold %.2f%% %s, warm %.2f%% %s\n", name.c_str(), rate(m.sweep_cold),
                  verdict(m.sweep_cold.optimal == m.sweep_cold.n), rate(m.sweep_warm),
                  verdict(m.sweep_warm.optimal == m.sweep_warm.n));
    }
    if (m.random_cold.n > 0) {
      std::printf("  %s: random convergence >= 99.9%%: cold %.2f%% %s, warm %.2f%% %s\n", name.c_str(),
                  rate(m.random_cold), verdict(rate(m.random_cold) >= 99.9), rate(m.random_warm),
                  verdict(rate(m.random_warm) >= 99.9));
    }
    if (m.rest_angle_cold.n > 0) {
      std::printf("  %s: rest_angle convergence 100%%: %.2f%% %s; cold p99 <= 5 ms: %.3f ms %s; max <= 10 ms: "
                  "%.3f ms %s\n",
                  name.c_str(), rate(m.rest_angle_cold), verdict(m.rest_angle_cold.optimal == m.rest_angle_cold.n),
                  m.rest_angle_cold.p99_ms, verdict(m.rest_angle_cold.p99_ms <= 5.0), m.rest_angle_cold.max_ms,
                  verdict(m.rest_angle_cold.max_ms <= 10.0));
    }
    if (m.moving_cold.n > 0) {
      std::printf("  %s: moving convergence >= 99.9%%: %.2f%% %s; cold p99 <= 20 ms: %.3f ms %s\n", name.c_str(),
                  rate(m.moving_cold), verdict(rate(m.moving_cold) >= 99.9), m.moving_cold.p99_ms,
                  verdict(m.moving_cold.p99_ms <= 20.0));
    }
    if ((m.model == Model::C || m.model == Model::D) && m.sweep_cold.n > 0 && m.random_cold.n > 0) {
      const double cold_median = std::max(m.sweep_cold.median_ms, m.random_cold.median_ms);
      const double cold_p99 = std::max(m.sweep_cold.p99_ms, m.random_cold.p99_ms);
      const double cold_max = std::max(m.sweep_cold.max_ms, m.random_cold.max_ms);
      const double warm_median = std::max(m.sweep_warm.median_ms, m.random_warm.median_ms);
      std::printf("  %s: cold median <= 10 ms: %.3f ms %s; cold p99 <= 5 ms (issue 8): %.3f ms %s; cold max <= "
                  "10 ms: %.3f ms %s; warm median <= 0.5 ms: %.3f ms %s (worst of sweep and random)\n",
                  name.c_str(), cold_median, verdict(cold_median <= 10.0), cold_p99, verdict(cold_p99 <= 5.0),
                  cold_max, verdict(cold_max <= 10.0), warm_median, verdict(warm_median <= 0.5));
    }
  }
  if (!csv_path.empty()) {
    std::ofstream csv(csv_path);
    if (!csv) {
      std::fprintf(stderr, "retarget_bench_planner: cannot write %s\n", csv_path.c_str());
      return 2;
    }
    csv << "model,set,mode,psi_deg,distance,status,optimal,solve_ms,integrations,warm_started,tf,integration_us,x1,x2,x3,x4,flyable\n";
    csv.precision(12);
    for (const Record& r : all) {
      csv << r.set << "," << r.mode << "," << r.target.psi_deg << "," << DistanceText(r.target.distance) << ","
          << r.status << "," << (r.optimal ? 1 : 0) << "," << r.solve_ms << "," << r.integrations << ","
          << (r.warm_started ? 1 : 0) << "," << r.final_time << "," << r.integration_us;
      for (int i = 0; i < 4; ++i) csv << "," << r.target.initial_state(i);
      csv << "," << (r.flyable ? 1 : 0) << "\n";
    }
  }
  return 0;
}
