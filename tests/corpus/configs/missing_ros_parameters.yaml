# expect: ros__parameters
/**:
  speed: 20.0
