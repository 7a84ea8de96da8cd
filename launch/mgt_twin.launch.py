"""Launch the mgt_twin closed loop: plant, IRB speed controller, fuel controller, sensor noise.

    ros2 launch mgt_twin mgt_twin.launch.py [params_file:=/path/to/nodes.yaml]
        [namespace:=mgt] [use_sim_time:=true] [clock_rate:=10.0] [respawn:=true]

The mirror of ``mgt-twin launch``: the four nodes under the names their sections in the
parameter file use (``/**/plant``, ``/**/irb``, ``/**/fuel_controller``, ``/**/sensors``), in
the namespace ``namespace`` (default ``mgt``: the topics ``/mgt/measured/...``; every topic
of the nodes is relative, so a second twin in another namespace shares the domain without
cross-talk, like ``mgt-twin launch --namespace``).  With
``clock_rate`` > 0 the clock node (section ``clock``) also runs and drives /clock at that
many times real time, and the four nodes run on it (``use_sim_time`` true), like
``mgt-twin launch --clock-rate``.  Parameters default to the installed
``share/mgt_twin/config/nodes.yaml``.  ``respawn`` restarts a node that exits after
``RESPAWN_DELAY_S``, like ``mgt-twin launch --respawn``; unlike ``mgt-twin launch``, ros2 launch publishes no
``mgt_twin/launcher`` status, so the plant detects a lost node by its silent command
input only (after ``stale_timeout_s`` / ``fuel_timeout_s``) and cannot name it.  Every
process that starts rclpy needs
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and its own ``ROS_DOMAIN_ID`` in this
project; set them in the environment before launching.  Each node also sets
``FASTDDS_DEFAULT_PROFILES_FILE`` to the installed ``config/fastdds_localhost.xml`` unless it
is set (user data on UDP loopback, not shared memory: ``docs/ros.md``, *Transport*).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from launch import LaunchDescription

PACKAGE = 'mgt_twin'
# executable -> node name (the section of the parameter file; mgt_twin.ros.launcher.NODE_NAMES)
NODES = (
    ('plant_node', 'plant'),
    ('irb_speed_controller_node', 'irb'),
    ('fuel_controller_node', 'fuel_controller'),
    ('sensor_noise_node', 'sensors'),
)
CLOCK = ('clock_node', 'clock')
RESPAWN_DELAY_S = 1.0   # s before a node that exited is restarted (mgt-twin launch --respawn-delay default)


def _node(executable, name, params_file, overrides, **kwargs):
    """One mgt_twin node: the parameter file, then the launch arguments' overrides."""
    return Node(
        package=PACKAGE,
        executable=executable,
        name=name,
        output='screen',
        emulate_tty=True,
        namespace=LaunchConfiguration('namespace'),
        parameters=[params_file, overrides],
        respawn=PythonExpression(["'", LaunchConfiguration('respawn'), "'.lower() == 'true'"]),
        respawn_delay=RESPAWN_DELAY_S,   # a float in launch (no substitution)
        **kwargs,
    )


def generate_launch_description():
    default_params = os.path.join(
        get_package_share_directory(PACKAGE), 'config', 'nodes.yaml')

    params_file = LaunchConfiguration('params_file')
    use_sim_time = LaunchConfiguration('use_sim_time')
    clock_rate = LaunchConfiguration('clock_rate')
    with_clock = PythonExpression(['float(', clock_rate, ') > 0.0'])
    sim_time = PythonExpression(["'", use_sim_time, "'.lower() == 'true' or float(", clock_rate, ') > 0.0'])

    actions = [
        DeclareLaunchArgument(
            'params_file', default_value=default_params,
            description='ROS 2 parameter file for the mgt_twin nodes'),
        DeclareLaunchArgument(
            'namespace', default_value='mgt',
            description='ROS namespace of the twin: its topics resolve under it (/mgt/measured/...)'),
        DeclareLaunchArgument(
            'use_sim_time', default_value='false',
            description='Use /clock (rosgraph_msgs/Clock) instead of wall time'),
        DeclareLaunchArgument(
            'respawn', default_value='false',
            description='Restart a node that exits (mgt-twin launch --respawn)'),
        DeclareLaunchArgument(
            'clock_rate', default_value='0.0',
            description='> 0: also start the clock node, driving /clock at this many times real time '
                        '(implies use_sim_time)'),
    ]
    for executable, name in NODES:
        actions.append(_node(executable, name, params_file,
                             {'use_sim_time': ParameterValue(sim_time, value_type=bool)}))
    actions.append(_node(*CLOCK, params_file, {'rate': ParameterValue(clock_rate, value_type=float)},
                         condition=IfCondition(with_clock)))
    return LaunchDescription(actions)
