#include "fuzz_support.hpp"

namespace retarget::fuzz {

const config::Fleet& DefaultFleet() {
  // config/vehicles.yaml's vehicles (one of each model, the paper's constants).
  static const config::Fleet fleet = config::ParseFleet(R"(
vehicles:
  - {id: sc-a, model: A, mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375},
     torque_limits: {shoulder: 1.0, elbow: 1.0}, initial_state: [0, 0, 0, 0]}
  - {id: sc-b, model: B, mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375},
     torque_limits: {shoulder: 1.0, elbow: 1.0}, initial_state: [0, 0, 0, 0]}
  - {id: sc-c, model: C, mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375},
     torque_limits: {shoulder: 1.0, elbow: 1.0}, initial_state: [0, 0, 0, 0]}
  - {id: sc-d, model: D, mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375},
     torque_limits: {shoulder: 1.0, elbow: 1.0}, initial_state: [0, 0, 0, 0]}
)",
                                                                "fuzz fleet");
  return fleet;
}

}  // namespace retarget::fuzz
