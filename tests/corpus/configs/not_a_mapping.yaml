# expect: must map node names to ros__parameters
- speed: 20.0
