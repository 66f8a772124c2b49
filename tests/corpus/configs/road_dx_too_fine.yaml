# expect: road.dx must be in [0.0001, 1] m (got 1e-09)
/**:
  ros__parameters:
    road:
      dx: 1e-9
