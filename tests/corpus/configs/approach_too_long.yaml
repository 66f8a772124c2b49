# expect: approach must be in [3, 10000] m (got 10000000.0)
# 1e7 unquoted is a float, as in ROS 2 (YAML 1.1 would read a string)
/**:
  ros__parameters:
    approach: 1e7
