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
