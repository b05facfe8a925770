"""A simulated swarm with `ros2 launch` (hosts with ROS 2 installed, e.g. the Docker image).

    python3 -m swarm_bringup.run prepare --out /runs/current --config configs/smoke.yaml --robots 4
    ros2 launch swarm_bringup sim.launch.py run_dir:=/runs/current robots:=4

The processes and their arguments come from swarm_bringup/bringup.py, the one
process description that run_swarm.sh and the compose files use (resume:=auto and
use_sim_time:=true for every learner). ``ros2 launch`` restarts nothing: its respawn also
restarts a learner that finished (exit 0); use compose for restart policies.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch_ros.actions import Node

from swarm_bringup import bringup


def _nodes(context, *args, **kwargs):
    run_dir = context.launch_configurations['run_dir']
    robots = int(context.launch_configurations['robots'])
    return [Node(package=p.package, executable=p.executable, name=None,
                 ros_arguments=p.ros_arguments(), output='screen')
            for p in bringup.sim_swarm(run_dir, robots)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('run_dir', default_value=bringup.CONTAINER_RUN_DIR,
                              description='prepared run folder (params/, checkpoints/)'),
        DeclareLaunchArgument('robots', default_value=str(bringup.COMPOSE_ROBOTS),
                              description='number of robots (as prepared)'),
        OpaqueFunction(function=_nodes),
    ])
