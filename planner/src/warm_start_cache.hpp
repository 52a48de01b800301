// The warm-start cache of a Planner: solved problems, kept to start neighbouring solves and
// re-plans along a plan (pipeline.hpp).
#pragma once

#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <list>
#include <mutex>

namespace retarget::planner::detail {

// A solved problem kept for warm starts (canonical frame).
struct CacheEntry {
  core::Vehicle vehicle;
  core::State initial_state;  // canonical frame
  double inverse_distance;
  double turn;
  Extremal extremal;          // canonical frame
  std::uint64_t last_used;
  // The same plan in the original frame, for re-planning from a state along it.
  double target_angle = 0.0;  // wrapped Psi
  double target_distance = 0.0;
  core::State x0_original = core::State::Zero();
  Costate lambda0_original = Costate::Zero();
  core::Control u0_original = core::Control::Zero();
  std::vector<ScheduledSwitch> switches_original;
  std::vector<core::State> path;  // x at uniform times k t_f / (path.size() - 1)
};

inline bool SameVehicle(const core::Vehicle& a, const core::Vehicle& b) {
  return a.model == b.model && a.mass.I1 == b.mass.I1 && a.mass.I2 == b.mass.I2 &&
         a.mass.I3 == b.mass.I3 && a.mass.I4 == b.mass.I4 &&
         a.torque_limit_1 == b.torque_limit_1 && a.torque_limit_2 == b.torque_limit_2;
}

// Same model, and every inertia and torque limit within `fraction` of the other's (relative
// to the larger magnitude; I4 may be 0).
inline bool NearVehicle(const core::Vehicle& a, const core::Vehicle& b, double fraction) {
  auto near = [fraction](double x, double y) {
    return std::abs(x - y) <= fraction * std::max(std::abs(x), std::abs(y));
  };
  return a.model == b.model && near(a.mass.I1, b.mass.I1) && near(a.mass.I2, b.mass.I2) &&
         near(a.mass.I3, b.mass.I3) && near(a.mass.I4, b.mass.I4) && near(a.torque_limit_1, b.torque_limit_1) &&
         near(a.torque_limit_2, b.torque_limit_2);
}

// Solved problems for warm starts, guarded by a mutex (Solve runs unlocked).
class WarmStartCache {
 public:
  explicit WarmStartCache(std::size_t capacity) : capacity_(capacity) {}

  // The nearest entry of the same vehicle within max_distance (turn difference + 1/R
  // difference + initial-state difference, canonical frame).
  bool FindNeighbour(const Frame& f, double max_distance, CacheEntry* found) {
    std::lock_guard<std::mutex> lock(mutex_);
    double best = std::numeric_limits<double>::infinity();
    auto best_it = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (!SameVehicle(it->vehicle, f.canonical.vehicle)) continue;
      const double d = std::abs(it->turn - f.turn) +
                       std::abs(it->inverse_distance - f.canonical.target.InverseDistance()) +
                       (it->initial_state - f.canonical.initial_state).norm();
      if (d < best) {
        best = d;
        best_it = it;
      }
    }
    if (best_it == entries_.end() || !(best <= max_distance)) return false;
    best_it->last_used = ++clock_;
    *found = *best_it;
    return true;
  }

  // The plan for the same vehicle and target whose trajectory passes closest to x0 (within
  // max_distance in the state norm), and the time of that closest sample. Without one, the
  // same for a vehicle near this one (NearVehicle within vehicle_fraction; > 0 only).
  bool FindOnPath(const core::Vehicle& vehicle, const core::Target& target, const core::State& x0,
                  double max_distance, double vehicle_fraction, CacheEntry* found, double* time) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (FindOnPathLocked(vehicle, target, x0, max_distance, 0.0, found, time)) return true;
    return vehicle_fraction > 0.0 &&
           FindOnPathLocked(vehicle, target, x0, max_distance, vehicle_fraction, found, time);
  }

  void Insert(CacheEntry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    entry.last_used = ++clock_;
    entry.extremal.trajectory.pieces.clear();  // keep entries small
    // Replace an entry for the same problem.
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (SameVehicle(it->vehicle, entry.vehicle) && it->turn == entry.turn &&
          it->inverse_distance == entry.inverse_distance &&
          it->initial_state == entry.initial_state) {
        *it = std::move(entry);
        return;
      }
    }
    entries_.push_back(std::move(entry));
    while (entries_.size() > capacity_) {
      auto oldest = std::min_element(entries_.begin(), entries_.end(),
                                     [](const CacheEntry& a, const CacheEntry& b) {
                                       return a.last_used < b.last_used;
                                     });
      entries_.erase(oldest);
    }
  }

  std::size_t Size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_.size();
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
  }

 private:
  // FindOnPath with the mutex held: the same vehicle (vehicle_fraction 0) or a near one.
  bool FindOnPathLocked(const core::Vehicle& vehicle, const core::Target& target, const core::State& x0,
                        double max_distance, double vehicle_fraction, CacheEntry* found, double* time) {
    const double psi = core::WrapAngle(target.angle_rad);
    double best = std::numeric_limits<double>::infinity();
    auto best_it = entries_.end();
    double best_time = 0.0;
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      const bool vehicle_matches =
          vehicle_fraction > 0.0 ? NearVehicle(it->vehicle, vehicle, vehicle_fraction) : SameVehicle(it->vehicle, vehicle);
      if (!vehicle_matches || it->path.size() < 2 ||
          std::abs(core::WrapAngle(it->target_angle - psi)) > 1e-12 ||
          !(it->target_distance == target.distance)) {
        continue;
      }
      const double dt = it->extremal.final_time / static_cast<double>(it->path.size() - 1);
      // Distance to the polyline through the samples (projection onto each chord).
      for (std::size_t k = 0; k + 1 < it->path.size(); ++k) {
        const core::State a = it->path[k], chord = it->path[k + 1] - a;
        const double len2 = chord.squaredNorm();
        const double u = len2 > 0.0 ? std::clamp((x0 - a).dot(chord) / len2, 0.0, 1.0) : 0.0;
        const double d = (a + u * chord - x0).norm();
        const double t = (k + u) * dt;
        // Interior only: at t = 0 it is the same problem (handled by FindNeighbour).
        if (d < best && t > 1e-9 * it->extremal.final_time &&
            t < it->extremal.final_time * (1.0 - 1e-9)) {
          best = d;
          best_it = it;
          best_time = t;
        }
      }
    }
    if (std::getenv("RETARGET_PLANNER_DEBUG")) {
      std::fprintf(stderr, "[planner] on-path lookup: %zu entries, nearest state distance %g at t %g\n",
                   entries_.size(), best, best_time);
    }
    if (best_it == entries_.end() || !(best <= max_distance)) return false;
    best_it->last_used = ++clock_;
    *found = *best_it;
    *time = best_time;
    return true;
  }

  mutable std::mutex mutex_;
  std::list<CacheEntry> entries_;
  std::uint64_t clock_ = 0;
  std::size_t capacity_;
};

/// The tail of a cached plan from the time its trajectory passes closest to x0: costates and
/// remaining switches there, expressed in the new problem's canonical frame.
bool TailGuess(const CacheEntry& planned, const core::State& x0, double t_near, const Frame& frame,
               const PlannerOptions& o, Extremal* guess);

/// The warm stage of a pointing solve (models C and D): along a cached plan that passes the
/// initial state (re-planning: by the principle of optimality its tail is optimal, so the
/// costates there are the guess; off the path, the tail with a short extra first arc), else
/// from the nearest cached neighbour. Only optimal candidates are kept.
struct WarmResult {
  std::vector<Verified> candidates;
  bool warm_started = false;  ///< a candidate came from the cache
  /// Time left on the cached plan the initial state lies on (infinity: none).
  double remaining_on_cached_plan = std::numeric_limits<double>::infinity();
};
WarmResult WarmCandidates(const PlanningProblem& problem, const Frame& frame, const PlannerOptions& o,
                          const SearchSettings& settings, WarmStartCache* cache, WorkCounters* counters,
                          const Deadline& deadline, Failure* failures);

/// The cache entry of a solved problem: the extremal in the canonical frame and, for
/// re-planning along it, the plan in the original frame with 65 samples of its path.
CacheEntry CacheEntryOf(const PlanningProblem& problem, const Frame& frame, const Extremal& solved);

}  // namespace retarget::planner::detail
