# expect: is not UTF-8 text
# Latin-1 bytes (a degree sign) in a comment: not UTF-8
/**:
  ros__parameters:
    speed: 20.0 # 20 °
