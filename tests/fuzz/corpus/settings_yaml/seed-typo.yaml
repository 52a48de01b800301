solver:
  max_solve_tme_ms: 10
drift: {rate_tolerance: 0}
