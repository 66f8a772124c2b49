# expect: run_out must be in [0, 1000] m (got 10000000.0)
/**:
  ros__parameters:
    run_out: 1e+7
