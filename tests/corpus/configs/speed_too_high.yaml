# expect: speed must be in [0.1, 100] m/s (got 250.0)
# km/h given as m/s
/**:
  ros__parameters:
    speed: 250.0
