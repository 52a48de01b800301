// retarget_reproduce_paper: the figures docs/REPRODUCTION.md quotes, computed afresh.
//
// For the paper's vehicle (I1 = I2 = 0.25, I3 = 1, I4 = 0.375, equal torque limits) and R = 100:
//   1. t_f of model B against model A (the paper's "35.5 %", ERRATA: 35.4 %);
//   2. models C and D over a grid of Psi: t_f and the control structure (switch counts and
//      initial signs of u1 and u2), every solve by the main planner (cold) and, unless
//      --no-sto, by the switching-time optimisation as a second opinion;
//   3. every change of a structural feature between neighbouring grid points located by
//      bisection on the solution's structure to --tolerance-deg: the number of u1 switches
//      (C: one / three / two; D: one / two), whether u2 switches before or after u1's first
//      switch (C), whether D's two controls switch at the same time (|tau_u1 - tau_u2| <=
//      1e-6 t_f), and the number of u2 switches;
//   4. C at 57.3 deg: H_u1 between u1's second and third switches and dH_u1/dt at them
//      (the paper's Figs. 7-8: "not singular");
//   5. C against D and against B over the grid;
//   6. the signs of the joint angles along the trajectories (shoulder negative, elbow positive).
//
//   retarget_reproduce_paper [--grid-deg 1] [--tolerance-deg 1e-4] [--no-sto | --no-planner] [--models C,D] [--distance R]
#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

using retarget::core::Model;
namespace core = retarget::core;
namespace planner = retarget::planner;

constexpr double kPi = 3.14159265358979323846;
double kDistance = 100.0;  // the paper's R; --distance changes it

enum class Method { kPlanner, kSto };

const char* MethodName(Method m) { return m == Method::kPlanner ? "planner" : "STO"; }

// One solution reduced to what the claims are about.
struct Outcome {
  bool ok = false;
  std::string failure;
  double tf = 0.0;
  int s1 = 0, s2 = 0;  // initial signs
  std::vector<double> u1, u2;  // switch times
  double runner_up_gap = std::nan("");  // STO only
  // Extremes of the joint angles over the samples with t > 0 (the paper's "the elbow
  // rotation is always positive and the shoulder rotation always negative").
  double x1_min = 0.0, x1_max = 0.0, x3_min = 0.0, x3_max = 0.0;

  int n1() const { return static_cast<int>(u1.size()); }
  int n2() const { return static_cast<int>(u2.size()); }
};

Outcome Solve(Method method, Model model, double psi_deg) {
  Outcome out;
  core::Vehicle vehicle;
  vehicle.model = model;
  core::Target target;
  target.angle_rad = psi_deg * kPi / 180.0;
  target.distance = kDistance;
  if (method == Method::kPlanner) {
    planner::PlanningProblem p;
    p.vehicle = vehicle;
    p.target = target;
    const planner::PlanSummary s = planner::Solve(p);
    out.ok = s.IsOptimal();
    out.tf = s.final_time;
    out.s1 = s.u1_initial > 0 ? 1 : (s.u1_initial < 0 ? -1 : 0);
    out.s2 = s.u2_initial > 0 ? 1 : (s.u2_initial < 0 ? -1 : 0);
    out.u1 = s.u1_switch_times;
    out.u2 = s.u2_switch_times;
    bool first = true;
    for (const planner::TrajectorySample& x : s.trajectory) {
      if (x.time <= 0.0) continue;
      out.x1_min = first ? x.state(0) : std::min(out.x1_min, x.state(0));
      out.x1_max = first ? x.state(0) : std::max(out.x1_max, x.state(0));
      out.x3_min = first ? x.state(2) : std::min(out.x3_min, x.state(2));
      out.x3_max = first ? x.state(2) : std::max(out.x3_max, x.state(2));
      first = false;
    }
    if (!out.ok) out.failure = std::string(planner::PlanStatusName(s.status)) + ": " + s.message;
    return out;
  }
  const planner::StructureSearchSummary r = planner::SearchSwitchingStructures(vehicle, core::State::Zero(), target);
  out.ok = r.found;
  if (!r.found) {
    out.failure = "no structure converged";
    return out;
  }
  out.tf = r.best.final_time;
  out.s1 = r.best.schedule.u1.initial_sign;
  out.s2 = r.best.schedule.u2.initial_sign;
  out.u1 = r.best.schedule.u1.switch_times;
  out.u2 = r.best.schedule.u2.switch_times;
  out.runner_up_gap = r.runner_up_relative_gap;
  std::vector<double> times;
  for (int k = 1; k <= 200; ++k) times.push_back(k == 200 ? out.tf : out.tf * k / 200.0);
  const std::vector<core::State> states = planner::SampleBangBang(vehicle, core::State::Zero(), r.best.schedule, times);
  out.x1_min = out.x1_max = states.front()(0);
  out.x3_min = out.x3_max = states.front()(2);
  for (const core::State& x : states) {
    out.x1_min = std::min(out.x1_min, x(0));
    out.x1_max = std::max(out.x1_max, x(0));
    out.x3_min = std::min(out.x3_min, x(2));
    out.x3_max = std::max(out.x3_max, x(2));
  }
  return out;
}

std::string StructureText(const Outcome& o) {
  std::ostringstream out;
  out << "u1 " << (o.s1 > 0 ? "+" : "-") << " x" << o.n1() << ", u2 " << (o.s2 > 0 ? "+" : "-") << " x" << o.n2();
  return out.str();
}

std::string FractionsText(const Outcome& o) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(4);
  out << "u1 at";
  for (double t : o.u1) out << " " << t / o.tf;
  out << "; u2 at";
  for (double t : o.u2) out << " " << t / o.tf;
  out << " (fractions of t_f)";
  return out.str();
}

// A structural feature: an integer computed from an outcome.
struct Feature {
  std::string name;
  std::function<int(const Outcome&)> value;
  std::function<std::string(int)> text;
};

std::vector<Feature> Features(Model model) {
  std::vector<Feature> f;
  f.push_back({"u1 switch count", [](const Outcome& o) { return o.n1(); },
               [](int v) { return std::to_string(v) + " switch" + (v == 1 ? "" : "es"); }});
  f.push_back({"u2 switch count", [](const Outcome& o) { return o.n2(); },
               [](int v) { return std::to_string(v) + " switch" + (v == 1 ? "" : "es"); }});
  f.push_back({"initial signs", [](const Outcome& o) { return 10 * o.s1 + o.s2; },
               [](int v) {
                 const int s1 = v > 5 ? 1 : (v < -5 ? -1 : 0);
                 const int s2 = v - 10 * s1;
                 return std::string("u1 ") + (s1 > 0 ? "+" : "-") + ", u2 " + (s2 > 0 ? "+" : "-");
               }});
  if (model == Model::C) {
    f.push_back({"u2's switch against u1's first",
                 [](const Outcome& o) {
                   if (o.u1.empty() || o.u2.empty()) return 0;
                   return o.u2.front() < o.u1.front() ? -1 : 1;
                 },
                 [](int v) { return std::string(v < 0 ? "u2 first" : (v > 0 ? "u1 first" : "n/a")); }});
  }
  if (model == Model::D) {
    f.push_back({"u1 and u2 switch together",
                 [](const Outcome& o) {
                   return (o.n1() == 1 && o.n2() == 1 && std::abs(o.u1[0] - o.u2[0]) <= 1e-6 * o.tf) ? 1 : 0;
                 },
                 [](int v) { return std::string(v ? "together" : "apart"); }});
  }
  return f;
}

struct Transition {
  std::string feature;
  double below = 0.0, above = 0.0;  // bracket, deg
  std::string text_below, text_above;
  std::string structure_below, structure_above;
  double gap_below = std::nan(""), gap_above = std::nan("");
  int solves = 0;
};

}  // namespace

int Run(int argc, char** argv);

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_reproduce_paper: %s\n", e.what());
    return 1;
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"Recompute the paper's claims (docs/REPRODUCTION.md)"};
  double grid_deg = 1.0;
  double tolerance_deg = 1e-4;
  bool no_sto = false;
  std::string models_text = "C,D";
  app.add_option("--grid-deg", grid_deg, "grid step of the sweep over Psi, deg")->check(CLI::Range(0.01, 30.0));
  app.add_option("--tolerance-deg", tolerance_deg, "width of the bisection brackets, deg")->check(CLI::Range(1e-8, 1.0));
  app.add_flag("--no-sto", no_sto, "skip the switching-time optimisation (planner only; much faster)");
  bool no_planner = false;
  app.add_flag("--no-planner", no_planner, "skip the planner (STO only; sections 4 and 5 still use the planner)");
  app.add_option("--models", models_text, "models to sweep (C and/or D)");
  std::string distance_text = "100";
  app.add_option("--distance", distance_text, "target distance R in units of L1 (> 1, or inf); the paper's is 100");
  CLI11_PARSE(app, argc, argv);

  try {
    kDistance = distance_text == "inf" ? std::numeric_limits<double>::infinity() : std::stod(distance_text);
  } catch (const std::exception&) {
    std::fprintf(stderr, "retarget_reproduce_paper: --distance: not a number: %s\n", distance_text.c_str());
    return 2;
  }
  if (!(kDistance > 1.0)) {
    std::fprintf(stderr, "retarget_reproduce_paper: --distance must be > 1 or inf, got %s\n", distance_text.c_str());
    return 2;
  }
  std::vector<Method> methods;
  if (!no_planner) methods.push_back(Method::kPlanner);
  if (!no_sto) methods.push_back(Method::kSto);
  if (methods.empty()) {
    std::fprintf(stderr, "retarget_reproduce_paper: --no-sto and --no-planner leave nothing to run\n");
    return 2;
  }
  std::vector<Model> models;
  {
    std::stringstream in(models_text);
    std::string item;
    while (std::getline(in, item, ',')) {
      try {
        const Model m = core::ParseModel(item);
        if (m != Model::C && m != Model::D) throw std::invalid_argument("only C and D are swept, got " + item);
        models.push_back(m);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "retarget_reproduce_paper: --models: %s\n", e.what());
        return 2;
      }
    }
  }

  // 1. B against A.
  std::printf("== 1. Model B against model A (R = %.0f and R = inf)\n", kDistance);
  std::printf("  %8s %10s %12s %12s %10s %12s %10s\n", "Psi deg", "method", "tf A", "tf B", "B/A", "tf B (inf)", "B/A inf");
  for (double psi : {10.0, 45.0, 90.0, 135.0, 180.0}) {
    for (Method method : methods) {
      auto tf_of = [&](Model m, double distance) {
        core::Vehicle v;
        v.model = m;
        core::Target t;
        t.angle_rad = psi * kPi / 180.0;
        t.distance = distance;
        if (method == Method::kPlanner) {
          planner::PlanningProblem p;
          p.vehicle = v;
          p.target = t;
          const planner::PlanSummary s = planner::Solve(p);
          return s.IsOptimal() ? s.final_time : std::nan("");
        }
        const planner::StructureSearchSummary r = planner::SearchSwitchingStructures(v, core::State::Zero(), t);
        return r.found ? r.best.final_time : std::nan("");
      };
      const double a = tf_of(Model::A, kDistance), b = tf_of(Model::B, kDistance);
      const double a_inf = tf_of(Model::A, std::numeric_limits<double>::infinity());
      const double b_inf = tf_of(Model::B, std::numeric_limits<double>::infinity());
      std::printf("  %8.1f %10s %12.9f %12.9f %9.4f%% %12.9f %9.4f%%\n", psi, MethodName(method), a, b,
                  100.0 * b / a, b_inf, 100.0 * b_inf / a_inf);
    }
  }
  std::printf("  sqrt(I2 / (I3 + I2 + 2 I4)) = sqrt(0.25 / 2) = %.6f\n", std::sqrt(0.125));

  for (Model model : models) {
    const std::string name(core::ModelName(model));
    std::printf("\n== 2. Model %s, R = %.0f: grid of %.3g deg over (0, 180]\n", name.c_str(), kDistance, grid_deg);
    std::vector<double> grid;
    for (double psi = grid_deg; psi <= 180.0 + 1e-9; psi += grid_deg) grid.push_back(std::min(psi, 180.0));
    for (Method method : methods) {
      std::vector<Outcome> sweep;
      int failures = 0;
      for (double psi : grid) {
        sweep.push_back(Solve(method, model, psi));
        if (!sweep.back().ok) {
          ++failures;
          std::printf("  FAILURE %s %s Psi=%.4f: %s\n", MethodName(method), name.c_str(), psi, sweep.back().failure.c_str());
        }
      }
      std::printf("  %s: %zu solves, %d failures\n", MethodName(method), grid.size(), failures);
      // Signs of the joint angles along the trajectories.
      {
        double x1_max = -1e9, x3_min = 1e9;
        double x1_max_at = 0.0, x3_min_at = 0.0;
        for (size_t i = 0; i < grid.size(); ++i) {
          if (!sweep[i].ok) continue;
          if (sweep[i].x1_max > x1_max) {
            x1_max = sweep[i].x1_max;
            x1_max_at = grid[i];
          }
          if (sweep[i].x3_min < x3_min) {
            x3_min = sweep[i].x3_min;
            x3_min_at = grid[i];
          }
        }
        std::printf("  %s: over all trajectories (t > 0): max shoulder angle x1 = %+.4e rad (at Psi %.1f), "
                    "min elbow angle x3 = %+.4e rad (at Psi %.1f)\n",
                    MethodName(method), x1_max, x1_max_at, x3_min, x3_min_at);
        for (size_t k = grid.size() >= 2 ? grid.size() - 2 : 0; k < grid.size(); ++k) {
          const Outcome& o = sweep[k];
          std::printf("  %s: at Psi = %.1f deg: x1 in [%+.4f, %+.4f] rad, x3 in [%+.4f, %+.4f] rad (%s)\n",
                      MethodName(method), grid[k], o.x1_min, o.x1_max, o.x3_min, o.x3_max, StructureText(o).c_str());
        }
      }
      // Regions of identical structure.
      std::printf("  %s structure regions (grid points):\n", MethodName(method));
      size_t start = 0;
      for (size_t i = 1; i <= grid.size(); ++i) {
        if (i == grid.size() || StructureText(sweep[i]) != StructureText(sweep[start]) || sweep[i].ok != sweep[start].ok) {
          std::printf("    %8.3f .. %8.3f deg: %s\n", grid[start], grid[i - 1],
                      sweep[start].ok ? StructureText(sweep[start]).c_str() : "FAILED");
          start = i;
        }
      }
      // 3. Bisection of every feature change.
      std::printf("  %s transitions by bisection to %.1e deg:\n", MethodName(method), tolerance_deg);
      for (const Feature& feature : Features(model)) {
        for (size_t i = 1; i < grid.size(); ++i) {
          if (!sweep[i - 1].ok || !sweep[i].ok) continue;
          if (feature.value(sweep[i - 1]) == feature.value(sweep[i])) continue;
          // Bisect the first change in [lo, grid[i]]; if the value found above it is not yet
          // the grid point's, there is a further change (a narrow window): bisect again above.
          double lo = grid[i - 1];
          Outcome o_lo = sweep[i - 1];
          for (int change = 0; change < 4 && feature.value(o_lo) != feature.value(sweep[i]); ++change) {
            Transition t;
            t.feature = feature.name;
            const int v0 = feature.value(o_lo);
            double a = lo, b = grid[i];
            Outcome oa = o_lo, ob = sweep[i];
            bool stuck = false;
            while (b - a > tolerance_deg) {
              // The midpoint, or if the solve fails there (reported), a nearby point inside the bracket.
              double mid = 0.5 * (a + b);
              Outcome om = Solve(method, model, mid);
              ++t.solves;
              for (double shift : {0.1, -0.1, 0.2, -0.2, 0.3, -0.3}) {
                if (om.ok) break;
                std::printf("    FAILURE during bisection (%s, %s, Psi = %.6f deg): %s\n", MethodName(method),
                            name.c_str(), mid, om.failure.c_str());
                mid = 0.5 * (a + b) + shift * (b - a);
                om = Solve(method, model, mid);
                ++t.solves;
              }
              if (!om.ok) {
                std::printf("    bisection stopped: no solve succeeded inside [%.6f, %.6f]\n", a, b);
                stuck = true;
                break;
              }
              if (feature.value(om) == v0) {
                a = mid;
                oa = om;
              } else {
                b = mid;
                ob = om;
              }
            }
            std::printf("    %-32s %-18s below %.5f deg, %-18s from %.5f deg  [%s | %s]", feature.name.c_str(),
                        feature.text(v0).c_str(), a, feature.text(feature.value(ob)).c_str(), b,
                        StructureText(oa).c_str(), StructureText(ob).c_str());
            if (method == Method::kSto) std::printf(" runner-up gaps %.1e | %.1e", oa.runner_up_gap, ob.runner_up_gap);
            std::printf("  (%d solves)\n", t.solves);
            std::printf("      at %.5f: tf %.10f, %s\n      at %.5f: tf %.10f, %s\n", a, oa.tf,
                        FractionsText(oa).c_str(), b, ob.tf, FractionsText(ob).c_str());
            if (stuck) std::printf("      (the change lies inside the bracket above, which the solver could not resolve)\n");
            lo = b;
            o_lo = ob;
          }
        }
      }
      // 5. Against the other models.
      if (method == Method::kPlanner) {
        double min_ratio_b = 1e9, max_ratio_b = 0.0;
        for (size_t i = 0; i < grid.size(); ++i) {
          if (!sweep[i].ok) continue;
          core::Vehicle b;
          b.model = Model::B;
          planner::PlanningProblem p;
          p.vehicle = b;
          p.target.angle_rad = grid[i] * kPi / 180.0;
          p.target.distance = kDistance;
          const planner::PlanSummary sb = planner::Solve(p);
          if (!sb.IsOptimal()) continue;
          min_ratio_b = std::min(min_ratio_b, sweep[i].tf / sb.final_time);
          max_ratio_b = std::max(max_ratio_b, sweep[i].tf / sb.final_time);
        }
        std::printf("  planner: tf %s / tf B over the grid: %.4f .. %.4f\n", name.c_str(), min_ratio_b, max_ratio_b);
        std::printf("  planner: tf %s at 45 / 90 / 135 / 180 deg:", name.c_str());
        for (double psi : {45.0, 90.0, 135.0, 180.0}) {
          const auto it = std::find_if(grid.begin(), grid.end(), [&](double g) { return std::abs(g - psi) < 1e-9; });
          if (it != grid.end()) std::printf(" %.9f", sweep[it - grid.begin()].tf);
        }
        std::printf("\n");
      }
    }
  }

  // C against D on the grid (planner).
  if (models.size() == 2) {
    std::printf("\n== 5. C against D (planner, grid %.3g deg)\n", grid_deg);
    double max_rel = 0.0, at = 0.0;
    int c_faster = 0, d_faster = 0;
    auto difference = [](double psi) {
      const Outcome c = Solve(Method::kPlanner, Model::C, psi);
      const Outcome d = Solve(Method::kPlanner, Model::D, psi);
      return (c.ok && d.ok) ? (d.tf - c.tf) / c.tf : std::nan("");
    };
    double prev_psi = 0.0, prev_rel = std::nan("");
    for (double psi = grid_deg; psi <= 180.0 + 1e-9; psi += grid_deg) {
      const double rel = difference(psi);
      if (std::isnan(rel)) continue;
      if (std::abs(rel) > std::abs(max_rel)) {
        max_rel = rel;
        at = psi;
      }
      (rel > 0 ? c_faster : d_faster) += 1;
      if (!std::isnan(prev_rel) && (rel > 0) != (prev_rel > 0)) {
        double a = prev_psi, b = psi;
        const bool a_positive = prev_rel > 0;
        while (b - a > tolerance_deg) {
          const double mid = 0.5 * (a + b);
          const double r = difference(mid);
          if (std::isnan(r)) break;
          ((r > 0) == a_positive ? a : b) = mid;
        }
        std::printf("  t_f of C and D cross between %.5f and %.5f deg (%s faster below)\n", a, b,
                    a_positive ? "C" : "D");
      }
      prev_psi = psi;
      prev_rel = rel;
    }
    std::printf("  largest (tf D - tf C) / tf C = %+.4f%% at %.2f deg; C faster at %d grid points, D at %d\n",
                100.0 * max_rel, at, c_faster, d_faster);
    for (double psi : {1.0, 10.0, 30.0, 45.0, 60.0, 90.0, 120.0, 135.0, 150.0, 180.0}) {
      std::printf("    Psi %5.1f deg: (tf D - tf C) / tf C = %+.4f%%\n", psi, 100.0 * difference(psi));
    }
  }

  // 4. Figs. 7-8: C at 57.3 deg.
  {
    planner::PlanningProblem p;
    p.vehicle.model = Model::C;
    p.target.angle_rad = 57.3 * kPi / 180.0;
    p.target.distance = kDistance;
    const planner::PlanSummary s = planner::Solve(p);
    std::printf("\n== 4. Model C at 57.3 deg (Figs. 7-8), planner: %s\n", s.BriefReport().c_str());
    if (s.IsOptimal() && s.u1_switch_times.size() == 3) {
      double h_max = 0.0, h_between = 0.0;
      for (const planner::TrajectorySample& x : s.trajectory) {
        h_max = std::max(h_max, std::abs(x.switching(0)));
        if (x.time > s.u1_switch_times[1] && x.time < s.u1_switch_times[2]) {
          h_between = std::max(h_between, std::abs(x.switching(0)));
        }
      }
      std::printf("  max |H_u1| between u1's 2nd and 3rd switches = %.3e (%.3e of its max over [0, tf])\n", h_between,
                  h_between / h_max);
      for (int k = 0; k < 3; ++k) {
        const double ts = s.u1_switch_times[k];
        const auto it = std::min_element(s.trajectory.begin(), s.trajectory.end(),
                                         [&](const planner::TrajectorySample& a, const planner::TrajectorySample& b) {
                                           return std::abs(a.time - ts) < std::abs(b.time - ts);
                                         });
        std::printf("  u1 switch %d at t = %.9f (%.4f tf): H_u1 = %.2e, dH_u1/dt = %.4e\n", k + 1, ts, ts / s.final_time,
                    it->switching(0), it->switching_rate(0));
      }
    } else {
      std::printf("  (not a three-switch u1 solution; nothing to compare with Figs. 7-8)\n");
    }
  }
  return 0;
}
