# expect: second_moment
# the bridge's second moment of area is bridge.second_moment; the error lists the allowed keys
/**:
  ros__parameters:
    bridge:
      inertia: 0.5
