// The energy lower bound of a turn of link 2 (turn_bound.hpp).
#include "turn_bound.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace retarget::planner::detail {

namespace {

constexpr double kPi = 3.14159265358979323846;

// beta and gamma of turn_bound.hpp, each maximised over theta2 on a grid. M^-1's entries are
// ratios of a linear and a quadratic in cos(theta2) with a positive denominator, smooth on
// the grid's scale, so 4001 samples miss the maximum by far less than the margin applied.
void Rates(const core::Vehicle& v, double* beta, double* gamma) {
  constexpr int kSamples = 4001;
  constexpr double kMargin = 1.0 + 1e-3;
  const Eigen::Vector2d c(1.0, 1.0);
  *beta = 0.0;
  *gamma = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const double theta2 = kPi * k / (kSamples - 1);  // M depends on cos(theta2) only
    core::State x = core::State::Zero();
    x(2) = theta2;
    const Eigen::Matrix2d M = core::MassMatrix(v.mass, theta2);
    const core::ControlMatrix G = core::ControlInput(v, x);  // rate rows: M^-1 b_i
    double b = 0.0;
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d g(G(1, i), G(3, i));
      b += std::sqrt(std::max(0.0, g.dot(M * g)));  // b_i^T M^-1 b_i = g^T M g
    }
    *beta = std::max(*beta, b);
    *gamma = std::max(*gamma, std::sqrt(c.dot(M.ldlt().solve(c))));
  }
  *beta *= kMargin;
  *gamma *= kMargin;
}

// integral_0^tf min(s0 + beta t, beta (tf - t)) dt.
double ReachableTurn(double s0, double beta, double tf) {
  if (s0 >= beta * tf) return 0.5 * beta * tf * tf;
  const double t_star = 0.5 * (tf - s0 / beta);
  return s0 * t_star + 0.5 * beta * t_star * t_star + 0.5 * beta * (tf - t_star) * (tf - t_star);
}

}  // namespace

double TurnLowerBound(const core::Vehicle& vehicle, const core::State& x0, double turn) {
  if (core::IsOneAxis(vehicle.model) || !(turn > 0.0)) return 0.0;
  double beta = 0.0, gamma = 0.0;
  Rates(vehicle, &beta, &gamma);
  if (!(beta > 0.0 && gamma > 0.0)) return 0.0;
  const double s0 = std::sqrt(std::max(0.0, 2.0 * core::KineticEnergy(vehicle.mass, x0)));
  const double need = turn / gamma;
  // ReachableTurn grows without bound in tf: bracket, then bisect to the least tf reaching it.
  double lo = 0.0, hi = 1.0;
  while (ReachableTurn(s0, beta, hi) < need) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ReachableTurn(s0, beta, mid) < need ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace retarget::planner::detail
