#include "momentum_bound.hpp"

#include <cmath>
#include <exception>

namespace retarget::planner::detail {

double MomentumLowerBound(const core::Vehicle& v, const core::State& x) {
  return std::abs(core::ShoulderAngularMomentum(v.mass, x)) / (v.torque_limit_1 + (1.0 - v.Alpha()) * v.torque_limit_2);
}

bool SearchPointingAtMomentumBound(const core::Vehicle& vehicle, const core::State& x0, const core::Target& target,
                                   double integration_tolerance, double max_solve_time_ms,
                                   BangBangSchedule* schedule, int* integrations, std::string* why) {
  if (vehicle.model != core::Model::C) {
    *why = "momentum bound: model C only";
    return false;
  }
  const double p1 = core::ShoulderAngularMomentum(vehicle.mass, x0);
  if (p1 == 0.0) {
    *why = "momentum bound: no shoulder momentum";
    return false;
  }
  StructureSearchOptions search;
  for (int sign2 : {-1, +1}) {
    for (int n2 = 1; n2 <= 3; ++n2) {
      BangBangStructure b;
      b.u1 = {p1 > 0.0 ? -1 : +1, 0};
      b.u2 = {sign2, n2};
      search.structures.push_back(b);
    }
  }
  search.starts_per_structure = 3;
  search.max_refinements = 0;  // u2 is singular here: its signs are not a criterion
  search.solver.integration_tolerance = integration_tolerance;
  search.max_solve_time_ms = max_solve_time_ms;
  StructureSearchSummary found;
  try {
    found = SearchSwitchingStructures(vehicle, x0, target, search);
  } catch (const std::exception& e) {
    *why = std::string("momentum bound: structure search failed: ") + e.what();
    return false;
  }
  if (integrations) *integrations += found.integrations;
  const double bound = MomentumLowerBound(vehicle, x0);
  if (!found.found) {
    *why = "momentum bound: no schedule with u1 held against p1 points at the target at rest";
    return false;
  }
  if (!(found.best.final_time <= bound * (1.0 + kMomentumBoundMatch))) {
    *why = "momentum bound: the fastest schedule with u1 held against p1 takes " + std::to_string(found.best.final_time) +
           ", above the bound " + std::to_string(bound);
    return false;
  }
  *schedule = found.best.schedule;
  return true;
}

}  // namespace retarget::planner::detail
