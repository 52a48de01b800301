// Identification of a vehicle's inertial parameters in flight, from telemetry and the torques
// applied (issue 13).
//
// The equations of motion are linear in the inertias and torque limits. Written in momentum
// form, Lagrange's equations d/dt(dT/dq') - dT/dq = Q integrate between two telemetry samples
// a, b into equations without any acceleration, so noisy rates are never differentiated:
//
//   p(b) - p(a) - int_a^b dT/dq dt = int_a^b Q dt,     p = M(theta2) q' (the joints' momenta)
//
//   row 1 (shoulder): d(q1'+q2') I2 + d(q1') I3 + d(2 c q1' + c q2') I4 - (1-alpha) U2 T2 = U1 T1
//   row 2 (elbow):    d(q1'+q2') I2 + [d(c q1') + int s (q1'^2 + q1' q2') dt] I4 - U2 T2 = 0
//
// with d(.) the change from a to b, c, s = cos, sin theta2 and Uk = int u_k dt, computed
// exactly from the piecewise-constant torques. Only one integral needs quadrature: the
// trapezoidal rule over the two samples, corrected by that rule's error on the trajectory of
// the best vehicle known (the rows are made again when the estimate moves by 1e-3). Motion fixes the parameters only up to one common
// scale (inertias and torques scale together, time does not change), so the shoulder's torque
// limit T1 is held at the model's value and the rest is estimated relative to it: a weak
// shoulder shows up as every inertia larger and T2 larger by the same factor, which is the same
// vehicle as far as motion (and so the minimum-time plan) is concerned.
//
// Models C and D estimate theta = (I2, I3, I4, T2). Model A (elbow locked) has one inertia
// about the shoulder, J = I3 + I2 + 2 I4 cos theta2, and model B (shoulder locked) one about
// the elbow, I2: each estimates that inertia and scales all four of the model's inertias by
// its ratio to the model's (the only thing its motion can tell).
//
// The estimate is ordinary least squares over every window added (normal equations
// accumulated), with the parameters' standard deviations from the residual variance of the
// windows kept: sigma^2 (A^T A)^-1. No estimate before five equations per unknown.
#pragma once

#include "retarget/core/dynamics.hpp"
#include "retarget/core/propagate.hpp"

#include <Eigen/Core>

#include <array>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace retarget::core {

/// What the identifier knows about the vehicle it watches.
struct VehicleEstimate {
  Vehicle vehicle;  ///< the model's vehicle with the identified parameters put in
  /// Estimated relative standard deviation of each parameter estimated (C, D: I2, I3, I4, T2;
  /// A: J; B: I2), and their largest.
  std::vector<double> relative_std;
  double max_relative_std = 0.0;
  /// Largest relative difference of an estimated parameter from the model's.
  double max_relative_change = 0.0;
  int windows = 0;  ///< sample-to-sample windows used
  /// One line: the parameters, their relative standard deviation and the windows.
  std::string Describe() const;
};

/// Largest relative difference between two vehicles in what motion shows: I2, I3, I4 and T2,
/// each divided by the shoulder's torque limit T1.
double RelativeDifference(const Vehicle& a, const Vehicle& b);

class InertiaIdentifier {
 public:
  /// `model`: the vehicle the plan was made for (its model, T1 and the starting guess).
  /// `window_span`: 0 fits each sample-to-sample window; > 0 fits, at each sample, the window
  /// back to the sample that makes it at least this long (time unit) instead: against noisy
  /// rates a longer window has the same noise and more signal (at 1e-4 rad/time of rate noise
  /// and 100 samples per time unit, 0.1 makes each equation 10x cleaner).
  explicit InertiaIdentifier(const Vehicle& model, double window_span = 0.0);

  /// A telemetry sample at time t (same clock as the segments). The window from the previous
  /// sample to this one is used; `applied` must hold the torques the vehicle actually had over
  /// that window (zero outside every segment). The first sample after construction or
  /// Restart() only opens a window.
  void Add(double t, const State& x, const std::vector<TorqueSegment>& applied);
  /// Forgets the previous sample (the torques since it are not known): the next sample only
  /// opens a window. What was learnt stays.
  void Restart() { previous_.reset(); }

  /// The estimate, once the parameters are determined (enough windows, a well-conditioned
  /// system and a valid vehicle); nullopt before.
  std::optional<VehicleEstimate> Estimate() const;

  /// A driven joint whose torque does not act (stuck, or far weaker than its limit): 1 or 2,
  /// once that joint has been commanded at least kMinTestImpulse time units of full torque and
  /// the motion shows under kMinResponse of the torque per inertia the model expects (the
  /// null vector of the equations homogeneous in every inertia and both torque limits; a weak
  /// actuator or inertias 10 % off read 0.8-1.2). nullopt while every driven joint responds,
  /// or before the motion has fixed every ratio.
  std::optional<int> UnresponsiveJoint() const;
  /// The response (gain) of joint 1 or 2 so far, nullopt before enough torque on it.
  std::optional<double> JointResponse(int joint) const;
  static constexpr double kMinTestImpulse = 0.05;
  static constexpr double kMinResponse = 0.25;

  const Vehicle& model() const { return model_; }
  int windows() const { return windows_; }

  /// Exact integral of each control over [a, b] under `segments`.
  static Control IntegratedControl(const std::vector<TorqueSegment>& segments, double a, double b);

 private:
  struct Sample {
    double t;
    State x;
  };
  struct Row {
    Eigen::Vector4d a = Eigen::Vector4d::Zero();
    double b = 0.0;
  };
  // Two samples, the torques between them and the equations they made.
  struct Window {
    double ta, tb;
    State xa, xb;
    std::vector<TorqueSegment> applied;  // clipped to [ta, tb]
    std::array<Row, 2> rows{};
    int row_count = 0;
    std::array<Row, 2> fitted{};  // the equations fitted for this window (summed over the span)
    int fitted_count = 0;
  };
  // Windows kept to make the rows again with a better vehicle (older ones stay in the normal
  // equations until the next remake, then drop out): 512 covers 5 time units at 100 samples
  // per time unit.
  static constexpr std::size_t kMaxStoredWindows = 512;
  // Remake the rows when the estimate moved this far from the vehicle they were made with.
  static constexpr double kRebuildChange = 1e-3;
  int Parameters() const;
  void AddRow(Window& w, const Eigen::Vector4d& a, double b);
  void AddRows(Window& w);
  // Fits stored_[i]: its equations, or their sum over window_span_ back.
  void Fit(std::size_t i);
  void NoteImpulse(const Window& w);

  Vehicle model_;
  Vehicle flown_;  // the vehicle whose trajectory corrects the quadrature: the latest estimate
  double window_span_ = 0.0;
  std::optional<Sample> previous_;
  std::deque<Window> stored_;
  Eigen::Matrix4d normal_ = Eigen::Matrix4d::Zero();  // A^T A (top-left Parameters() block used)
  Eigen::Vector4d rhs_ = Eigen::Vector4d::Zero();     // A^T b
  int rows_ = 0;
  int windows_ = 0;
  // The equations homogeneous in (parameters, scale torque), sum of r r^T: their null
  // vector gives every torque limit relative to the inertias without holding one fixed, so a
  // joint that delivers nothing reads as a torque limit near zero. And the impulse commanded
  // on each joint so far (time units of full torque).
  Eigen::Matrix<double, 5, 5> homogeneous_ = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Vector2d impulse_ = Eigen::Vector2d::Zero();
};

}  // namespace retarget::core
