# Settings of the executor process (executor --config DIR reads DIR/executor.yaml). Every key is
# declared in common/src/declared_settings.cpp (docs/SETTINGS.md); an unknown key is an error.
# Times are in the vehicles' time unit unless they end in _s (wall-clock seconds).

# Simulation time from the latest telemetry to the first torque of a plan from rest, at least:
# the lead measured on the plant's receipts of recent commands raises it (docs/TIMING.md).
lead_time: 0.2
# The least lead a re-plan asks of the planner (telemetry age, solve, transit); the measured
# re-plan latency raises it. Keep it >= the planner's planning_lead_time.
replan_lead_time: 0.3
# Ceiling of the measured leads: latencies beyond it are not chased.
max_lead_time: 5.0
# Re-plan from the measured state when it strays this far from the prediction.
drift:
  angle_tolerance_rad: 1.0e-3
  rate_tolerance: 1.0e-2
# Re-plans allowed per request before it is aborted.
max_replans: 8
# What an abort does to a vehicle mid-manoeuvre: finish_segments commands nothing, so the
# plant runs the segments it was last sent to their end (rest near the target, open loop) and
# then applies zero torque, link up or not; zero_torque sends a hold (the vehicle coasts);
# brake, where the vehicle still moves after an abort that leaves the planner and telemetry
# usable (re-plan limit, refused command), flies the planner's minimum-time stop, and
# otherwise (and until the stop's command) does what finish_segments does.
abort_action: brake
# Completed when, after the last torque, the pointing error and both joint rates are below
# these; re-planned (or aborted) when they are not within settle_time.
completion:
  pointing_tolerance_rad: 1.0e-4
  rate_tolerance: 1.0e-4
  settle_time: 0.05
# The telemetry noise the executor assumes (standard deviations; 0 = none): drift and
# completion tolerances are raised to what it allows, so noise alone does not re-plan.
telemetry_noise:
  angle_std_rad: 0
  rate_std: 0
# Identify the vehicle in flight (inertias and torque limits, from telemetry and the torques
# applied) and re-plan once for it when a confident estimate differs from the plan's vehicle.
identification:
  enabled: true
  # Confident when every parameter's relative standard deviation is below this.
  max_relative_std: 2.0e-3
  # Re-plan for the identified vehicle when it differs from the plan's by more than this.
  min_relative_change: 5.0e-3
  # While identifying, a drift re-plan waits until the drift is this many times its tolerance.
  drift_allowance: 10.0
# Abort when an executing vehicle's telemetry is silent this long and no plant is on the bus
# (its DDS lease expired): 2.5 periods of the plant's telemetry in wall time (20 Hz at
# real-time factor 1 gives 0.05 s periods).
telemetry_timeout_s: 0.125
# Abort when the telemetry is silent this long while the plant is still on the bus (a slow
# host or a lossy link; the plant runs its time-tagged segments meanwhile).
telemetry_lost_timeout_s: 0.5
# A schedule for a vehicle whose telemetry has not been seen yet waits this long (wall s).
first_telemetry_timeout_s: 5.0
# Abort when a re-plan is not answered within this time.
replan_timeout_s: 5.0
# RK4 step of the predicted trajectory.
prediction_step: 1.0e-3
# Period of the executor's loop, wall s.
loop_period_s: 0.002
# Wall time to collect the durable schedules and statuses before acting on them, so the
# newest admission of each vehicle is known before any schedule is started.
startup_settle_s: 0.5
# A request the planner reported planned is aborted when its schedule does not arrive in this.
schedule_timeout_s: 5.0

# Folder of the executor's durable state; "" = a per-user default ($RETARGET_STATE_DIR or
# ~/.local/state/retarget). The option --state-dir overrides it.
state_dir: ""
# DDS Security: the folder made by `retarget security init` (relative: to this config
# folder); "" = no security. The option --security DIR overrides it (docs/SECURITY.md).
security_dir: ""
retention:
  # Finished requests remembered per vehicle; the oldest are dropped beyond this.
  max_records: 64

# Fleet file in the same config directory (vehicle ids, models, mass properties, torque limits,
# initial states). Declared once for every process: planner.yaml, executor.yaml and
# plant_sim.yaml must name the same file.
fleet_file: vehicles.yaml
