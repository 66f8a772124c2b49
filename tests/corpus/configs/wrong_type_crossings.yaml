# expect: crossings
/**:
  ros__parameters:
    crossings: 2.5
