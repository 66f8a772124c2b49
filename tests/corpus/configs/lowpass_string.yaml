# expect: lowpass must be a number (got '100')
/**:
  ros__parameters:
    lowpass: "100"
