# Built-in default scenario (ROS 2 parameter-file format, shared by the CLI and the nodes).
# 15 m bridge of the paper (Table 2), xi = 3 %, Table 1 half-car at 20 m/s, ISO 8608 class A.
/**:
  ros__parameters:
    bridge:
      preset: "15m"
      damping_ratio: 0.03
      n_elements: 20
    vehicle:
      preset: "paper"
    road:
      kind: "iso8608"
      road_class: "A"
      seed: 1
    speed: 20.0
    approach: 100.0
    sampling_rate: 8192.0
    snr: 0.0
    # pipeline (nodes): odometry x is the distance from the start of the drive, so the bridge
    # entrance is at x = approach
    namespace: "/vbi"
    pre_roll: 0.25
    lowpass: 100.0
    crossings: 1
    real_time_factor: 1.0
    storage: "mcap"
