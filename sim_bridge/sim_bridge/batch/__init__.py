"""The batch engine: many runs' arenas and robots advanced in one vectorised step.

ROS-free and PyBullet-free in its step (numpy only); see `runner.run_batch`.
"""
from .cycle import BatchCycle
from .runner import BatchResult, check_supported, run_batch
from .world import ArenaSpec, BatchWorld

__all__ = ['ArenaSpec', 'BatchCycle', 'BatchResult', 'BatchWorld', 'check_supported', 'run_batch']
