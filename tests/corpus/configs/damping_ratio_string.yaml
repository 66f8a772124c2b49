# expect: bridge.damping_ratio must be a number (got '0.03')
# a number in quotes is a string in YAML: rejected, not converted
/**:
  ros__parameters:
    bridge:
      damping_ratio: "0.03"
