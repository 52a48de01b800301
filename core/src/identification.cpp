#include "retarget/core/identification.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

namespace retarget::core {

InertiaIdentifier::InertiaIdentifier(const Vehicle& model, double window_span)
    : model_(model), flown_(model), window_span_(window_span) {}

int InertiaIdentifier::Parameters() const {
  return IsOneAxis(model_.model) ? 1 : 4;
}

Control InertiaIdentifier::IntegratedControl(const std::vector<TorqueSegment>& segments, double a, double b) {
  Control total = Control::Zero();
  for (const TorqueSegment& s : segments) {
    const double lo = std::max(a, s.start_time);
    const double hi = std::min(b, s.end_time);
    if (hi > lo) total += (hi - lo) * Control(s.u1, s.u2);
  }
  return total;
}

void InertiaIdentifier::AddRow(Window& w, const Eigen::Vector4d& a, double b) { w.rows[w.row_count++] = Row{a, b}; }

void InertiaIdentifier::Fit(std::size_t i) {
  Window& w = stored_[i];
  w.fitted = w.rows;
  w.fitted_count = w.row_count;
  if (window_span_ > 0.0) {
    // The equations of consecutive windows add up to those of the window they span (the
    // momentum differences telescope, the integrals add): the sum over window_span_ has the
    // noise of one difference and the signal of all.
    double span = w.tb - w.ta;
    for (std::size_t j = i; span < window_span_ && j > 0 && stored_[j - 1].tb == stored_[j].ta; --j) {
      const Window& before = stored_[j - 1];
      for (int k = 0; k < w.fitted_count; ++k) {
        w.fitted[k].a += before.rows[k].a;
        w.fitted[k].b += before.rows[k].b;
      }
      span += before.tb - before.ta;
    }
    if (span < window_span_) w.fitted_count = 0;  // not yet that much known torque
  }
  const int p = Parameters();
  const double scale = model_.model == Model::B ? model_.torque_limit_2 : model_.torque_limit_1;
  for (int k = 0; k < w.fitted_count; ++k) {
    const Row& row = w.fitted[k];
    normal_ += row.a * row.a.transpose();
    rhs_ += row.a * row.b;
    // The same equation homogeneous in (parameters, scale torque): a . theta - (b / T) T = 0.
    Eigen::Matrix<double, 5, 1> r = Eigen::Matrix<double, 5, 1>::Zero();
    r.head(p) = row.a.head(p);
    r(p) = -row.b / scale;
    homogeneous_ += r * r.transpose();
    rows_ += 1;
  }
}

void InertiaIdentifier::Add(double t, const State& x, const std::vector<TorqueSegment>& applied) {
  if (!x.allFinite() || !std::isfinite(t)) {
    previous_.reset();
    return;
  }
  if (!previous_ || t <= previous_->t) {
    previous_ = Sample{t, x};
    return;
  }
  Window w{previous_->t, t, previous_->x, x, {}};
  for (const TorqueSegment& g : applied) {  // the torques of the window only
    if (g.end_time > w.ta && g.start_time < w.tb) {
      w.applied.push_back({std::max(g.start_time, w.ta), std::min(g.end_time, w.tb), g.u1, g.u2});
    }
  }
  AddRows(w);
  NoteImpulse(w);
  windows_ += 1;
  previous_ = Sample{t, x};
  stored_.push_back(std::move(w));
  if (stored_.size() > kMaxStoredWindows) stored_.pop_front();
  Fit(stored_.size() - 1);
  // The quadrature correction flies the best vehicle known: when the estimate has moved away
  // from the one the rows were made with, make them again with it (a model 10 % wrong leaves
  // a bias of ~1e-2 of the rule's error; an estimate within 1e-3, ~1e-5 of it).
  if (const auto est = Estimate(); est && RelativeDifference(est->vehicle, flown_) > kRebuildChange) {
    flown_ = est->vehicle;
    normal_.setZero();
    rhs_.setZero();
    homogeneous_.setZero();
    rows_ = 0;
    for (Window& old : stored_) AddRows(old);
    for (std::size_t i = 0; i < stored_.size(); ++i) Fit(i);
  }
}

void InertiaIdentifier::AddRows(Window& w) {
  w.row_count = 0;
  const State& xa = w.xa;
  const State& x = w.xb;
  const double ta = w.ta, t = w.tb;
  const Control U = IntegratedControl(w.applied, ta, t);
  const double T1 = model_.torque_limit_1;
  const double T2 = model_.torque_limit_2;
  switch (model_.model) {
    case Model::A: {
      // J q1'' = T1 u1, J = I3 + I2 + 2 I4 cos theta2 (theta2 locked).
      AddRow(w, Eigen::Vector4d(x(1) - xa(1), 0, 0, 0), T1 * U(0));
      break;
    }
    case Model::B: {
      // I2 q2'' = T2 u2 (link 1 held, so q1' = 0).
      AddRow(w, Eigen::Vector4d(x(3) - xa(3), 0, 0, 0), T2 * U(1));
      break;
    }
    case Model::C:
    case Model::D: {
      const double alpha = model_.Alpha();
      const double ca = std::cos(xa(2)), cb = std::cos(x(2));
      const double d_sum = (x(1) + x(3)) - (xa(1) + xa(3));
      const double d_q1 = x(1) - xa(1);
      const double d_row1_i4 = (2 * cb * x(1) + cb * x(3)) - (2 * ca * xa(1) + ca * xa(3));
      // int s (q1'^2 + q1' q2') dt: the trapezoidal rule on the two samples, corrected by the
      // rule's error on the trajectory of the best vehicle known over the window (composite
      // Simpson on it): that trajectory's integrand curves nearly as the true one does, so
      // the correction cancels most of the rule's h^2 error.
      auto f = [](const State& s) { return std::sin(s(2)) * (s(1) * s(1) + s(1) * s(3)); };
      const double h = t - ta;
      const double trapezoid = 0.5 * h * (f(xa) + f(x));
      // Simpson's rule on each stretch of constant torque (the integrand has a kink at each
      // switch, where Simpson's rule across it would be first order).
      std::vector<double> breaks{ta};
      for (const TorqueSegment& g : w.applied) {
        for (double b : {g.start_time, g.end_time}) {
          if (b > breaks.back() && b < t) breaks.push_back(b);
        }
      }
      breaks.push_back(t);
      double simpson = 0.0;
      State xm = xa;
      for (std::size_t k = 1; k < breaks.size(); ++k) {
        const double a = breaks[k - 1], b = breaks[k], mid = 0.5 * (a + b);
        const State x_mid = Propagate(flown_, xm, a, mid, w.applied, 0.5 * (b - a));
        const State x_end = Propagate(flown_, x_mid, mid, b, w.applied, 0.5 * (b - a));
        simpson += (b - a) / 6.0 * (f(xm) + 4.0 * f(x_mid) + f(x_end));
        xm = x_end;
      }
      const double flown_trapezoid = 0.5 * h * (f(xa) + f(xm));
      const double integral = trapezoid + (simpson - flown_trapezoid);
      const double d_row2_i4 = (cb * x(1) - ca * xa(1)) + integral;
      // Unknowns (I2, I3, I4, T2); T1 is the scale.
      AddRow(w, Eigen::Vector4d(d_sum, d_q1, d_row1_i4, -(1.0 - alpha) * U(1)), T1 * U(0));
      AddRow(w, Eigen::Vector4d(d_sum, 0.0, d_row2_i4, -U(1)), 0.0);
      break;
    }
  }
}

void InertiaIdentifier::NoteImpulse(const Window& w) {
  const Control U = IntegratedControl(w.applied, w.ta, w.tb);
  if (DrivesControl(model_.model, 0)) impulse_(0) += std::abs(U(0));
  if (DrivesControl(model_.model, 1)) impulse_(1) += std::abs(U(1));
}

std::optional<double> InertiaIdentifier::JointResponse(int joint) const {
  if (joint != 1 && joint != 2) return std::nullopt;
  if (joint == LockedJoint(model_.model)) return std::nullopt;
  if (impulse_(joint - 1) < kMinTestImpulse) return std::nullopt;
  const int n = Parameters() + 1;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(homogeneous_.topLeftCorner(n, n));
  const Eigen::VectorXd lambda = eig.eigenvalues();  // ascending
  // One clear null direction: the motion has fixed every ratio (else the smallest eigenvector
  // is any mix of several and says nothing).
  // (On the first arc of a manoeuvre from rest, several directions are nearly null: the
  // second-smallest eigenvalue is then under 1e-6 of the largest.)
  if (!(lambda(1) > 1e-6 * lambda(n - 1)) || lambda(0) > 1e-3 * lambda(1)) return std::nullopt;
  const Eigen::VectorXd v = eig.eigenvectors().col(0);
  const MassProperties& m = model_.mass;
  double inertia = 0.0, model_inertia = 0.0, torque = 0.0, model_torque = 0.0;
  if (n == 2) {  // (J or I2, its joint's torque limit)
    inertia = v(0);
    torque = v(1);
    model_inertia = model_.model == Model::A ? m.I3 + m.I2 + 2 * m.I4 * std::cos(previous_ ? previous_->x(2) : 0.0) : m.I2;
    model_torque = model_.model == Model::A ? model_.torque_limit_1 : model_.torque_limit_2;
  } else {  // (I2, I3, I4, T2, T1): each torque against I3
    inertia = v(1);
    model_inertia = m.I3;
    torque = joint == 1 ? v(4) : v(3);
    model_torque = joint == 1 ? model_.torque_limit_1 : model_.torque_limit_2;
  }
  if (!(std::abs(inertia) > 0.0)) return std::nullopt;
  return (torque / inertia) / (model_torque / model_inertia);
}

std::optional<int> InertiaIdentifier::UnresponsiveJoint() const {
  for (int joint : {1, 2}) {
    const std::optional<double> g = JointResponse(joint);
    if (g && *g < kMinResponse) return joint;
  }
  return std::nullopt;
}

std::optional<VehicleEstimate> InertiaIdentifier::Estimate() const {
  const int p = Parameters();
  // Five equations per unknown at least, so the residual says something about the error.
  if (rows_ < 5 * p) return std::nullopt;
  const Eigen::MatrixXd n = normal_.topLeftCorner(p, p);
  const Eigen::VectorXd r = rhs_.head(p);
  // Refuse a rank-deficient system (a motion that has not excited every parameter yet): the
  // smallest eigenvalue relative to the largest.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(n);
  const double largest = eig.eigenvalues().maxCoeff();
  if (!(largest > 0.0) || eig.eigenvalues().minCoeff() < 1e-12 * largest) return std::nullopt;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(n);
  const Eigen::VectorXd theta = ldlt.solve(r);
  if (!theta.allFinite()) return std::nullopt;
  // Residual variance from the rows themselves (the expanded form b^T b - 2 theta^T r +
  // theta^T N theta cancels catastrophically when the fit is good: it read 0 on 5 windows).
  double rss = 0.0;
  int counted = 0;
  for (const Window& w : stored_) {
    for (int k = 0; k < w.fitted_count; ++k) {
      const double e = w.fitted[k].a.head(p).dot(theta) - w.fitted[k].b;
      rss += e * e;
      ++counted;
    }
  }
  const double sigma2 = rss / std::max(1, counted - p);
  const Eigen::MatrixXd covariance = sigma2 * ldlt.solve(Eigen::MatrixXd::Identity(p, p));

  VehicleEstimate est;
  est.vehicle = model_;
  est.windows = windows_;
  Eigen::VectorXd nominal(p);
  MassProperties& m = est.vehicle.mass;
  if (p == 1) {
    const double scale_of = model_.model == Model::A
                                ? model_.mass.I3 + model_.mass.I2 + 2 * model_.mass.I4 * std::cos(previous_ ? previous_->x(2) : 0.0)
                                : model_.mass.I2;
    nominal(0) = scale_of;
    if (!(theta(0) > 0.0)) return std::nullopt;
    const double k = theta(0) / scale_of;
    m.I1 *= k;
    m.I2 *= k;
    m.I3 *= k;
    m.I4 *= k;
  } else {
    nominal << model_.mass.I2, model_.mass.I3, model_.mass.I4, model_.torque_limit_2;
    m.I2 = theta(0);
    m.I3 = theta(1);
    m.I4 = theta(2);
    est.vehicle.torque_limit_2 = theta(3);
    // I1 does not enter the motion (only I3 = I1 + m2 L1^2 does): keep its share of I3.
    m.I1 = model_.mass.I1 * theta(1) / model_.mass.I3;
  }
  try {
    est.vehicle.Validate();
  } catch (const std::exception&) {
    return std::nullopt;
  }
  for (int i = 0; i < p; ++i) {
    const double rel = std::sqrt(std::max(0.0, covariance(i, i))) / std::abs(theta(i));
    est.relative_std.push_back(rel);
    est.max_relative_std = std::max(est.max_relative_std, rel);
    est.max_relative_change = std::max(est.max_relative_change, std::abs(theta(i) - nominal(i)) / std::abs(nominal(i)));
  }
  return est;
}

double RelativeDifference(const Vehicle& a, const Vehicle& b) {
  const double pa[] = {a.mass.I2, a.mass.I3, a.mass.I4, a.torque_limit_2};
  const double pb[] = {b.mass.I2, b.mass.I3, b.mass.I4, b.torque_limit_2};
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double ra = pa[i] / a.torque_limit_1, rb = pb[i] / b.torque_limit_1;
    worst = std::max(worst, std::abs(ra - rb) / std::abs(rb));
  }
  return worst;
}

std::string VehicleEstimate::Describe() const {
  char text[320];
  std::snprintf(text, sizeof text,
                "I1 %.6g, I2 %.6g, I3 %.6g, I4 %.6g, T1 %.6g, T2 %.6g (relative std <= %.2g, %d windows)",
                vehicle.mass.I1, vehicle.mass.I2, vehicle.mass.I3, vehicle.mass.I4, vehicle.torque_limit_1,
                vehicle.torque_limit_2, max_relative_std, windows);
  return text;
}

}  // namespace retarget::core
