# expect: approach
/**:
  ros__parameters:
    approach: -5.0
