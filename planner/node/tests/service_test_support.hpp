// Shared by the planner service's unit tests: the paper's four vehicles (models A-D), a
// request, and solving every queued job.
#pragma once

#include "retarget/planner_node/planner_service.hpp"

#include <string>
#include <vector>

namespace retarget::planner_node::testing_support {

inline config::Fleet PaperFleet() {
  config::Fleet fleet;
  const char* ids[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
  const core::Model models[] = {core::Model::A, core::Model::B, core::Model::C, core::Model::D};
  for (int i = 0; i < 4; ++i) {
    config::VehicleConfig v;
    v.id = ids[i];
    v.vehicle.model = models[i];
    fleet.vehicles.push_back(v);
  }
  return fleet;
}

inline Request Make(const std::string& vehicle, std::uint64_t id, double psi, double distance = 100.0) {
  Request r;
  r.vehicle_id = vehicle;
  r.request_id = id;
  r.target_angle_rad = psi;
  r.target_distance = distance;
  return r;
}

// Solves every queued job; returns what was published.
inline std::vector<Publication> SolveAll(PlannerService& service) {
  std::vector<Publication> out;
  while (std::optional<Job> job = service.TakeJob()) {
    const Answer a = service.Solve(*job);
    for (Publication& p : service.Finish(*job, a)) out.push_back(std::move(p));
  }
  return out;
}

}  // namespace retarget::planner_node::testing_support
