# Plant simulator settings (plant_sim process; read by retarget::sim::LoadPlantSimSettings). Every
# key is declared in common/src/declared_settings.cpp (docs/SETTINGS.md); an unknown key is an error.
# Times are in the vehicles' time unit (nondimensional for the paper's constants, s for SI).
# Command-line options --real-time-factor and --duration override the keys below.

# Simulation time units per wall second. 1 = real time; larger runs faster (tests use 5-50).
real_time_factor: 1.0
# true: never sleep, simulation time runs as fast as the CPU allows (benchmarks only:
# clients cannot then time-tag commands against telemetry).
as_fast_as_possible: false

telemetry:
  # Samples per simulation time unit, every vehicle (20 = every 0.05 time unit). At real-time
  # factor 1 that is a 50 ms period: the executor's telemetry_timeout_s (0.125 s, 2.5 periods)
  # and the end-to-end fault test assume it.
  rate_hz: 20
  # Vehicles per telemetry batch: one DDS sample per group of this many vehicles and instant
  # (one write instead of 8; ~1.3 kB, one Ethernet frame). 1 = one sample per vehicle.
  group_size: 8

# Simulated sensor faults of every vehicle of this plant (README, "Simulator faults"). Only the
# telemetry is affected (its state and pointing_error_rad are the measured ones); the integrated
# state is the true one. A locked joint (model A's elbow, B's shoulder) is published as simulated.
sensor:
  # Standard deviation of the Gaussian noise on each published joint angle (rad) and rate
  # (rad/time unit); 0 = none.
  angle_noise_std_rad: 0
  rate_noise_std: 0
  # Constant bias added to each published joint angle (rad) and rate (rad/time unit).
  angle_bias_rad: 0
  rate_bias: 0
  # Noise seed: the same seed, fleet and telemetry instants publish the same noise.
  seed: 1

# Simulated actuator faults of every vehicle of this plant. Telemetry's applied_u still says
# what was commanded.
actuators:
  # Fraction of the commanded torque the shoulder (joint 1) and the elbow (joint 2; model D:
  # the torque on link 2) deliver, in (0, 1]: below 1 a weak actuator.
  joint1_torque_scale: 1.0
  joint2_torque_scale: 1.0
  # A joint that delivers no torque at all: none, 1 or 2.
  stuck_joint: none

integrator:
  # adams: Adams-Moulton with fixed-point iteration (non-stiff; the right choice here).
  # bdf:   BDF with Newton, dense linear solver and the analytic Jacobian (cross-check).
  method: adams
  # CVODE tolerances; 1e-11 / 1e-12 keep the analytic slews of models A and B within 1e-9.
  relative_tolerance: 1.0e-11
  absolute_tolerance: 1.0e-12
  # Internal steps allowed in one advance between two stops before the vehicle is faulted.
  max_steps_per_advance: 1000000
  # Largest internal step (time unit); 0 lets CVODE choose.
  max_step_size: 0

commands:
  # Segments in one TorqueCommand (the IDL bounds the sequence to 64).
  max_segments: 64
  # A command whose last segment ends later than now + max_horizon (time unit) is refused:
  # it was almost certainly written in another time base (e.g. wall-clock seconds).
  max_horizon: 10000

run:
  # Wall seconds after which the process exits by itself; 0 = until SIGINT/SIGTERM.
  duration_s: 0

# Fleet file in the same config directory (vehicle ids, models, mass properties, torque limits,
# initial states). Declared once for every process: planner.yaml, executor.yaml and
# plant_sim.yaml must name the same file.
fleet_file: vehicles.yaml

# DDS Security: the folder made by `retarget security init` (relative: to this config
# folder); "" = no security. The option --security DIR overrides it (docs/SECURITY.md).
security_dir: ""
