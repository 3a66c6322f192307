"""
Launch drone_risk_node with a parameters file (ROS 2 installs with ros2launch).

    ros2 launch drone_risk_ros drone_risk.launch.py params_file:=my.yaml use_sim_time:=true
    ros2 launch drone_risk_ros drone_risk.launch.py tracks:=/detection/drone_tracks

The scenario file is a parameter of the node: set ``scenario`` in the parameters file. Topics
and parameters are described in docs/node.md.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    """Start the node; arguments: params_file, use_sim_time, namespace, tracks."""
    default_params = os.path.join(get_package_share_directory('drone_risk_ros'), 'config',
                                  'drone_risk_node.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='ROS parameters file of the node'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='follow /clock (e.g. with ros2 bag play --clock)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node and its topics'),
        DeclareLaunchArgument('tracks', default_value='tracks',
                              description="the detection stack's track topic "
                                          '(nav_msgs/Odometry, child_frame_id = track id)'),
        Node(
            package='drone_risk_ros',
            executable='drone_risk_node',
            name='drone_risk',
            namespace=LaunchConfiguration('namespace'),
            output='screen',
            remappings=[('tracks', LaunchConfiguration('tracks'))],
            parameters=[
                LaunchConfiguration('params_file'),
                {'use_sim_time': ParameterValue(LaunchConfiguration('use_sim_time'),
                                                value_type=bool)},
            ],
        ),
    ])
