#include "from_switching_times.hpp"

#include <algorithm>
#include <exception>
#include <utility>

namespace retarget::planner::detail {

Guess GuessFromSchedule(const BangBangSchedule& schedule, const SwitchingSignCheck& check) {
  Guess g;
  g.final_time = schedule.final_time;
  g.structure.initial_control = core::Control(schedule.u1.initial_sign, schedule.u2.initial_sign);
  std::vector<std::pair<double, int>> switches;
  for (double t : schedule.u1.switch_times) switches.emplace_back(t, 0);
  for (double t : schedule.u2.switch_times) switches.emplace_back(t, 1);
  std::stable_sort(switches.begin(), switches.end());  // at one time: u1 (0) before u2 (1)
  for (const auto& [t, control] : switches) {
    g.switch_times.push_back(t);
    g.structure.switch_controls.push_back(control);
  }
  if (check.computed) g.lambda0 = check.initial_costate;
  return g;
}

std::vector<Guess> GuessesFromStructureSearch(const core::Vehicle& vehicle, const core::State& initial_state,
                                              const core::Target& target, const StructureSearchSummary& search,
                                              int max_guesses) {
  std::vector<Guess> guesses;
  if (!search.found || max_guesses <= 0) return guesses;
  std::vector<const SwitchingTimeSummary*> runs{&search.best};
  for (const SwitchingTimeSummary& c : search.candidates) {
    if (c.IsConverged()) runs.push_back(&c);
  }
  std::stable_sort(runs.begin() + 1, runs.end(), [](const SwitchingTimeSummary* a, const SwitchingTimeSummary* b) {
    return a->final_time < b->final_time;
  });
  std::vector<BangBangStructure> seen;
  for (const SwitchingTimeSummary* run : runs) {
    if (static_cast<int>(guesses.size()) >= max_guesses) break;
    const BangBangStructure structure = run->schedule.Structure();
    if (std::find(seen.begin(), seen.end(), structure) != seen.end()) continue;
    seen.push_back(structure);
    SwitchingSignCheck check = run->sign_check;
    if (!check.computed) {
      SwitchingTimeProblem problem;
      problem.vehicle = vehicle;
      problem.initial_state = initial_state;
      problem.target = target;
      problem.structure = structure;
      try {
        check = CheckSwitchingSigns(problem, run->schedule);
      } catch (const std::exception&) {
        check = SwitchingSignCheck{};  // no costate: states first, costates second still can
      }
    }
    guesses.push_back(GuessFromSchedule(run->schedule, check));
  }
  return guesses;
}

std::vector<core::TorqueSegment> SegmentsOf(const BangBangSchedule& schedule, core::Model model, double sign) {
  std::vector<double> times = schedule.u1.switch_times;
  times.insert(times.end(), schedule.u2.switch_times.begin(), schedule.u2.switch_times.end());
  times.push_back(schedule.final_time);
  std::sort(times.begin(), times.end());
  std::vector<core::TorqueSegment> segments;
  double start = 0.0;
  for (double end : times) {
    if (!(end > start)) continue;
    const core::Control u = schedule.ControlAt(0.5 * (start + end));
    core::TorqueSegment seg;
    seg.start_time = start;
    seg.end_time = end;
    seg.u1 = core::DrivesControl(model, 0) ? sign * u(0) : 0.0;
    seg.u2 = core::DrivesControl(model, 1) ? sign * u(1) : 0.0;
    segments.push_back(seg);
    start = end;
  }
  return segments;
}

}  // namespace retarget::planner::detail
