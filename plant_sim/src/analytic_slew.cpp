#include "retarget/sim/analytic_slew.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace retarget::sim {

core::State AnalyticSlew::StateAt(double time) const {
  core::State x = initial_state;
  const double half = 0.5 * final_time;
  // Compare absolute times so that StateAt(start_time + final_time) is exactly at rest.
  double t = std::max(time - start_time, 0.0);
  if (time >= start_time + final_time) t = final_time;
  const double a = direction * acceleration;
  double angle = 0.0, rate = 0.0;
  if (t <= half) {
    angle = 0.5 * a * t * t;
    rate = a * t;
  } else {
    const double left = final_time - t;  // mirror image of the acceleration phase
    angle = a * half * half - 0.5 * a * left * left;
    rate = a * left;
  }
  x(joint) += angle;
  x(joint + 1) = rate;
  return x;
}

AnalyticSlew BangBangSlew(const core::Vehicle& vehicle, const core::State& initial_state,
                          double slew_rad, double start_time) {
  if (vehicle.model != core::Model::A && vehicle.model != core::Model::B) {
    throw std::invalid_argument("BangBangSlew: model " + std::string(core::ModelName(vehicle.model)) +
                                " has two free joints; the analytic slew is for models A and B");
  }
  if (!std::isfinite(slew_rad) || slew_rad == 0.0) {
    throw std::invalid_argument("BangBangSlew: slew must be finite and non-zero, got " +
                                std::to_string(slew_rad));
  }
  if (!std::isfinite(start_time)) throw std::invalid_argument("BangBangSlew: start time is not finite");
  if (initial_state(1) != 0.0 || initial_state(3) != 0.0) {
    throw std::invalid_argument("BangBangSlew: the vehicle must start at rest, rates are " +
                                std::to_string(initial_state(1)) + " and " +
                                std::to_string(initial_state(3)));
  }
  AnalyticSlew s;
  s.start_time = start_time;
  s.initial_state = initial_state;
  s.direction = slew_rad > 0.0 ? 1 : -1;
  if (vehicle.model == core::Model::A) {
    const double inertia = core::MassMatrix(vehicle.mass, initial_state(2))(0, 0);
    s.acceleration = vehicle.torque_limit_1 / inertia;
    s.joint = 0;
  } else {
    s.acceleration = vehicle.torque_limit_2 / vehicle.mass.I2;
    s.joint = 2;
  }
  s.final_time = 2.0 * std::sqrt(std::abs(slew_rad) / s.acceleration);
  const double u = s.direction;
  const double mid = start_time + 0.5 * s.final_time, end = start_time + s.final_time;
  if (vehicle.model == core::Model::A) {
    s.segments = {{start_time, mid, u, 0.0}, {mid, end, -u, 0.0}};
  } else {
    s.segments = {{start_time, mid, 0.0, u}, {mid, end, 0.0, -u}};
  }
  return s;
}

}  // namespace retarget::sim
