# expect: bridge.n_elements
/**:
  ros__parameters:
    bridge:
      n_elements: 1
