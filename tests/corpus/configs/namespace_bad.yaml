# expect: namespace
/**:
  ros__parameters:
    namespace: "vbi with spaces"
