# expect: bridge.preset must be one of '15m', '25m', '35m' (got '20m')
/**:
  ros__parameters:
    bridge:
      preset: "20m"
