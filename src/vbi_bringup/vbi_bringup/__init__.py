"""vbi_bringup: the pipeline put together: the launch file and the one-process demo (vbi_demo)."""
