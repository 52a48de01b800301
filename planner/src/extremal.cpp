#include "retarget/planner/extremal.hpp"

#include "dop853.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace retarget::planner {
namespace {

using Vec8 = Eigen::Matrix<double, 8, 1>;
using core::Control;
using core::Model;
using core::State;
using core::Vehicle;

// Masks the costate entries of a locked joint (A: elbow, B: shoulder): its angle's and rate's.
void MaskLocked(const Vehicle& v, Costate* lambda) {
  if (const int rate = core::LockedRateIndex(v.model); rate >= 0) {
    (*lambda)(rate - 1) = 0.0;
    (*lambda)(rate) = 0.0;
  }
}

double SignOf(double value) { return value > 0.0 ? 1.0 : (value < 0.0 ? -1.0 : 0.0); }

// d/dt H_ui from the costate rate already computed: lambda'^T g_i + lambda^T dg_i/dtheta2 x4.
Eigen::Vector2d SwitchingRateFrom(const Vehicle& v, const State& x, const Costate& lambda,
                                  const Costate& lambda_rate, const core::ControlMatrix& G) {
  Eigen::Vector2d rate = G.transpose() * lambda_rate;
  if (v.model == Model::C || v.model == Model::D) {
    rate += core::ControlInputDerivative(v, x).transpose() * lambda * x(3);
  }
  return rate;
}

// The right-hand side of the state-costate system under a fixed control.
struct ExtremalRhs {
  const Vehicle* vehicle;
  const Control* control;
  int* evaluations;
  void operator()(double /*t*/, const Vec8& z, Vec8* dz) const {
    ++*evaluations;
    const State x = z.head<4>();
    const Costate lambda = z.tail<4>();
    dz->head<4>() = core::StateDerivative(*vehicle, x, *control);
    Costate rate = -core::StateJacobianOf(*vehicle, x, *control).transpose() * lambda;
    MaskLocked(*vehicle, &rate);
    dz->tail<4>() = rate;
  }
};

// Brent's method for g(a) * g(b) <= 0 on [a, b]; returns the root to ~machine precision.
template <typename F>
double BrentRoot(const F& g, double a, double b, double ga, double gb) {
  if (ga == 0.0) return a;
  if (gb == 0.0) return b;
  double c = a, gc = ga, d = b - a, e = d;
  for (int iter = 0; iter < 100; ++iter) {
    if ((gb > 0.0) == (gc > 0.0)) {
      c = a;
      gc = ga;
      d = e = b - a;
    }
    if (std::abs(gc) < std::abs(gb)) {
      a = b;
      b = c;
      c = a;
      ga = gb;
      gb = gc;
      gc = ga;
    }
    const double tol = 2.0 * std::numeric_limits<double>::epsilon() * std::abs(b) + 1e-300;
    const double m = 0.5 * (c - b);
    if (std::abs(m) <= tol || gb == 0.0) return b;
    if (std::abs(e) >= tol && std::abs(ga) > std::abs(gb)) {
      double p, q, r;
      const double s = gb / ga;
      if (a == c) {
        p = 2.0 * m * s;
        q = 1.0 - s;
      } else {
        q = ga / gc;
        r = gb / gc;
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) q = -q;
      p = std::abs(p);
      if (2.0 * p < std::min(3.0 * m * q - std::abs(tol * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    } else {
      d = m;
      e = m;
    }
    a = b;
    ga = gb;
    b += std::abs(d) > tol ? d : (m > 0.0 ? tol : -tol);
    gb = g(b);
  }
  return b;
}

// Cubic Hermite interpolant on [0, 1] from values and (scaled) slopes at the ends.
double Hermite(double p0, double p1, double m0, double m1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * m1;
}

constexpr int kScanPoints = 8;  // interior samples per step checked for a missed zero

}  // namespace

core::ControlMatrix DrivenControlInput(const Vehicle& v, const State& x) {
  core::ControlMatrix G = core::ControlMatrix::Zero();
  switch (v.model) {
    case Model::A: {
      const core::MassProperties& m = v.mass;
      G(1, 0) = v.torque_limit_1 / (m.I3 + m.I2 + 2.0 * m.I4 * std::cos(x(2)));
      return G;
    }
    case Model::B:
      G(3, 1) = v.torque_limit_2 / v.mass.I2;
      return G;
    case Model::C:
    case Model::D:
      break;
  }
  return core::ControlInput(v, x);
}

double Hamiltonian(const Vehicle& v, const State& x, const Costate& lambda, const Control& u) {
  return 1.0 + lambda.dot(core::StateDerivative(v, x, u));
}

Costate CostateDerivative(const Vehicle& v, const State& x, const Costate& lambda,
                          const Control& u) {
  Costate rate = -core::StateJacobianOf(v, x, u).transpose() * lambda;
  MaskLocked(v, &rate);
  return rate;
}

Eigen::Vector2d SwitchingFunctions(const Vehicle& v, const State& x, const Costate& lambda) {
  return DrivenControlInput(v, x).transpose() * lambda;
}

Eigen::Vector2d SwitchingFunctionDerivatives(const Vehicle& v, const State& x,
                                             const Costate& lambda, const Control& u) {
  const Costate rate = CostateDerivative(v, x, lambda, u);
  return SwitchingRateFrom(v, x, lambda, rate, DrivenControlInput(v, x));
}

Control BangBangControl(const Vehicle& v, const State& x, const Costate& lambda) {
  const Eigen::Vector2d S = SwitchingFunctions(v, x, lambda);
  Control u = Control::Zero();
  for (int i = 0; i < 2; ++i) {
    if (core::DrivesControl(v.model, i)) u(i) = -SignOf(S(i));
  }
  // Exact zeros: the sign the function takes next decides (its rate under the other control).
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Vector2d rate = SwitchingFunctionDerivatives(v, x, lambda, u);
    for (int i = 0; i < 2; ++i) {
      if (core::DrivesControl(v.model, i) && S(i) == 0.0) u(i) = -SignOf(rate(i));
    }
  }
  return u;
}

Vec8 EvaluatePieces(const std::vector<DensePiece>& pieces, double t, Control* control) {
  if (pieces.empty()) throw std::logic_error("EvaluatePieces: no dense output was kept");
  auto it = std::upper_bound(pieces.begin(), pieces.end(), t,
                             [](double value, const DensePiece& p) { return value < p.t1; });
  if (it == pieces.end()) it = std::prev(pieces.end());
  detail::Dop853Dense<8> dense;
  dense.t0 = it->t0;
  dense.h = it->h;
  dense.y0 = it->y0;
  for (int i = 0; i < 7; ++i) dense.F[i] = it->F[i];
  if (control) *control = it->control;
  return dense(std::clamp(t, it->t0, it->t1));
}

Vec8 ExtremalTrajectory::StateCostateAt(double t, Control* control) const {
  return EvaluatePieces(pieces, t, control);
}

std::vector<SwitchEvent> FindSwitchingZeros(const Vehicle& v, const std::vector<DensePiece>& pieces,
                                            int samples_per_piece) {
  std::vector<SwitchEvent> zeros;
  samples_per_piece = std::max(samples_per_piece, 1);
  for (int i = 0; i < 2; ++i) {
    if (!core::DrivesControl(v.model, i)) continue;
    double t_prev = 0.0, s_prev = 0.0;
    bool have_prev = false;
    for (const DensePiece& piece : pieces) {
      detail::Dop853Dense<8> dense;
      dense.t0 = piece.t0;
      dense.h = piece.h;
      dense.y0 = piece.y0;
      for (int j = 0; j < 7; ++j) dense.F[j] = piece.F[j];
      auto S = [&](double t) {
        const Vec8 z = dense(t);
        return DrivenControlInput(v, z.head<4>()).col(i).dot(z.tail<4>());
      };
      for (int k = have_prev ? 1 : 0; k <= samples_per_piece; ++k) {
        const double t = piece.t0 + (piece.t1 - piece.t0) * k / samples_per_piece;
        const double s = S(t);
        if (have_prev && ((s > 0.0 && s_prev < 0.0) || (s < 0.0 && s_prev > 0.0))) {
          // Both samples lie in this piece unless k == 0 (handled by have_prev above).
          const double a = std::max(t_prev, piece.t0);
          const double root = BrentRoot(S, a, t, S(a), s);
          SwitchEvent ev;
          ev.time = root;
          ev.control = i;
          ev.new_sign = s > 0.0 ? -1.0 : 1.0;
          zeros.push_back(ev);
        }
        if (s != 0.0) {
          t_prev = t;
          s_prev = s;
          have_prev = true;
        }
      }
      // Continue the scan into the next piece from this piece's end value.
      t_prev = piece.t1;
    }
  }
  std::sort(zeros.begin(), zeros.end(),
            [](const SwitchEvent& a, const SwitchEvent& b) { return a.time < b.time; });
  return zeros;
}

ExtremalTrajectory IntegrateExtremal(const Vehicle& v, const State& x0, const Costate& lambda0_in,
                                     double final_time, const ExtremalIntegrationOptions& opt) {
  ExtremalTrajectory out;
  out.final_time = final_time;
  if (!(std::isfinite(final_time) && final_time > 0.0)) {
    out.failure = "final time must be finite and > 0";
    out.failure_kind = FailureKind::kNumerical;
    return out;
  }
  if (!x0.allFinite() || !lambda0_in.allFinite()) {
    out.failure = "initial state or costate not finite";
    out.failure_kind = FailureKind::kNumerical;
    return out;
  }
  Costate lambda0 = lambda0_in;
  MaskLocked(v, &lambda0);

  const double rtol = opt.tolerance, atol = opt.tolerance;
  Control u = Control::Zero();
  int evaluations = 0;
  const ExtremalRhs rhs{&v, &u, &evaluations};

  // Chooses the control at an arc start: the sign of each switching function, or of its
  // rate where the function is (numerically) zero. Returns false at a doubly-zero point.
  int undetermined = -1;  // a control whose switching function and rate both vanish
  auto choose_controls = [&](const Vec8& z, bool first) {
    const State x = z.head<4>();
    const Costate lambda = z.tail<4>();
    const core::ControlMatrix G = DrivenControlInput(v, x);
    const Eigen::Vector2d S = G.transpose() * lambda;
    bool determined = true;
    if (first) {
      for (int i = 0; i < 2; ++i) u(i) = core::DrivesControl(v.model, i) ? -SignOf(S(i)) : 0.0;
      for (int i = 0; i < 2; ++i) {
        if (core::DrivesControl(v.model, i) && u(i) == 0.0) u(i) = 1.0;  // provisional; fixed from the rate below
      }
    }
    for (int pass = 0; pass < 2; ++pass) {
      const Costate rate = CostateDerivative(v, x, lambda, u);
      const Eigen::Vector2d dS = SwitchingRateFrom(v, x, lambda, rate, G);
      for (int i = 0; i < 2; ++i) {
        if (!core::DrivesControl(v.model, i)) continue;
        const double scale = lambda.norm() * G.col(i).norm() + 1e-300;
        if (std::abs(S(i)) > 1e-13 * scale) {
          u(i) = -SignOf(S(i));
        } else if (std::abs(dS(i)) > 1e-13 * scale) {
          u(i) = -SignOf(dS(i));
        } else if (pass == 1) {
          determined = false;
          undetermined = i;
        }
      }
    }
    return determined;
  };

  Vec8 z;
  z << x0, lambda0;
  if (!choose_controls(z, true)) {
    out.failure = "switching function H_u" + std::to_string(undetermined + 1) +
                  " and its rate both vanish at t = 0 (a singular arc, Eq. (21))";
    out.failure_kind = FailureKind::kSingularArc;
    return out;
  }
  out.initial_control = u;

  Vec8 f;
  rhs(0.0, z, &f);
  out.hamiltonian_max_abs = std::abs(1.0 + lambda0.dot(f.head<4>()));

  // Initial step (Hairer's heuristic, order 8).
  double h;
  {
    const Vec8 scale = (atol + rtol * z.cwiseAbs().array()).matrix();
    const double d0 = std::sqrt((z.array() / scale.array()).square().mean());
    const double d1 = std::sqrt((f.array() / scale.array()).square().mean());
    h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h = std::min(h, final_time);
    Vec8 f1;
    rhs(h, z + h * f, &f1);
    const double d2 = std::sqrt((((f1 - f).array() / scale.array()).square().mean())) / h;
    const double h1 = (std::max(d1, d2) <= 1e-15)
                          ? std::max(1e-6, h * 1e-3)
                          : std::pow(0.01 / std::max(d1, d2), 1.0 / 8.0);
    h = std::min({100.0 * h, h1, final_time});
  }

  Vec8 k[16];
  double t = 0.0;
  bool rejected_last = false;
  const double t_eps = 4.0 * std::numeric_limits<double>::epsilon() * final_time;

  // Switching-function values and rates at the current step start.
  auto switching_at = [&](const Vec8& zz, const Vec8& ff, Eigen::Vector2d* S, Eigen::Vector2d* dS) {
    const State x = zz.head<4>();
    const Costate lambda = zz.tail<4>();
    const core::ControlMatrix G = DrivenControlInput(v, x);
    *S = G.transpose() * lambda;
    *dS = SwitchingRateFrom(v, x, lambda, ff.tail<4>(), G);
  };
  Eigen::Vector2d S0, dS0;
  switching_at(z, f, &S0, &dS0);

  while (final_time - t > t_eps) {
    if (out.steps >= opt.max_steps) {
      out.failure = "step budget exceeded (" + std::to_string(opt.max_steps) + " steps)";
      out.failure_kind = FailureKind::kNumerical;
      return out;
    }
    const bool last = (t + h >= final_time - t_eps);
    const double step = last ? final_time - t : h;
    Vec8 z_new, f_new;
    const double err = detail::Dop853Step<8>(rhs, t, z, f, step, rtol, atol, &z_new, &f_new, k);
    if (!(err <= 1.0) || !z_new.allFinite()) {
      const double factor = std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -1.0 / 8.0)) : 0.2;
      h = step * factor;
      rejected_last = true;
      if (h < 1e-13 * std::max(1.0, final_time)) {
        out.failure = "step size underflow at t = " + std::to_string(t);
        out.failure_kind = FailureKind::kNumerical;
        return out;
      }
      continue;
    }

    // Look for a zero of a switching function inside the step: a sign that now demands the
    // opposite control, at the end or at interior points of a cubic Hermite estimate.
    Eigen::Vector2d S1, dS1;
    switching_at(z_new, f_new, &S1, &dS1);
    bool suspect = false;
    for (int i = 0; i < 2 && !suspect; ++i) {
      if (!core::DrivesControl(v.model, i)) continue;
      if (u(i) * S1(i) > 0.0) {
        suspect = true;
        break;
      }
      for (int s = 1; s < kScanPoints; ++s) {
        const double th = static_cast<double>(s) / kScanPoints;
        if (u(i) * Hermite(S0(i), S1(i), step * dS0(i), step * dS1(i), th) > 0.0) {
          suspect = true;
          break;
        }
      }
    }

    detail::Dop853Dense<8> dense;
    bool have_dense = false;
    if (suspect || opt.keep_dense_output) {
      dense = detail::Dop853BuildDense<8>(rhs, t, z, step, z_new, k);
      have_dense = true;
    }

    double event_time = std::numeric_limits<double>::infinity();
    int event_control = -1;
    if (suspect) {
      for (int i = 0; i < 2; ++i) {
        if (!core::DrivesControl(v.model, i)) continue;
        auto g = [&](double tt) {
          const Vec8 zz = dense(tt);
          return u(i) * (DrivenControlInput(v, zz.head<4>()).col(i).dot(zz.tail<4>()));
        };
        double t_good = t, g_good = std::min(u(i) * S0(i), 0.0);
        for (int s = 1; s <= kScanPoints; ++s) {
          const double tt = (s == kScanPoints) ? t + step : t + step * s / kScanPoints;
          const double gv = (s == kScanPoints) ? u(i) * S1(i) : g(tt);
          if (gv > 0.0) {
            const double root = BrentRoot(g, t_good, tt, g_good, gv);
            if (root < event_time) {
              event_time = root;
              event_control = i;
            }
            break;
          }
          t_good = tt;
          g_good = gv;
        }
      }
    }

    if (event_control >= 0) {
      // Restart exactly at the switch.
      const Vec8 z_event = dense(event_time);
      if (opt.keep_dense_output && event_time > t) {
        DensePiece piece;
        piece.t0 = t;
        piece.t1 = event_time;
        piece.h = step;
        piece.control = u;
        piece.y0 = dense.y0;
        for (int j = 0; j < 7; ++j) piece.F[j] = dense.F[j];
        out.pieces.push_back(piece);
      }
      t = event_time;
      z = z_event;
      const Control before = u;
      u(event_control) = -u(event_control);
      // Where a function and its rate both vanish (a tangential zero, the entry of a
      // singular arc) the control keeps its flipped value; the verification reports it.
      (void)choose_controls(z, false);
      for (int i = 0; i < 2; ++i) {
        if (core::DrivesControl(v.model, i) && u(i) != before(i)) {
          SwitchEvent ev;
          ev.time = t;
          ev.control = i;
          ev.new_sign = u(i);
          out.switches.push_back(ev);
        }
      }
      rhs(t, z, &f);
      switching_at(z, f, &S0, &dS0);
      for (auto it = out.switches.rbegin(); it != out.switches.rend() && it->time == t; ++it) {
        it->rate = dS0(it->control);
      }
      if (static_cast<int>(out.switches.size()) > opt.max_switches) {
        out.failure = "more than " + std::to_string(opt.max_switches) +
                      " switches (chattering: a singular arc approximated by bang-bang)";
        out.failure_kind = FailureKind::kSingularArc;
        return out;
      }
      out.hamiltonian_max_abs =
          std::max(out.hamiltonian_max_abs, std::abs(1.0 + z.tail<4>().dot(f.head<4>())));
      ++out.steps;
      rejected_last = false;
      continue;
    }

    // Accept the step.
    if (have_dense && opt.keep_dense_output) {
      DensePiece piece;
      piece.t0 = t;
      piece.t1 = t + step;
      piece.h = step;
      piece.control = u;
      piece.y0 = dense.y0;
      for (int j = 0; j < 7; ++j) piece.F[j] = dense.F[j];
      out.pieces.push_back(piece);
    }
    t = last ? final_time : t + step;
    z = z_new;
    f = f_new;
    S0 = S1;
    dS0 = dS1;
    ++out.steps;
    out.hamiltonian_max_abs =
        std::max(out.hamiltonian_max_abs, std::abs(1.0 + z.tail<4>().dot(f.head<4>())));
    double factor = err == 0.0 ? 10.0 : std::min(10.0, 0.9 * std::pow(err, -1.0 / 8.0));
    if (rejected_last) factor = std::min(1.0, factor);
    rejected_last = false;
    if (!last) h = step * factor;
  }

  out.ok = true;
  out.final_state = z.head<4>();
  out.final_costate = z.tail<4>();
  out.final_control = u;
  out.rhs_evaluations = evaluations;
  return out;
}

}  // namespace retarget::planner

namespace retarget::planner {

ScheduledTrajectory IntegrateScheduled(const Vehicle& v, const State& x0, const Costate& lambda0_in,
                                       const Control& initial_control,
                                       const std::vector<ScheduledSwitch>& switches,
                                       double final_time, double tolerance, int max_steps,
                                       bool keep_dense_output) {
  ScheduledTrajectory out;
  if (!(std::isfinite(final_time) && final_time > 0.0)) {
    out.failure = "final time must be finite and > 0";
    return out;
  }
  for (const ScheduledSwitch& s : switches) {
    if (!(s.time >= 0.0 && s.time <= final_time) || s.control < 0 || s.control > 1) {
      out.failure = "switching time outside [0, t_f]";
      return out;
    }
  }
  // Flips commute, so the switches are applied in time order whatever their listed order;
  // the switching-function values are reported in the listed order.
  std::vector<std::size_t> order(switches.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return switches[a].time < switches[b].time;
  });
  if (!x0.allFinite() || !lambda0_in.allFinite()) {
    out.failure = "initial state or costate not finite";
    return out;
  }
  Costate lambda0 = lambda0_in;
  MaskLocked(v, &lambda0);
  Control u = initial_control;
  int evaluations = 0;
  const ExtremalRhs rhs{&v, &u, &evaluations};
  Vec8 z;
  z << x0, lambda0;
  Vec8 f;
  rhs(0.0, z, &f);
  Vec8 k[16];
  double t = 0.0;
  double h = std::min(final_time, 0.02 * final_time + 1e-3);
  bool rejected_last = false;
  std::size_t next = 0;
  out.switching_at_switch.assign(switches.size(), 0.0);
  const double t_eps = 4.0 * std::numeric_limits<double>::epsilon() * final_time;
  while (true) {
    // Apply every switch due now.
    while (next < switches.size() && switches[order[next]].time <= t + t_eps) {
      const int c = switches[order[next]].control;
      out.switching_at_switch[order[next]] =
          DrivenControlInput(v, z.head<4>()).col(c).dot(z.tail<4>());
      u(c) = -u(c);
      ++next;
      rhs(t, z, &f);
    }
    const double stop = next < switches.size() ? switches[order[next]].time : final_time;
    if (stop - t <= t_eps) {
      if (next >= switches.size()) break;
      t = stop;
      continue;
    }
    if (out.steps >= max_steps) {
      out.failure = "step budget exceeded";
      return out;
    }
    const bool last = (t + h >= stop - t_eps);
    const double step = last ? stop - t : h;
    Vec8 z_new, f_new;
    const double err =
        detail::Dop853Step<8>(rhs, t, z, f, step, tolerance, tolerance, &z_new, &f_new, k);
    if (!(err <= 1.0) || !z_new.allFinite()) {
      h = step * (std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -1.0 / 8.0)) : 0.2);
      rejected_last = true;
      if (h < 1e-13 * std::max(1.0, final_time)) {
        out.failure = "step size underflow";
        return out;
      }
      continue;
    }
    ++out.steps;
    if (keep_dense_output) {
      const detail::Dop853Dense<8> dense = detail::Dop853BuildDense<8>(rhs, t, z, step, z_new, k);
      DensePiece piece;
      piece.t0 = t;
      piece.t1 = last ? stop : t + step;
      piece.h = step;
      piece.control = u;
      piece.y0 = dense.y0;
      for (int j = 0; j < 7; ++j) piece.F[j] = dense.F[j];
      out.pieces.push_back(piece);
    }
    t = last ? stop : t + step;
    z = z_new;
    f = f_new;
    double factor = err == 0.0 ? 10.0 : std::min(10.0, 0.9 * std::pow(err, -1.0 / 8.0));
    if (rejected_last) factor = std::min(1.0, factor);
    rejected_last = false;
    if (!last) {
      h = step * factor;
    } else {
      h = std::max(h, step * factor);
    }
    if (last && next >= switches.size()) break;
  }
  out.ok = true;
  out.final_state = z.head<4>();
  out.final_costate = z.tail<4>();
  out.final_control = u;
  return out;
}

}  // namespace retarget::planner
