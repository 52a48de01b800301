// Warm starts from the cache (warm_start_cache.hpp).
#include "warm_start_cache.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>

namespace retarget::planner::detail {

using core::Model;

bool TailGuess(const CacheEntry& planned, const core::State& x0, double t_near, const Frame& frame,
               const PlannerOptions& o, Extremal* guess) {
  const double tf = planned.extremal.final_time;
  const ScheduledTrajectory traj =
      IntegrateScheduled(planned.vehicle, planned.x0_original, planned.lambda0_original,
                         planned.u0_original, planned.switches_original, tf,
                         o.search_integration_tolerance, 20000, true);
  if (!traj.ok) return false;
  // Golden-section refinement of the closest time around the coarse sample.
  const double h = tf / static_cast<double>(planned.path.size() - 1);
  double a = std::max(0.0, t_near - h), b = std::min(tf, t_near + h);
  auto distance = [&](double t) { return (EvaluatePieces(traj.pieces, t).head<4>() - x0).norm(); };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int i = 0; i < 40; ++i) {
    if (distance(c) < distance(d)) {
      b = d;
    } else {
      a = c;
    }
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  const double t_star = 0.5 * (a + b);
  if (!(t_star > 0.0 && t_star < tf)) return false;
  core::Control u;
  const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(traj.pieces, t_star, &u);
  guess->initial_costate = frame.sign * z.tail<4>();
  guess->final_time = tf - t_star;
  guess->structure.initial_control = frame.sign * u;
  guess->structure.switch_controls.clear();
  guess->switch_times.clear();
  const double eps = 1e-9 * tf;
  for (const ScheduledSwitch& s : planned.switches_original) {
    if (s.time > t_star + eps) {
      guess->structure.switch_controls.push_back(s.control);
      guess->switch_times.push_back(s.time - t_star);
    }
  }
  return guess->final_time > 0.0;
}

WarmResult WarmCandidates(const PlanningProblem& problem, const Frame& frame, const PlannerOptions& o,
                          const SearchSettings& settings, WarmStartCache* cache, WorkCounters* counters,
                          const Deadline& deadline, Failure* failures) {
  WarmResult out;
  const ShootingProblem& P = frame.canonical;
  std::vector<Verified>& candidates = out.candidates;
  CacheEntry planned;
  double t_near = 0.0;
  if (cache->FindOnPath(problem.vehicle, problem.target, problem.initial_state, o.warm_start_max_angle_rad,
                        o.warm_start_max_vehicle_difference, &planned, &t_near)) {
    out.remaining_on_cached_plan = planned.extremal.final_time - t_near;
    Extremal guess;
    if (TailGuess(planned, problem.initial_state, t_near, frame, o, &guess)) {
      // The tail itself, and (off the path, where the tail's structure lacks the freedom to
      // end at rest on target) the tail with a short extra first arc.
      Guess tail;
      tail.lambda0 = guess.initial_costate;
      tail.final_time = guess.final_time;
      tail.structure = guess.structure;
      tail.switch_times = guess.switch_times;
      Extremal warm;
      Failure why;
      if (SolveWarm(P, guess, settings, counters, deadline, &warm, &why)) {
        Verified v = Verify(P, warm, o);
        if (v.status == PlanStatus::kOptimal) candidates.push_back(std::move(v));
      } else {
        failures->Add("warm start along a cached plan: ", why);
      }
      if (candidates.empty()) {
        // Off the path the costates jump (the tail's structure lacks the freedom to end at
        // rest on target): the variants with a short extra first arc, each solved states
        // first, costates second.
        const std::vector<Guess> variants = StructureVariants(tail, P.vehicle.model);
        for (std::size_t k = 1; k < variants.size() && !deadline.Expired(); ++k) {
          Extremal e;
          Failure reason;
          if (SolveStatesThenCostates(P, variants[k], settings, counters, deadline, &e, &reason) &&
              Polish(P, settings, counters, deadline, &e, &reason)) {
            Verified v = Verify(P, e, o);
            if (v.status == PlanStatus::kOptimal) candidates.push_back(std::move(v));
          } else {
            failures->Add("variant " + std::to_string(k) + ": ", reason);
          }
        }
      }
      out.warm_started = !candidates.empty();
    }
  }
  if (std::getenv("RETARGET_PLANNER_DEBUG") && !failures->text.empty()) {
    std::fprintf(stderr, "[planner] %s\n", failures->text.c_str());
  }
  CacheEntry neighbour;
  if (candidates.empty() && cache->FindNeighbour(frame, o.warm_start_max_angle_rad, &neighbour)) {
    const Eigen::VectorXd scaled = ScaleExtremal(P.vehicle.model, neighbour.extremal, neighbour.turn);
    Extremal guess = UnscaleExtremal(P.vehicle.model, scaled, neighbour.extremal.structure, frame.turn);
    guess.jacobian = neighbour.extremal.jacobian;
    Extremal warm;
    Failure why;
    if (SolveWarm(P, guess, settings, counters, deadline, &warm, &why)) {
      Verified v = Verify(P, warm, o);
      if (v.status == PlanStatus::kOptimal) {
        candidates.push_back(std::move(v));
        out.warm_started = true;
      }
    }
  }
  return out;
}

CacheEntry CacheEntryOf(const PlanningProblem& problem, const Frame& frame, const Extremal& solved) {
  const ShootingProblem& P = frame.canonical;
  CacheEntry entry;
  entry.vehicle = P.vehicle;
  entry.initial_state = P.initial_state;
  entry.inverse_distance = P.target.InverseDistance();
  entry.turn = frame.turn;
  entry.extremal = solved;
  entry.target_angle = core::WrapAngle(problem.target.angle_rad);
  entry.target_distance = problem.target.distance;
  entry.x0_original = problem.initial_state;
  entry.lambda0_original = frame.sign * solved.initial_costate;
  entry.u0_original = frame.sign * solved.structure.initial_control;
  for (std::size_t k = 0; k < solved.switch_times.size(); ++k) {
    entry.switches_original.push_back({solved.switch_times[k], solved.structure.switch_controls[k]});
  }
  constexpr int kPathSamples = 65;
  for (int k = 0; k < kPathSamples; ++k) {
    const double t = solved.final_time * k / (kPathSamples - 1);
    entry.path.push_back(frame.StateOut(EvaluatePieces(solved.trajectory.pieces, t).head<4>()));
  }
  return entry;
}

}  // namespace retarget::planner::detail
