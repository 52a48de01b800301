// Tests of the simulated sensor and actuator faults (faults.hpp, issue 13): the telemetry's
// noise and bias have the configured statistics and never touch the integrated (true) state; a
// weak joint delivers its scale of the torque, a stuck joint none; and without faults the plant
// is bit for bit what it was before faults existed.
#include "retarget/sim/faults.hpp"
#include "retarget/sim/plant_simulation.hpp"
#include "retarget/sim/vehicle_simulator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace retarget::sim {
namespace {

using ::testing::HasSubstr;

core::Vehicle PaperVehicle(core::Model model) {
  core::Vehicle v;
  v.model = model;
  return v;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool SameBits(const core::State& a, const core::State& b) {
  for (int i = 0; i < 4; ++i) {
    if (!SameBits(a(i), b(i))) return false;
  }
  return true;
}

// FNV-1a over the bit patterns of the doubles.
std::uint64_t Fingerprint(const std::vector<double>& values) {
  std::uint64_t h = 1469598103934665603ull;
  for (double v : values) {
    unsigned char bytes[sizeof v];
    std::memcpy(bytes, &v, sizeof v);
    for (unsigned char b : bytes) {
      h ^= b;
      h *= 1099511628211ull;
    }
  }
  return h;
}

constexpr const char* kIds[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
constexpr core::Model kModels[] = {core::Model::A, core::Model::B, core::Model::C, core::Model::D};

// One vehicle of each model flies the same three segments; every telemetry field that carries
// a number, every 0.05 time unit up to t = 2.
std::vector<double> FixedManoeuvreOfEveryModel(PlantSimulation plant, std::vector<TelemetrySample>* samples = nullptr) {
  for (int i = 0; i < 4; ++i) plant.AddVehicle(kIds[i], PaperVehicle(kModels[i]), core::State::Zero());
  std::vector<double> out;
  for (int i = 0; i < 4; ++i) {
    Command c;
    c.vehicle_id = kIds[i];
    c.command_id = 1;
    c.target = core::Target{1.2, 3.0};
    c.segments = {{0.1, 0.7, 0.8, -0.6}, {0.7, 1.5, -1.0, 0.9}, {1.6, 1.9, 0.3, -1.0}};
    EXPECT_TRUE(plant.HandleCommand(c, 0.0).accepted());
  }
  for (int k = 1; k <= 40; ++k) {
    plant.AdvanceTo(0.05 * k);
    for (std::size_t i = 0; i < plant.size(); ++i) {
      const TelemetrySample s = plant.Sample(i);
      for (int j = 0; j < 4; ++j) out.push_back(s.state(j));
      out.push_back(s.pointing_error_rad);
      out.push_back(s.holding_torque[0]);
      out.push_back(s.holding_torque[1]);
      out.push_back(s.applied_u(0));
      out.push_back(s.applied_u(1));
      if (samples != nullptr) samples->push_back(s);
    }
  }
  return out;
}

// ------------------------------------------------------------------------------ defaults

// The fingerprint of FixedManoeuvreOfEveryModel printed by the plant simulator of commit
// 543a70b, before faults existed (RelWithDebInfo, x86-64: SSE2 arithmetic, no fused
// multiply-add, so every optimisation level gives the same bits). On another architecture the
// compiler may contract a * b + c into one rounding; there only the agreement of the default
// and explicitly fault-free plants is checked.
constexpr std::uint64_t kFingerprintBeforeFaults = 0xc674c830e4fa4199ull;

TEST(PlantFaultsTest, DefaultsAreBitIdenticalToBeforeFaults) {
  std::vector<TelemetrySample> samples;
  const std::vector<double> by_default = FixedManoeuvreOfEveryModel(PlantSimulation(), &samples);
  ASSERT_EQ(by_default.size(), 1440u);
#if defined(__x86_64__)
  EXPECT_EQ(Fingerprint(by_default), kFingerprintBeforeFaults)
      << "the fault-free plant no longer computes what it did before faults existed";
#endif
  // Explicitly none: the same, and the published state is the true one, bit for bit.
  SimulatedFaults none;
  none.sensor.seed = 12345;  // a seed alone draws nothing
  EXPECT_FALSE(none.any());
  EXPECT_EQ(Fingerprint(FixedManoeuvreOfEveryModel(PlantSimulation({}, {}, none))), Fingerprint(by_default));
  for (const TelemetrySample& s : samples) {
    ASSERT_TRUE(SameBits(s.state, s.true_state)) << s.vehicle_id << " at t = " << s.sim_time;
    ASSERT_TRUE(SameBits(s.pointing_error_rad, s.true_pointing_error_rad));
  }
}

// ------------------------------------------------------------------------------ sensor

struct Moments {
  std::array<double, 4> mean{};
  std::array<double, 4> std{};
};

// Sample mean and standard deviation of (measured - true) of each state component, over n
// samples of one vehicle (at rest, zero torque, so the true state stays 0 exactly).
Moments ErrorMoments(const SensorNoise& noise, core::Model model, int n) {
  SimulatedFaults faults;
  faults.sensor = noise;
  PlantSimulation plant({}, {}, faults);
  plant.AddVehicle("sc-x", PaperVehicle(model), core::State::Zero());
  std::array<double, 4> sum{}, sum_sq{};
  for (int k = 1; k <= n; ++k) {
    plant.AdvanceTo(0.05 * k);
    const TelemetrySample s = plant.Sample(0);
    EXPECT_TRUE(SameBits(s.true_state, plant.vehicle(0).state()));
    for (int j = 0; j < 4; ++j) {
      const double e = s.state(j) - s.true_state(j);
      sum[j] += e;
      sum_sq[j] += e * e;
    }
  }
  Moments m;
  for (int j = 0; j < 4; ++j) {
    m.mean[j] = sum[j] / n;
    m.std[j] = std::sqrt((sum_sq[j] - n * m.mean[j] * m.mean[j]) / (n - 1));
  }
  return m;
}

// Within 4 standard errors: the mean's is sigma / sqrt(n), the sample std's about
// sigma / sqrt(2 n) for Gaussian noise. A wrong scale, a missing sqrt or a uniform
// distribution of the same std would also pass the mean but not the std or the tail check.
TEST(SensorNoiseTest, SampleMeanAndStdAreTheConfiguredOnes) {
  SensorNoise noise;
  noise.angle_std_rad = 1e-3;
  noise.rate_std = 2e-2;
  const int n = 20000;
  const Moments m = ErrorMoments(noise, core::Model::C, n);
  const double sigma[4] = {noise.angle_std_rad, noise.rate_std, noise.angle_std_rad, noise.rate_std};
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(m.mean[j], 0.0, 4.0 * sigma[j] / std::sqrt(n)) << "x" << j + 1;
    EXPECT_NEAR(m.std[j], sigma[j], 4.0 * sigma[j] / std::sqrt(2.0 * n)) << "x" << j + 1;
  }
}

TEST(SensorNoiseTest, ItIsGaussianNotJustTheRightStd) {
  // P(|z| > 2) = 4.55 % for a normal; a uniform of the same std has none beyond 1.73.
  Sensor sensor(SensorNoise{1.0, 1.0, 0.0, 0.0, 7}, "sc-c");
  const int n = 40000;
  int beyond_two = 0;
  for (int k = 0; k < n; ++k) beyond_two += std::abs(sensor.StandardNormal()) > 2.0 ? 1 : 0;
  const double p = 0.0455, se = std::sqrt(p * (1 - p) / n);
  EXPECT_NEAR(static_cast<double>(beyond_two) / n, p, 4.0 * se);
}

TEST(SensorNoiseTest, BiasShiftsTheMean) {
  SensorNoise noise;
  noise.angle_std_rad = 1e-3;
  noise.rate_std = 1e-2;
  noise.angle_bias_rad = 5e-3;
  noise.rate_bias = -3e-2;
  const int n = 10000;
  const Moments m = ErrorMoments(noise, core::Model::D, n);
  const double bias[4] = {noise.angle_bias_rad, noise.rate_bias, noise.angle_bias_rad, noise.rate_bias};
  const double sigma[4] = {noise.angle_std_rad, noise.rate_std, noise.angle_std_rad, noise.rate_std};
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(m.mean[j], bias[j], 4.0 * sigma[j] / std::sqrt(n)) << "x" << j + 1;
    EXPECT_NEAR(m.std[j], sigma[j], 4.0 * sigma[j] / std::sqrt(2.0 * n)) << "x" << j + 1;
  }
  // A bias alone: exactly true + bias.
  Sensor biased(SensorNoise{0.0, 0.0, 0.25, -0.5, 1}, "sc-c");
  const core::State x(0.5, 1.0, -0.25, 2.0);
  EXPECT_EQ(biased.Measure(x, core::Model::C), core::State(0.75, 0.5, 0.0, 1.5));
}

// During a manoeuvre: the noisy plant's true states are the noiseless plant's, bit for bit (the
// noise never reaches the integration); its published state and pointing error are the
// measured ones.
TEST(SensorNoiseTest, TheTrueStateIsUnaffectedAndStaysAvailable) {
  SimulatedFaults noisy;
  noisy.sensor = SensorNoise{1e-3, 1e-2, 2e-3, -1e-2, 99};
  std::vector<TelemetrySample> clean_samples, noisy_samples;
  FixedManoeuvreOfEveryModel(PlantSimulation(), &clean_samples);
  FixedManoeuvreOfEveryModel(PlantSimulation({}, {}, noisy), &noisy_samples);
  ASSERT_EQ(clean_samples.size(), noisy_samples.size());
  int differing = 0;
  for (std::size_t k = 0; k < clean_samples.size(); ++k) {
    const TelemetrySample& c = clean_samples[k];
    const TelemetrySample& s = noisy_samples[k];
    ASSERT_TRUE(SameBits(s.true_state, c.true_state)) << s.vehicle_id << " at t = " << s.sim_time;
    ASSERT_TRUE(SameBits(s.true_pointing_error_rad, c.true_pointing_error_rad));
    EXPECT_EQ(s.applied_u, c.applied_u);
    EXPECT_EQ(s.holding_torque, c.holding_torque);
    EXPECT_DOUBLE_EQ(s.pointing_error_rad, core::PointingError(s.target, s.state));
    differing += SameBits(s.state, s.true_state) ? 0 : 1;
  }
  EXPECT_EQ(differing, static_cast<int>(noisy_samples.size()));
}

TEST(SensorNoiseTest, ALockedJointIsPublishedAsSimulated) {
  const SensorNoise noise{1e-3, 1e-2, 1e-3, 1e-2, 3};
  Sensor sensor(noise, "sc-a");
  const core::State x(0.5, 1.0, 0.0, 0.0);
  const core::State a = sensor.Measure(x, core::Model::A);  // elbow locked
  EXPECT_NE(a(0), x(0));
  EXPECT_NE(a(1), x(1));
  EXPECT_TRUE(SameBits(a(2), 0.0));
  EXPECT_TRUE(SameBits(a(3), 0.0));
  const core::State b = sensor.Measure(core::State(0.0, 0.0, 0.5, 1.0), core::Model::B);  // shoulder locked
  EXPECT_TRUE(SameBits(b(0), 0.0));
  EXPECT_TRUE(SameBits(b(1), 0.0));
  EXPECT_NE(b(2), 0.5);
  EXPECT_NE(b(3), 1.0);
}

TEST(SensorNoiseTest, TheSeedMakesARunReproducible) {
  auto run = [](std::uint64_t seed, const char* id) {
    Sensor sensor(SensorNoise{1e-3, 1e-2, 0.0, 0.0, seed}, id);
    std::vector<double> v;
    for (int k = 0; k < 50; ++k) {
      const core::State m = sensor.Measure(core::State::Zero(), core::Model::C);
      for (int j = 0; j < 4; ++j) v.push_back(m(j));
    }
    return v;
  };
  EXPECT_EQ(run(1, "sc-c"), run(1, "sc-c"));
  EXPECT_NE(run(1, "sc-c"), run(2, "sc-c"));
  EXPECT_NE(run(1, "sc-c"), run(1, "sc-d"));  // each vehicle its own stream
}

// ------------------------------------------------------------------------------ actuators

// A constant command from rest on a joint whose motion is linear in its torque (model A's
// shoulder, model B's elbow): after time t the rate is the scale times the nominal one.
TEST(ActuatorFaultsTest, AWeakJointDeliversItsScaleOfTheTorque) {
  struct Case {
    core::Model model;
    int joint;  // 0 shoulder, 1 elbow
    double scale;
    double u;
  };
  for (const Case& c : {Case{core::Model::A, 0, 0.7, 1.0}, Case{core::Model::B, 1, 0.45, -1.0}}) {
    ActuatorFaults weak;
    weak.torque_scale[c.joint] = c.scale;
    VehicleSimulator nominal("n", PaperVehicle(c.model), core::State::Zero());
    VehicleSimulator faulty("f", PaperVehicle(c.model), core::State::Zero(), {}, {}, 0.0, weak);
    const Segment segment{0.0, 2.0, c.joint == 0 ? c.u : 0.0, c.joint == 1 ? c.u : 0.0};
    ASSERT_TRUE(nominal.ApplyCommand(1, {segment}).accepted());
    ASSERT_TRUE(faulty.ApplyCommand(1, {segment}).accepted());
    const int rate = 2 * c.joint + 1;
    for (double t : {0.25, 0.5, 1.0}) {
      nominal.AdvanceTo(t);
      faulty.AdvanceTo(t);
      ASSERT_GT(std::abs(nominal.state()(rate)), 0.1);
      EXPECT_NEAR(faulty.state()(rate) / nominal.state()(rate), c.scale, 1e-9) << "t = " << t;
      EXPECT_NEAR(faulty.state()(rate - 1) / nominal.state()(rate - 1), c.scale, 1e-9) << "t = " << t;
    }
    // The command (and telemetry's applied_u) is what was commanded; the joint delivers less.
    EXPECT_EQ(faulty.applied_control(), nominal.applied_control());
    EXPECT_DOUBLE_EQ(faulty.delivered_control()(c.joint), c.scale * c.u);
    EXPECT_EQ(nominal.delivered_control(), nominal.applied_control());
  }
  // Model A's paper vehicle in closed form: shoulder rate u1 t / 2 (inertia 2 about the shoulder).
  ActuatorFaults weak;
  weak.torque_scale[0] = 0.9;
  VehicleSimulator a("a", PaperVehicle(core::Model::A), core::State::Zero(), {}, {}, 0.0, weak);
  ASSERT_TRUE(a.ApplyCommand(1, {{0.0, 2.0, 1.0, 0.0}}).accepted());
  a.AdvanceTo(1.0);
  EXPECT_NEAR(a.state()(1), 0.9 * 1.0 / 2.0, 1e-9);
}

// A stuck joint contributes no acceleration: its command changes nothing, whatever the other
// joint does.
TEST(ActuatorFaultsTest, AStuckJointContributesNoAcceleration) {
  // Only the stuck joint commanded, from rest: the vehicle stays at rest exactly.
  for (core::Model model : {core::Model::C, core::Model::D}) {
    ActuatorFaults stuck;
    stuck.stuck_joint = Joint::kElbow;
    VehicleSimulator sim("s", PaperVehicle(model), core::State::Zero(), {}, {}, 0.0, stuck);
    ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, 1.0, 0.0, 1.0}}).accepted());
    sim.AdvanceTo(1.0);
    EXPECT_EQ(sim.state(), core::State::Zero()) << core::ModelName(model);
    EXPECT_EQ(sim.delivered_control(), core::Control::Zero());
  }
  // Both commanded, the shoulder stuck: exactly the fault-free flight of the elbow's command alone.
  ActuatorFaults stuck;
  stuck.stuck_joint = Joint::kShoulder;
  stuck.torque_scale[0] = 0.5;  // the stuck joint's scale does not matter
  VehicleSimulator faulty("f", PaperVehicle(core::Model::C), core::State::Zero(), {}, {}, 0.0, stuck);
  VehicleSimulator elbow_only("e", PaperVehicle(core::Model::C), core::State::Zero());
  ASSERT_TRUE(faulty.ApplyCommand(1, {{0.0, 0.6, 0.8, -0.5}, {0.6, 1.2, -1.0, 1.0}}).accepted());
  ASSERT_TRUE(elbow_only.ApplyCommand(1, {{0.0, 0.6, 0.0, -0.5}, {0.6, 1.2, 0.0, 1.0}}).accepted());
  for (double t : {0.3, 0.6, 0.9, 1.5}) {
    faulty.AdvanceTo(t);
    elbow_only.AdvanceTo(t);
    EXPECT_TRUE(SameBits(faulty.state(), elbow_only.state())) << "t = " << t;
  }
  EXPECT_GT(std::abs(faulty.state()(3)), 0.1);  // the elbow did move
}

// The plant's faults reach every vehicle it builds.
TEST(ActuatorFaultsTest, ThePlantBuildsEveryVehicleWithItsFaults) {
  SimulatedFaults faults;
  faults.actuators.torque_scale = {0.8, 0.6};
  faults.actuators.stuck_joint = Joint::kElbow;
  PlantSimulation plant({}, {}, faults);
  for (int i = 0; i < 4; ++i) plant.AddVehicle(kIds[i], PaperVehicle(kModels[i]), core::State::Zero());
  for (std::size_t i = 0; i < plant.size(); ++i) {
    EXPECT_EQ(plant.vehicle(i).actuator_faults().torque_scale[0], 0.8);
    EXPECT_EQ(plant.vehicle(i).actuator_faults().stuck_joint, Joint::kElbow);
  }
}

TEST(FaultsValidationTest, MalformedFaultsAreRefusedNamingTheField) {
  std::string error;
  EXPECT_FALSE((SensorNoise{-1e-3, 0.0, 0.0, 0.0, 1}.IsValid(&error)));
  EXPECT_THAT(error, HasSubstr("angle_std_rad must be finite and >= 0, got -0.001"));
  EXPECT_FALSE((SensorNoise{0.0, std::nan(""), 0.0, 0.0, 1}.IsValid(&error)));
  EXPECT_THAT(error, HasSubstr("rate_std"));
  ActuatorFaults a;
  a.torque_scale[1] = 0.0;
  EXPECT_FALSE(a.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("joint2 torque_scale must be in (0, 1], got 0"));
  a.torque_scale[1] = 1.5;
  EXPECT_FALSE(a.IsValid(&error));
  a = ActuatorFaults{};
  a.stuck_joint = static_cast<Joint>(3);
  EXPECT_FALSE(a.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("stuck_joint must be none, 1 or 2, got 3"));
  EXPECT_THROW(ParseJoint("3"), std::invalid_argument);
  EXPECT_EQ(ParseJoint("none"), Joint::kNone);
  EXPECT_EQ(ParseJoint("2"), Joint::kElbow);

  SimulatedFaults bad;
  bad.sensor.rate_std = -1.0;
  try {
    PlantSimulation plant({}, {}, bad);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("plant faults: sensor rate_std must be finite and >= 0"));
  }
  try {
    VehicleSimulator sim("sc-q", PaperVehicle(core::Model::C), core::State::Zero(), {}, {}, 0.0, a);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("vehicle 'sc-q': actuator faults: stuck_joint"));
  }
}

}  // namespace
}  // namespace retarget::sim
