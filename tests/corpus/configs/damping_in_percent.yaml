# expect: bridge.damping_ratio must be in (0, 1) (got 3.0)
# wrong units: the damping ratio is a fraction (0.03), not a percentage
/**:
  ros__parameters:
    bridge:
      damping_ratio: 3.0
