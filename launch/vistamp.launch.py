"""Planner + perception for a full ROS 2 Jazzy install (colcon workspace, launch_ros).

    ros2 launch vistamp_ros vistamp.launch.py                         # double room, UR5 on a mobile base
    ros2 launch vistamp_ros vistamp.launch.py setup:=ur5_cell driver_joint_prefix:=ur_
    ros2 launch vistamp_ros vistamp.launch.py planner_params:=/path/to/my_planner.yaml start_perception:=false

Arguments: setup (double_room | ur5_cell: picks config/planner_<setup>.yaml), planner_params (a file that
replaces it), perception_params (an extra parameter file for perception_node; "" = node defaults),
driver_joint_prefix (the UR driver's tf_prefix), start_perception (true/false), log_level.
Without launch (e.g. a venv with only the PyPI ROS wheels) use `vistamp-bringup`, which runs the same two nodes
in one process.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _nodes(context, *args, **kwargs):
    setup = LaunchConfiguration("setup").perform(context)
    planner_params = LaunchConfiguration("planner_params").perform(context)
    if not planner_params:
        planner_params = PathJoinSubstitution(
            [FindPackageShare("vistamp_ros"), "config", f"planner_{setup}.yaml"]).perform(context)
    perception_params = LaunchConfiguration("perception_params").perform(context)
    log_level = LaunchConfiguration("log_level")
    prefix = LaunchConfiguration("driver_joint_prefix").perform(context)

    planner_parameters = [planner_params]
    if prefix:
        planner_parameters.append({"driver_joint_prefix": prefix})
    planner = Node(
        package="vistamp_ros",
        executable="planner_node",
        name="planner_node",
        output="screen",
        emulate_tty=True,
        parameters=planner_parameters,
        arguments=["--ros-args", "--log-level", log_level],
    )
    perception = Node(
        package="vistamp_ros",
        executable="perception_node",
        name="perception_node",
        output="screen",
        emulate_tty=True,
        parameters=[perception_params] if perception_params else [],
        arguments=["--ros-args", "--log-level", log_level],
        condition=IfCondition(LaunchConfiguration("start_perception")),
    )
    return [planner, perception]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("setup", default_value="double_room",
                              description="double_room or ur5_cell: selects config/planner_<setup>.yaml"),
        DeclareLaunchArgument("planner_params", default_value="",
                              description="planner_node parameter file (overrides setup)"),
        DeclareLaunchArgument("perception_params", default_value="",
                              description="perception_node parameter file ('' = defaults)"),
        DeclareLaunchArgument("driver_joint_prefix", default_value="",
                              description="joint name prefix of the UR driver (its tf_prefix), e.g. ur_"),
        DeclareLaunchArgument("start_perception", default_value="true"),
        DeclareLaunchArgument("log_level", default_value="info"),
        OpaqueFunction(function=_nodes),
    ])
