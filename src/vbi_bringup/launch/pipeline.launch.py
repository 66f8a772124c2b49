"""Launch the pipeline with a full ROS 2 install: ros2 launch vbi_bringup pipeline.launch.py

Arguments: config (ROS 2 parameter file, default: share/vbi_bringup/config/default_scenario.yaml,
the built-in scenario), bag (directory).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = LaunchConfiguration("config")
    params = [{"config_file": config}]
    default_config = PathJoinSubstitution(
        [FindPackageShare("vbi_bringup"), "config", "default_scenario.yaml"]
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument("config", default_value=default_config, description="ROS 2 parameter file"),
            DeclareLaunchArgument("bag", default_value="", description="bag directory to create"),
            Node(
                package="vbi_identify_node",
                executable="vbi_identify_node",
                parameters=params,
                output="screen",
            ),
            Node(
                package="vbi_tools",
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
