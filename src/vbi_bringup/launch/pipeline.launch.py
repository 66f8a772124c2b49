"""Launch the pipeline with a full ROS 2 install: ros2 launch vbi_bringup pipeline.launch.py

Arguments: config (ROS 2 parameter file, default: share/vbi_bringup/config/default_scenario.yaml,
the built-in scenario), bag (directory), namespace (default /vbi: the vehicle; start a second
vehicle with another namespace), compression (MCAP chunks: zstd, lz4, none), fastdds_profiles
(the Fast DDS XML profiles every node process reads, default:
share/vbi_bringup/config/fastdds_profiles.xml, which lifts Fast DDS's 5000-sample history cap to
the code's QoS depths, enlarges the shared-memory transport and shortens the writers' heartbeat;
the code's QoS still applies, RMW_FASTRTPS_USE_QOS_FROM_XML stays unset).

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
    profiles = LaunchConfiguration("fastdds_profiles")
    # Fast DDS 2.x (Jazzy) reads the first name, Fast DDS 3 the second
    env = {"FASTRTPS_DEFAULT_PROFILES_FILE": profiles, "FASTDDS_DEFAULT_PROFILES_FILE": profiles}
    default_profiles = PathJoinSubstitution(
        [FindPackageShare("vbi_bringup"), "config", "fastdds_profiles.xml"]
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument("config", default_value=default_config, description="ROS 2 parameter file"),
            DeclareLaunchArgument("bag", default_value="", description="bag directory to create"),
            DeclareLaunchArgument("namespace", default_value="/vbi", description="the vehicle's namespace"),
            DeclareLaunchArgument("compression", default_value="zstd", description="MCAP chunk compression"),
            DeclareLaunchArgument(
                "fastdds_profiles", default_value=default_profiles, description="Fast DDS XML profiles"
            ),
            Node(
                package="vbi_identify_node",
                executable="vbi_identify_node",
                namespace=namespace,
                parameters=params,
                output="screen",
                additional_env=env,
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
                additional_env=env,
            ),
            # the simulator waits for both Imu subscribers (identifier and recorder) before publishing
            Node(
                package="vbi_sim_node",
                executable="vbi_sim_node",
                namespace=namespace,
                parameters=[{"config_file": config, "subscribers": 2}],
                output="screen",
                additional_env=env,
            ),
        ]
    )
