"""Launch the pipeline with a full ROS 2 install: ros2 launch vbi_bringup pipeline.launch.py

Arguments: config (ROS 2 parameter file, default: the built-in scenario), bag (directory).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    config = LaunchConfiguration("config")
    params = [{"config_file": config}]
    return LaunchDescription(
        [
            DeclareLaunchArgument("config", default_value="", description="ROS 2 parameter file"),
            DeclareLaunchArgument("bag", default_value="", description="bag directory to create"),
            Node(
                package="vbi_identify_node",
                executable="vbi_identify_node",
                parameters=params,
                output="screen",
            ),
            Node(
                package="vbi_bringup",
                executable="vbi_recorder",
                parameters=[{"bag": LaunchConfiguration("bag")}],
                output="screen",
            ),
            # the simulator waits for both Imu subscribers (identifier and recorder) before publishing
            Node(
                package="vbi_sim_node",
                executable="vbi_sim_node",
                parameters=[*params, {"subscribers": 2}],
                output="screen",
            ),
        ]
    )
