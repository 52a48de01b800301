lead_time: 0.5
drift.rate_tolerance: 1
max_replans: 2.5
integrator: {method: bfd}
