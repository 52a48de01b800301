// The canonical frame of a pointing problem (pipeline.hpp).
#include "pipeline.hpp"

#include <cmath>

namespace retarget::planner::detail {

using core::Model;

namespace {

// Bearing of the target from the elbow, minus link 2's absolute angle, in the shifted frame:
// the turn link 2 would make if the shoulder stayed put.
double EstimatedTurn(const core::Target& target, const core::State& x_shifted) {
  const double inv_r = target.InverseDistance();
  const double bearing = std::atan2(std::sin(target.angle_rad) - inv_r * std::sin(x_shifted(0)),
                                    std::cos(target.angle_rad) - inv_r * std::cos(x_shifted(0)));
  return core::WrapAngle(bearing - x_shifted(0) - x_shifted(2));
}

}  // namespace

Frame MakeFrame(const PlanningProblem& problem) {
  Frame f;
  f.shoulder_offset = problem.initial_state(0);
  core::State x = problem.initial_state;
  x(0) = 0.0;
  core::Target target = problem.target;
  target.angle_rad = core::WrapAngle(problem.target.angle_rad - f.shoulder_offset);
  double turn = EstimatedTurn(target, x);
  if (turn < 0.0) {
    f.sign = -1.0;
    x = -x;
    target.angle_rad = -target.angle_rad;
    turn = -turn;
  }
  f.turn = turn;
  f.canonical.vehicle = problem.vehicle;
  f.canonical.initial_state = x;
  f.canonical.target = target;
  return f;
}

}  // namespace retarget::planner::detail
