# expect: speed
# wrong units: numbers are SI (m/s) without a unit string
/**:
  ros__parameters:
    speed: "72 km/h"
