# expect: unknown parameter
/**:
  ros__parameters:
    sped: 20.0
