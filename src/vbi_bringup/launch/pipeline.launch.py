"""Launch the pipeline with a full ROS 2 install: ros2 launch vbi_bringup pipeline.launch.py

Arguments: config (ROS 2 parameter file, default: share/vbi_bringup/config/default_scenario.yaml,
the built-in scenario), bag (directory), namespace (default /vbi: the vehicle; start a second
vehicle with another namespace), compression (MCAP chunks: zstd, lz4, none).

Every node reads the same config file and runs with use_sim_time: true, the simulator's
/clock (the data's clock), so every stamp and the bag's log times share one time base.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = LaunchConfiguration("config")
    namespace = LaunchConfiguration("namespace")
    params = [{"config_file": config, "use_sim_time": True}]
    default_config = PathJoinSubstitution(
        [FindPackageShare("vbi_bringup"), "config", "default_scenario.yaml"]
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument("config", default_value=default_config, description="ROS 2 parameter file"),
            DeclareLaunchArgument("bag", default_value="", description="bag directory to create"),
            DeclareLaunchArgument("namespace", default_value="/vbi", description="the vehicle's namespace"),
            DeclareLaunchArgument("compression", default_value="zstd", description="MCAP chunk compression"),
            Node(
                package="vbi_identify_node",
                executable="vbi_identify_node",
                namespace=namespace,
                parameters=params,
                output="screen",
            ),
            Node(
                package="vbi_tools",
                executable="vbi_recorder",
                namespace=namespace,
                parameters=[
                    *params,
                    {"bag": LaunchConfiguration("bag"), "compression": LaunchConfiguration("compression")},
                ],
                output="screen",
            ),
            # the simulator waits for both Imu subscribers (identifier and recorder) before publishing
            Node(
                package="vbi_sim_node",
                executable="vbi_sim_node",
                namespace=namespace,
                parameters=[{"config_file": config, "subscribers": 2}],
                output="screen",
            ),
        ]
    )
