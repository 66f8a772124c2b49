study:
  name: model-error-snr20
  title: "Model errors at SNR 20 (+100 Hz low-pass), honest data"
  kind: model_error
  spans: [15m, 25m, 35m]
  speeds: [10, 20, 30]
  snrs: [20]
  seeds: [1, 2]
  refinement: 2
  perturbations: [none, k1+3, c1+20, distance+1]
