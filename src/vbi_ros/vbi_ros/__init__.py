"""vbi_ros: the ROS 2 helpers every vbi node uses, one concept per module.

- :mod:`vbi_ros.entry`: the nodes' entry point (:func:`~vbi_ros.entry.run_node`), start-up errors,
  localhost discovery by default, the spin loops;
- :mod:`vbi_ros.qos`: every QoS profile of the topic contract (SPEC §4);
- :mod:`vbi_ros.parameters`: the pipeline parameters (declared from the core's table) and the
  configuration they give (command line, then ``config_file``, then the built-in default);
- :mod:`vbi_ros.type_watch`: names publishers of the wrong message type;
- :mod:`vbi_ros.time`: nanoseconds / seconds ↔ ``builtin_interfaces/Time``;
- :mod:`vbi_ros.publishing`: the base of the nodes publishing from a thread of their own.

It imports ``vbi_core`` and ROS 2 packages only, never a node package.
"""
