# Settings of the planner process (planner --config DIR reads DIR/planner.yaml). Every key is
# declared in common/src/declared_settings.cpp (docs/SETTINGS.md); an unknown key is an error.
# Times are in the vehicles' time unit unless they end in _s (wall-clock seconds).

# Solves that may run at once (requests for different vehicles).
worker_threads: 2
# Wall time to collect the executor's durable reports before serving requests: they
# acknowledge hand-overs and raise each vehicle's admission floor (docs/PROTOCOL.md).
startup_settle_s: 1.0
# A schedule the executor has not acknowledged yet is published again this often.
retransmit_interval_s: 1.0
# A plan from the current state starts this long (simulation time) after the latest
# telemetry: it must cover the telemetry's age, the solve and the schedule's transit.
planning_lead_time: 0.3
# A request "from rest" is refused while a joint rate exceeds this, rad/time.
rest_rate_tolerance: 1.0e-3

solver:
  # Wall-time budget of one solve, ms.
  max_solve_time_ms: 2000
  # Largest boundary / transversality residual of an optimal plan (the paper reaches 1e-8).
  boundary_tolerance: 1.0e-8
  use_warm_start: true
  # Solved plans kept for warm starts (least recently used dropped); each holds its
  # trajectory (about 15 kB), so this bounds the planner's memory.
  cache_capacity: 128
  # Models A and B: also solve numerically to check the closed form (costs one solve).
  check_analytic_numerically: false
  # Models C and D: compare a cold solve from a moving state with the switching-time
  # structure search (100-800 ms more; off so that in-flight re-plans arrive in time;
  # docs/PLANNER_CONVERGENCE.md).
  compare_moving_solves: false

# Folder of the planner's durable state; "" = a per-user default ($RETARGET_STATE_DIR or
# ~/.local/state/retarget). The option --state-dir overrides it.
state_dir: ""
# DDS Security: the folder made by `retarget security init` (relative: to this config
# folder); "" = no security. The option --security DIR overrides it (docs/SECURITY.md).
security_dir: ""
retention:
  # Requests remembered per vehicle (for duplicates and restarts); the oldest answered ones
  # are dropped beyond this.
  max_records: 64

# Fleet file in the same config directory (vehicle ids, models, mass properties, torque limits,
# initial states). Declared once for every process: planner.yaml, executor.yaml and
# plant_sim.yaml must name the same file.
fleet_file: vehicles.yaml

# Several planners on one domain (docs/PROTOCOL.md, "Several planners"): each vehicle is served
# by one live planner (rendezvous hash of planner_id and vehicle id); when a planner stops,
# the others take its vehicles over. This planner's name, unique on the domain; "" =
# <host name>-<pid>. A fixed id gives a restarted planner its vehicles back.
planner_id: ""
failover:
  # Presence published this often (topic retarget/planner_presence).
  presence_period_s: 0.25
  # A planner not heard from within this is taken as gone; a starting planner listens this
  # long (at least) before it serves.
  lease_s: 2.0
  # A gaining planner serves a vehicle this long after the membership change (and, while the
  # previous owner lives, once it has finished what it acknowledged).
  takeover_delay_s: 2.0
