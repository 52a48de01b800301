#include "offline_common.hpp"

#include "retarget/common/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace retarget::tools::offline {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(s.begin());
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) parts.push_back(Trim(part));
  if (!text.empty() && text.back() == sep) parts.push_back("");
  return parts;
}

double ParseNumber(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument(what + ": '" + text + "' is not a number");
  }
  if (used != text.size()) throw std::invalid_argument(what + ": '" + text + "' is not a number");
  return value;
}

core::Model ParseModelOption(const std::string& text) {
  try {
    return core::ParseModel(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--model: ") + e.what());
  }
}

nlohmann::json Finite(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

double ParseDistance(const std::string& raw) {
  std::string text = Trim(raw);
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "inf" || lower == "infinity" || lower == "+inf") {
    return std::numeric_limits<double>::infinity();
  }
  const double r = ParseNumber(text, "--distance");
  if (!(r > 1.0)) {
    throw std::invalid_argument("--distance must be > 1 (in units of L1) or 'inf', got " + text);
  }
  return r;
}

std::vector<core::Model> ParseModels(const std::string& text) {
  std::vector<core::Model> models;
  for (const std::string& part : Split(text, ',')) {
    try {
      models.push_back(core::ParseModel(part));
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--model: ") + e.what());
    }
  }
  if (models.empty()) throw std::invalid_argument("--model: no model given (expected A,B,C,D)");
  return models;
}

std::vector<double> ParseAngleRange(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ':');
  if (parts.size() != 3) {
    throw std::invalid_argument("--psi-deg must be FROM:TO:STEP in degrees, e.g. 1:180:1, got '" +
                                text + "'");
  }
  const double from = ParseNumber(parts[0], "--psi-deg FROM");
  const double to = ParseNumber(parts[1], "--psi-deg TO");
  const double step = ParseNumber(parts[2], "--psi-deg STEP");
  if (!std::isfinite(from) || !std::isfinite(to)) {
    throw std::invalid_argument("--psi-deg: FROM and TO must be finite");
  }
  if (!(step > 0.0) || !std::isfinite(step)) {
    throw std::invalid_argument("--psi-deg: STEP must be > 0, got " + parts[2]);
  }
  if (!(from <= to)) throw std::invalid_argument("--psi-deg: FROM must be <= TO");
  const double max_deg = core::kMaxTargetAngleMagnitudeRad * 180.0 / kPi;
  if (std::abs(from) > max_deg || std::abs(to) > max_deg) {
    throw std::invalid_argument("--psi-deg: FROM and TO must be within +-" + std::to_string(max_deg) +
                                " deg (|Psi| <= 1e6 rad; wrapping a larger angle is meaningless)");
  }
  const double count = std::floor((to - from) / step + 1e-9) + 1.0;
  if (count > 100000.0) {
    throw std::invalid_argument("--psi-deg: more than 100000 angles; use a larger STEP");
  }
  std::vector<double> angles;
  for (int i = 0; i < static_cast<int>(count); ++i) angles.push_back(from + i * step);
  return angles;
}

core::State ParseState(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ',');
  if (parts.size() != 4) {
    throw std::invalid_argument("--initial-state must be x1,x2,x3,x4 (rad, rad/time), got '" +
                                text + "'");
  }
  core::State x;
  for (int i = 0; i < 4; ++i) {
    x(i) = ParseNumber(parts[i], "--initial-state x" + std::to_string(i + 1));
    if (!std::isfinite(x(i))) {
      throw std::invalid_argument("--initial-state x" + std::to_string(i + 1) + " is not finite");
    }
  }
  return x;
}

core::MassProperties ParseInertias(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ',');
  if (parts.size() != 4) {
    throw std::invalid_argument("--inertias must be I1,I2,I3,I4 (four numbers), got '" + text + "'");
  }
  double v[4];
  for (int i = 0; i < 4; ++i) v[i] = ParseNumber(parts[i], "--inertias I" + std::to_string(i + 1));
  const core::MassProperties mass{v[0], v[1], v[2], v[3]};
  try {
    mass.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--inertias: ") + e.what());
  }
  return mass;
}

std::pair<double, double> ParseTorqueLimits(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ',');
  if (parts.size() != 2) {
    throw std::invalid_argument("--torque-limits must be T1,T2 (shoulder, elbow or link 2), got '" + text + "'");
  }
  double t[2];
  for (int i = 0; i < 2; ++i) {
    const std::string name = "--torque-limits T" + std::to_string(i + 1);
    t[i] = ParseNumber(parts[i], name);
    if (!(std::isfinite(t[i]) && t[i] > 0.0)) {
      throw std::invalid_argument(name + " must be finite and > 0, got " + parts[i]);
    }
  }
  return {t[0], t[1]};
}

ChosenVehicle ChooseVehicle(const VehicleOptions& o) {
  ChosenVehicle chosen;
  core::Vehicle& v = chosen.vehicle;
  if (o.fleet.empty() != o.vehicle_id.empty()) {
    throw std::invalid_argument(o.fleet.empty() ? "--vehicle needs --fleet FILE (the fleet file it is in)"
                                                : "--fleet needs --vehicle ID (which vehicle of the file)");
  }
  if (o.fleet.empty()) {
    if (o.model.empty()) {
      throw std::invalid_argument("--model is required (or --fleet FILE --vehicle ID)");
    }
    v.model = ParseModelOption(o.model);
    if (!o.inertias.empty()) v.mass = ParseInertias(o.inertias);
    if (!o.torque_limits.empty()) std::tie(v.torque_limit_1, v.torque_limit_2) = ParseTorqueLimits(o.torque_limits);
    return chosen;
  }
  if (!o.inertias.empty() || !o.torque_limits.empty()) {
    throw std::invalid_argument(std::string(o.inertias.empty() ? "--torque-limits" : "--inertias") +
                                " cannot be combined with --fleet: the fleet file gives the vehicle's mass "
                                "properties and torque limits");
  }
  config::Fleet fleet;
  try {
    fleet = config::LoadFleet(o.fleet);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--fleet: ") + e.what());
  }
  const config::VehicleConfig* found = fleet.Find(o.vehicle_id);
  if (found == nullptr) {
    std::string ids;
    for (std::size_t i = 0; i < fleet.vehicles.size() && i < 8; ++i) ids += (i ? ", " : "") + fleet.vehicles[i].id;
    if (fleet.vehicles.size() > 8) ids += ", ... (" + std::to_string(fleet.vehicles.size()) + " vehicles)";
    throw std::invalid_argument("--vehicle: no vehicle '" + o.vehicle_id + "' in " + o.fleet +
                                (ids.empty() ? std::string(" (it lists none)") : " (it lists " + ids + ")"));
  }
  v = found->vehicle;
  chosen.id = found->id;
  chosen.fleet = o.fleet;
  chosen.initial_state = found->initial_state;
  if (!o.model.empty()) {
    const core::Model given = ParseModelOption(o.model);
    if (given != v.model) {
      throw std::invalid_argument("--model " + std::string(core::ModelName(given)) + " contradicts " + o.fleet +
                                  ": vehicle " + chosen.id + " is model " + std::string(core::ModelName(v.model)) +
                                  " (omit --model with --fleet)");
    }
  }
  return chosen;
}

std::string DescribeVehicle(const ChosenVehicle& c) {
  const core::Vehicle& v = c.vehicle;
  std::ostringstream out;
  out << std::setprecision(10);
  out << "vehicle" << (c.id.empty() ? std::string() : " " + c.id + " of " + c.fleet) << ": model "
      << core::ModelName(v.model) << ", I1..I4 = " << v.mass.I1 << ", " << v.mass.I2 << ", " << v.mass.I3 << ", "
      << v.mass.I4 << ", torque limits " << v.torque_limit_1 << ", " << v.torque_limit_2 << "\n";
  return out.str();
}

nlohmann::json VehicleToJson(const ChosenVehicle& c) {
  using nlohmann::json;
  const core::Vehicle& v = c.vehicle;
  return json{{"model", std::string(core::ModelName(v.model))},
              {"I1", v.mass.I1},
              {"I2", v.mass.I2},
              {"I3", v.mass.I3},
              {"I4", v.mass.I4},
              {"torque_limit_1", v.torque_limit_1},
              {"torque_limit_2", v.torque_limit_2},
              {"id", c.id.empty() ? json(nullptr) : json(c.id)},
              {"fleet", c.fleet.empty() ? json(nullptr) : json(c.fleet)}};
}

nlohmann::json SummaryToJson(const planner::PlanSummary& s, const ChosenVehicle* chosen) {
  using nlohmann::json;
  json j;
  j["status"] = std::string(planner::PlanStatusName(s.status));
  j["optimal"] = s.IsOptimal();
  j["message"] = s.message;
  j["model"] = std::string(core::ModelName(s.model));
  j["manoeuvre"] = std::string(core::ManoeuvreName(s.manoeuvre));
  j["psi_deg"] = Finite(s.target_angle_rad * 180.0 / kPi);
  j["psi_rad"] = Finite(s.target_angle_rad);
  j["distance"] = Finite(s.target_distance);
  j["distance_is_infinite"] = std::isinf(s.target_distance);
  j["initial_state"] = {s.initial_state(0), s.initial_state(1), s.initial_state(2), s.initial_state(3)};
  j["tf"] = Finite(s.final_time);
  j["u1_switch_times"] = s.u1_switch_times;
  j["u2_switch_times"] = s.u2_switch_times;
  j["u1_initial"] = s.u1_initial;
  j["u2_initial"] = s.u2_initial;
  const core::State& xf = s.predicted_final_state;
  j["final_state"] = {Finite(xf(0)), Finite(xf(1)), Finite(xf(2)), Finite(xf(3))};
  const planner::Costate& l0 = s.initial_costate;
  j["initial_costate"] = {Finite(l0(0)), Finite(l0(1)), Finite(l0(2)), Finite(l0(3))};
  j["boundary_residual"] = Finite(s.boundary_residual);
  j["residuals"] = {{"x2_tf", s.residuals.final_rate_1},
                    {"x4_tf", s.residuals.final_rate_2},
                    {"pointing_eq12", s.residuals.pointing},
                    {"transversality_eq22", s.residuals.transversality},
                    {"hamiltonian_tf_eq23", s.residuals.hamiltonian_final}};
  j["hamiltonian_max_abs"] = Finite(s.hamiltonian_max_abs);
  j["switching_sign_violation"] = Finite(s.switching_sign_violation);
  j["points_at_target"] = s.points_at_target;
  j["final_pointing_error_rad"] = Finite(s.final_pointing_error_rad);
  json segments = json::array();
  for (const core::TorqueSegment& seg : s.segments) {
    segments.push_back({{"start", seg.start_time}, {"end", seg.end_time}, {"u1", seg.u1}, {"u2", seg.u2}});
  }
  j["segments"] = segments;
  if (chosen != nullptr) j["vehicle"] = VehicleToJson(*chosen);
  if (core::IsOneAxis(s.model)) {
    j["max_holding_torque_ratio"] = Finite(s.max_holding_torque_ratio);
    j["analytic_check_difference"] = Finite(s.analytic_check_difference);
  }
  j["solve_time_ms"] = s.solve_time_ms;
  j["integrations"] = s.integrations;
  j["iterations"] = s.iterations;
  j["candidates_compared"] = s.candidates_compared;
  j["warm_started"] = s.warm_started;
  j["method"] = s.method;
  j["at_momentum_bound"] = s.at_momentum_bound;
  return j;
}

bool WriteTrajectoryCsv(const std::string& path, const planner::PlanningProblem& problem,
                        const planner::PlanSummary& s) {
  std::ofstream out(path);
  if (!out) return false;
  const core::Vehicle& v = problem.vehicle;
  const core::MassProperties& m = v.mass;
  const bool two_axis = !core::IsOneAxis(v.model);
  out << "t,x1,x2,x3,x4,u1,u2,H_u1,H_u2,dH_u1,dH_u2,paper_H_u1,paper_H_u2,paper_dH_u1,paper_dH_u2,H\n";
  out.precision(17);
  for (const planner::TrajectorySample& p : s.trajectory) {
    const double c = std::cos(p.state(2)), sn = std::sin(p.state(2));
    const double det = m.I2 * m.I3 - m.I4 * m.I4 * c * c;
    const double ddet = 2.0 * m.I4 * m.I4 * c * sn * p.state(3);
    const double limits[2] = {v.torque_limit_1, v.torque_limit_2};
    double paper[2], paper_rate[2];
    for (int i = 0; i < 2; ++i) {
      // Eqs. (16)-(17): ours are lambda^T g_i = (paper's H_ui) T_max_i / det M.
      paper[i] = two_axis ? p.switching(i) * det / limits[i] : p.switching(i);
      paper_rate[i] = two_axis ? (p.switching_rate(i) * det + p.switching(i) * ddet) / limits[i]
                               : p.switching_rate(i);
    }
    out << p.time << ',' << p.state(0) << ',' << p.state(1) << ',' << p.state(2) << ','
        << p.state(3) << ',' << p.control(0) << ',' << p.control(1) << ',' << p.switching(0) << ','
        << p.switching(1) << ',' << p.switching_rate(0) << ',' << p.switching_rate(1) << ','
        << paper[0] << ',' << paper[1] << ',' << paper_rate[0] << ',' << paper_rate[1] << ','
        << p.hamiltonian << '\n';
  }
  return static_cast<bool>(out);
}

}  // namespace retarget::tools::offline
