"""ROS-free PyBullet arena for swarm obstacle avoidance and aggregation.

Never imports rclpy or message packages: the bridge node and the in-process runner
adapt it. See `arena.py` for the physics and sensor model. The names below are loaded on
first use, so that the PyBullet-free modules (``bridge_params``, ``lockstep``) can be
imported without PyBullet (the launcher's ``prepare`` does; PyBullet prints to stdout).
"""
from __future__ import annotations

from typing import Any

__all__ = ['Arena', 'ArenaConfig', 'Readings', 'RobotProfile', 'load_profile', 'random_poses']
_WHERE = {'Arena': '.arena', 'ArenaConfig': '.arena', 'Readings': '.arena',
          'random_poses': '.arena', 'RobotProfile': 'swarm_pso_node.learning.robot_profile',
          'load_profile': 'swarm_pso_node.learning.robot_profile'}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    return getattr(importlib.import_module(_WHERE[name], __name__), name)
