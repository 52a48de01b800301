#include "retarget/core/propagate.hpp"

#include <algorithm>
#include <cmath>

namespace retarget::core {

Control ControlAt(const std::vector<TorqueSegment>& segments, double t) {
  for (const TorqueSegment& s : segments) {
    if (t >= s.start_time && t < s.end_time) return Control(s.u1, s.u2);
  }
  return Control::Zero();
}

namespace {

State Rk4Step(const Vehicle& v, const State& x, const Control& u, double h) {
  const State k1 = StateDerivative(v, x, u);
  const State k2 = StateDerivative(v, x + 0.5 * h * k1, u);
  const State k3 = StateDerivative(v, x + 0.5 * h * k2, u);
  const State k4 = StateDerivative(v, x + h * k3, u);
  return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace

State Propagate(const Vehicle& vehicle, const State& x0, double t0, double t1,
                const std::vector<TorqueSegment>& segments, double max_step) {
  // Breakpoints inside (t0, t1): every segment start and end.
  std::vector<double> breaks;
  for (const TorqueSegment& s : segments) {
    if (s.start_time > t0 && s.start_time < t1) breaks.push_back(s.start_time);
    if (s.end_time > t0 && s.end_time < t1) breaks.push_back(s.end_time);
  }
  breaks.push_back(t1);
  std::sort(breaks.begin(), breaks.end());
  State x = x0;
  double t = t0;
  for (double stop : breaks) {
    if (stop <= t) continue;
    // The control is constant on (t, stop): evaluate it at the interval's midpoint.
    const Control u = ControlAt(segments, 0.5 * (t + stop));
    const int steps = std::max(1, static_cast<int>(std::ceil((stop - t) / max_step)));
    const double h = (stop - t) / steps;
    for (int i = 0; i < steps; ++i) x = Rk4Step(vehicle, x, u, h);
    t = stop;
  }
  return x;
}

std::vector<TorqueSegment> ShiftSegments(const std::vector<TorqueSegment>& segments, double offset) {
  std::vector<TorqueSegment> shifted = segments;
  for (TorqueSegment& s : shifted) {
    s.start_time += offset;
    s.end_time += offset;
  }
  return shifted;
}

}  // namespace retarget::core
