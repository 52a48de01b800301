// retarget_bench_ipopt_baseline: the planner against the peer a user would pick (issue 8), a
// direct transcription of the same minimum-time pointing problem solved by IPOPT
// (coinor-libipopt-dev, a benchmark-only dependency), on the same targets in the same run.
// Not a test: it prints what it measures.
//
// The transcription: trapezoidal collocation on N (default 100) uniform intervals of
// [0, t_f]; unknowns x_0..x_N, u_0..u_N (|u_i| <= 1) and t_f; minimise t_f subject to the
// defects x_{k+1} - x_k - h/2 (f(x_k, u_k) + f(x_{k+1}, u_{k+1})) = 0 (h = t_f / N), x_0
// fixed, x2 = x4 = 0 and Eq. (12) at x_N. Exact first derivatives from core's analytic
// Jacobians (StateJacobianOf, ControlInput, PointingResidualGradient); the Hessian by IPOPT's
// limited-memory quasi-Newton. One good start, favourable to IPOPT: the states interpolated
// linearly from x(0) to the planner's final state, controls zero, t_f 1.1 times the
// planner's.
//
// Figures per target: the planner's cold solve time (PlanSummary::solve_time_ms) and t_f;
// IPOPT's wall time, iterations, status and |t_f - planner t_f| / planner t_f (the planner's
// t_f agrees with an independent reference to 1e-11, docs/REPRODUCTION.md, so this is the
// transcription's error); their ratio. Medians over the targets per model at the end.
//
//   retarget_bench_ipopt_baseline [--models C,D] [--intervals N] [--angles 15,30,...]
#include "retarget/core/dynamics.hpp"
#include "retarget/planner/planner.hpp"

#include <CLI/CLI.hpp>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace core = retarget::core;
namespace planner = retarget::planner;
using Ipopt::Index;
using Ipopt::Number;

constexpr double kPi = 3.14159265358979323846;

// The trapezoidal transcription as an IPOPT TNLP (models C and D: both controls driven).
class Transcription : public Ipopt::TNLP {
 public:
  Transcription(const core::Vehicle& vehicle, const core::State& x0, const core::Target& target, int intervals,
                const core::State& final_guess, double tf_guess)
      : v_(vehicle), x0_(x0), target_(target), N_(intervals), xf_guess_(final_guess), tf_guess_(tf_guess) {}

  double final_time = std::nan("");
  core::State final_state = core::State::Zero();
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = Vars();
    m = 4 * N_ + 3;
    nnz_jac_g = 4 * N_ * 13 + 1 + 1 + 4;
    nnz_h_lag = 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -1e19;
      x_u[i] = 1e19;
    }
    for (int i = 0; i < 4; ++i) x_l[X(0) + i] = x_u[X(0) + i] = x0_(i);
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < 2; ++i) {
        x_l[U(k) + i] = -1.0;
        x_u[U(k) + i] = 1.0;
      }
    }
    x_l[T()] = 1e-3;
    x_u[T()] = 1e3;
    for (Index j = 0; j < m; ++j) g_l[j] = g_u[j] = 0.0;
    return true;
  }

  bool get_starting_point(Index, bool, Number* z, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 0; k <= N_; ++k) {
      const double s = static_cast<double>(k) / N_;
      for (int i = 0; i < 4; ++i) z[X(k) + i] = x0_(i) + s * (xf_guess_(i) - x0_(i));
      z[U(k)] = 0.0;
      z[U(k) + 1] = 0.0;
    }
    z[T()] = tf_guess_;
    return true;
  }

  bool eval_f(Index, const Number* z, bool, Number& obj) override {
    obj = z[T()];
    return true;
  }

  bool eval_grad_f(Index n, const Number*, bool, Number* grad) override {
    for (Index i = 0; i < n; ++i) grad[i] = 0.0;
    grad[T()] = 1.0;
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    const double h = z[T()] / N_;
    core::State f_prev = F(z, 0);
    for (int k = 0; k < N_; ++k) {
      const core::State f_next = F(z, k + 1);
      for (int i = 0; i < 4; ++i) {
        g[4 * k + i] = z[X(k + 1) + i] - z[X(k) + i] - 0.5 * h * (f_prev(i) + f_next(i));
      }
      f_prev = f_next;
    }
    const core::State xN = StateAt(z, N_);
    g[4 * N_] = xN(1);
    g[4 * N_ + 1] = xN(3);
    g[4 * N_ + 2] = core::PointingResidual(target_, xN);
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      Index e = 0;
      for (int k = 0; k < N_; ++k) {
        for (int i = 0; i < 4; ++i) {
          const Index row = 4 * k + i;
          for (int j = 0; j < 4; ++j) rows[e] = row, cols[e++] = X(k) + j;
          for (int j = 0; j < 4; ++j) rows[e] = row, cols[e++] = X(k + 1) + j;
          for (int j = 0; j < 2; ++j) rows[e] = row, cols[e++] = U(k) + j;
          for (int j = 0; j < 2; ++j) rows[e] = row, cols[e++] = U(k + 1) + j;
          rows[e] = row, cols[e++] = T();
        }
      }
      rows[e] = 4 * N_, cols[e++] = X(N_) + 1;
      rows[e] = 4 * N_ + 1, cols[e++] = X(N_) + 3;
      for (int j = 0; j < 4; ++j) rows[e] = 4 * N_ + 2, cols[e++] = X(N_) + j;
      return true;
    }
    const double h = z[T()] / N_;
    Index e = 0;
    for (int k = 0; k < N_; ++k) {
      const core::State xa = StateAt(z, k), xb = StateAt(z, k + 1);
      const core::Control ua = ControlAt(z, k), ub = ControlAt(z, k + 1);
      const core::StateJacobian Ja = core::StateJacobianOf(v_, xa, ua), Jb = core::StateJacobianOf(v_, xb, ub);
      const core::ControlMatrix Ga = core::ControlInput(v_, xa), Gb = core::ControlInput(v_, xb);
      const core::State fa = core::StateDerivative(v_, xa, ua), fb = core::StateDerivative(v_, xb, ub);
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) values[e++] = (i == j ? -1.0 : 0.0) - 0.5 * h * Ja(i, j);
        for (int j = 0; j < 4; ++j) values[e++] = (i == j ? 1.0 : 0.0) - 0.5 * h * Jb(i, j);
        for (int j = 0; j < 2; ++j) values[e++] = -0.5 * h * Ga(i, j);
        for (int j = 0; j < 2; ++j) values[e++] = -0.5 * h * Gb(i, j);
        values[e++] = -0.5 / N_ * (fa(i) + fb(i));
      }
    }
    values[e++] = 1.0;
    values[e++] = 1.0;
    const core::State grad = core::PointingResidualGradient(target_, StateAt(z, N_));
    for (int j = 0; j < 4; ++j) values[e++] = grad(j);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn s, Index, const Number* z, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    final_time = z[T()];
    final_state = StateAt(z, N_);
  }

 private:
  Index Vars() const { return 6 * (N_ + 1) + 1; }
  Index X(int k) const { return 4 * k; }
  Index U(int k) const { return 4 * (N_ + 1) + 2 * k; }
  Index T() const { return 6 * (N_ + 1); }
  core::State StateAt(const Number* z, int k) const {
    return core::State(z[X(k)], z[X(k) + 1], z[X(k) + 2], z[X(k) + 3]);
  }
  core::Control ControlAt(const Number* z, int k) const { return core::Control(z[U(k)], z[U(k) + 1]); }
  core::State F(const Number* z, int k) const { return core::StateDerivative(v_, StateAt(z, k), ControlAt(z, k)); }

  core::Vehicle v_;
  core::State x0_;
  core::Target target_;
  int N_;
  core::State xf_guess_;
  double tf_guess_;
};

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The planner against a direct-transcription IPOPT baseline on the same targets (issue 8)"};
  std::string models_text = "C,D";
  std::string angles_text = "1,15,30,45,60,75,90,105,120,135,150,165,180";
  int intervals = 100;
  app.add_option("--models", models_text, "comma-separated models (C, D)");
  app.add_option("--angles", angles_text, "comma-separated target angles Psi, deg (R = 100)");
  app.add_option("--intervals", intervals, "collocation intervals")->check(CLI::Range(2, 100000));
  CLI11_PARSE(app, argc, argv);
  std::vector<core::Model> models;
  std::vector<double> angles;
  try {
    std::stringstream m(models_text), a(angles_text);
    std::string item;
    while (std::getline(m, item, ',')) {
      const core::Model model = core::ParseModel(item);
      if (model != core::Model::C && model != core::Model::D) throw std::invalid_argument("models C and D only");
      models.push_back(model);
    }
    while (std::getline(a, item, ',')) angles.push_back(std::stod(item));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_ipopt_baseline: %s\n", e.what());
    return 2;
  }

  std::printf("retarget_bench_ipopt_baseline: trapezoidal collocation, %d intervals, exact Jacobian, L-BFGS "
              "Hessian, tol 1e-8; planner cold solves, default PlannerOptions; R = 100, from rest\n", intervals);
  std::printf("%-5s %7s %13s %10s %13s %11s %10s %6s %-22s %9s\n", "model", "Psi deg", "planner t_f", "planner ms",
              "IPOPT t_f", "t_f error", "IPOPT ms", "iter", "IPOPT status", "IPOPT /");
  std::printf("%-5s %7s %13s %10s %13s %11s %10s %6s %-22s %9s\n", "", "", "", "", "", "(rel.)", "", "", "",
              "planner");
  for (core::Model model : models) {
    std::vector<double> planner_ms, ipopt_ms, errors, ratios;
    for (double deg : angles) {
      planner::PlanningProblem p;
      p.vehicle.model = model;
      p.target.angle_rad = deg * kPi / 180.0;
      p.target.distance = 100.0;
      const planner::PlanSummary s = planner::Solve(p);
      if (!s.IsOptimal()) {
        std::printf("%-5s %7.1f planner: %s\n", std::string(core::ModelName(model)).c_str(), deg, s.message.c_str());
        continue;
      }
      Ipopt::SmartPtr<Ipopt::IpoptApplication> ipopt = IpoptApplicationFactory();
      ipopt->Options()->SetIntegerValue("print_level", 0);
      ipopt->Options()->SetStringValue("sb", "yes");
      ipopt->Options()->SetStringValue("hessian_approximation", "limited-memory");
      ipopt->Options()->SetNumericValue("tol", 1e-8);
      ipopt->Options()->SetIntegerValue("max_iter", 3000);
      if (ipopt->Initialize() != Ipopt::Solve_Succeeded) {
        std::fprintf(stderr, "retarget_bench_ipopt_baseline: IPOPT failed to initialise\n");
        return 3;
      }
      Ipopt::SmartPtr<Transcription> nlp =
          new Transcription(p.vehicle, p.initial_state, p.target, intervals, s.predicted_final_state, 1.1 * s.final_time);
      const auto start = std::chrono::steady_clock::now();
      const Ipopt::ApplicationReturnStatus rc = ipopt->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      const int iterations = Ipopt::IsValid(ipopt->Statistics()) ? ipopt->Statistics()->IterationCount() : -1;
      const bool solved = rc == Ipopt::Solve_Succeeded || rc == Ipopt::Solved_To_Acceptable_Level;
      const double error = std::abs(nlp->final_time - s.final_time) / s.final_time;
      std::printf("%-5s %7.1f %13.9f %10.3f %13.9f %11.2e %10.2f %6d %-22s %9.0f\n",
                  std::string(core::ModelName(model)).c_str(), deg, s.final_time, s.solve_time_ms, nlp->final_time,
                  error, ms, iterations, solved ? "solved" : ("failed (" + std::to_string(rc) + ")").c_str(),
                  ms / s.solve_time_ms);
      if (solved) {
        planner_ms.push_back(s.solve_time_ms);
        ipopt_ms.push_back(ms);
        errors.push_back(error);
        ratios.push_back(ms / s.solve_time_ms);
      }
    }
    std::printf("%-5s median over %zu solved targets: planner %.3f ms, IPOPT %.2f ms, t_f error %.2e, IPOPT / planner "
                "%.0f (min %.0f)\n",
                std::string(core::ModelName(model)).c_str(), ratios.size(), Median(planner_ms), Median(ipopt_ms),
                Median(errors), Median(ratios), ratios.empty() ? std::nan("") : *std::min_element(ratios.begin(), ratios.end()));
  }
  return 0;
}
