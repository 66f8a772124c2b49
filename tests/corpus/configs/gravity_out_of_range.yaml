# expect: gravity must be in [9.7, 9.9] m/s^2 (got 9.0)
/**:
  ros__parameters:
    gravity: 9.0
