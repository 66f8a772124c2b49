# expect: must map node names to ros__parameters
