"""vbi_tools: the bag tools of the pipeline, vbi_recorder (every topic → rosbag2) and vbi_player
(a bag → the live graph)."""
