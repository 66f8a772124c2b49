# expect: road.road_class must be one of 'A', 'B', 'C', 'D', 'E', 'F', 'G', 'H' (got 'Z')
/**:
  ros__parameters:
    road:
      road_class: "Z"
