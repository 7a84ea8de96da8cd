"""Launch the mgt_twin closed loop: plant, IRB speed controller, fuel controller, sensor noise.

    ros2 launch mgt_twin mgt_twin.launch.py [params_file:=/path/to/nodes.yaml] [use_sim_time:=true]

Parameters default to the installed ``share/mgt_twin/config/nodes.yaml``.  Remember that every
process that starts rclpy needs ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and its own
``ROS_DOMAIN_ID`` in this project; set them in the environment before launching.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'mgt_twin'
EXECUTABLES = (
    'plant_node',
    'irb_speed_controller_node',
    'fuel_controller_node',
    'sensor_noise_node',
)


def generate_launch_description():
    default_params = os.path.join(
        get_package_share_directory(PACKAGE), 'config', 'nodes.yaml')

    params_file = LaunchConfiguration('params_file')
    use_sim_time = LaunchConfiguration('use_sim_time')

    actions = [
        DeclareLaunchArgument(
            'params_file', default_value=default_params,
            description='ROS 2 parameter file for the mgt_twin nodes'),
        DeclareLaunchArgument(
            'use_sim_time', default_value='false',
            description='Use /clock (rosgraph_msgs/Clock) instead of wall time'),
    ]
    for executable in EXECUTABLES:
        actions.append(Node(
            package=PACKAGE,
            executable=executable,
            name=executable,
            output='screen',
            emulate_tty=True,
            parameters=[
                params_file,
                {'use_sim_time': ParameterValue(use_sim_time, value_type=bool)},
            ],
        ))
    return LaunchDescription(actions)
