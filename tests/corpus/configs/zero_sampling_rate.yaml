# expect: sampling_rate
/**:
  ros__parameters:
    sampling_rate: 0.0
