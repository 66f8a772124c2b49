# expect: snr must be a number (got '20')
/**:
  ros__parameters:
    snr: "20"
