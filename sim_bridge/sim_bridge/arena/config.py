"""Configuration and per-step output of the arena (plain data, no PyBullet)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np

from swarm_pso_node.learning.experiment import PARAMETERS, check_config
from swarm_pso_node.learning.robot_profile import RobotProfile

__all__ = ['ArenaConfig', 'Readings', 'HETEROGENEITY_MODES', 'IR_BACKENDS',
           'MIN_SUBSTEP_DT', 'MAX_SUBSTEP_DT']

HETEROGENEITY_MODES = PARAMETERS['arena']['heterogeneity'].choices
# 'analytic': exact 2-D ray/wall and ray/disc intersections in numpy (fast, default);
# 'bullet': one pybullet rayTestBatch of all rays (the reference implementation).
IR_BACKENDS = ('analytic', 'bullet')
# Physics substep bounds: below 1 ms the step cost explodes for no accuracy gain; above
# 1/60 s a robot at full speed moves > 4 mm per substep and the heading used for the
# body velocity lags the arc noticeably (0.1 rad per substep for a spinning Khepera).
MIN_SUBSTEP_DT = 1.0 / 1000.0
MAX_SUBSTEP_DT = 1.0 / 60.0


@dataclass
class ArenaConfig:
    """Everything that defines one simulated arena; `validate()` raises ValueError."""

    n_robots: int = 4
    profile: str | RobotProfile = 'khepera3'
    side: float = 1.0                # square arena side, metres, 0.4 .. 20
    control_period: float = 0.128    # s
    substeps: int = 8                # physics substeps per control period
    sensor_noise: float | None = None    # None -> profile.ir_noise
    wheel_slip: float | None = None      # None -> profile.wheel_slip
    heterogeneity: str = 'none'      # 'none' | 'offset' | 'scale' (Pugh 2009)
    heterogeneity_sigma: float = 0.0
    rab_range: float = 0.8           # range-and-bearing radius (aggregation task)
    rab_range_noise: float = 0.10    # relative std of the range
    rab_bearing_noise: float = 0.1   # std of the bearing, rad
    scatter_every: int = 0           # re-place all robots at random every this many steps
                                     # (0: never; Pugh 2006 Sec. 6.1: before every run)
    seed: int = 0
    ir_backend: str = 'analytic'     # 'analytic' | 'bullet' (see IR_BACKENDS)

    @property
    def substep_dt(self) -> float:
        """Physics time step in seconds."""
        return self.control_period / self.substeps

    def validate(self) -> None:
        """Check every field; raise ValueError naming the field and the allowed range."""
        def number(name: str, lo: float, hi: float, *, lo_open: bool = False,
                   allow_none: bool = False) -> None:
            value = getattr(self, name)
            if value is None and allow_none:
                return
            if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
                raise ValueError(f'ArenaConfig.{name} must be a finite number, got {value!r}')
            if value < lo or (lo_open and value == lo) or value > hi:
                bracket = '(' if lo_open else '['
                raise ValueError(f'ArenaConfig.{name} must be in {bracket}{lo}, {hi}], '
                                 f'got {value!r}')

        def integer(name: str, lo: int, hi: int) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Integral):
                raise ValueError(f'ArenaConfig.{name} must be an integer, got {value!r}')
            if not lo <= value <= hi:
                raise ValueError(f'ArenaConfig.{name} must be in [{lo}, {hi}], got {value!r}')

        # The experiment keys among the fields: the schema's one rule for each.
        check_config(self, 'arena', {'n_robots': 'robots', 'seed': 'seed'}, skip=('profile',))
        if not isinstance(self.profile, (str, RobotProfile)) or self.profile == '':
            raise ValueError('ArenaConfig.profile must be a profile name, a YAML path or a '
                             f'RobotProfile, got {self.profile!r}')
        dt = self.substep_dt
        if not MIN_SUBSTEP_DT - 1e-12 <= dt <= MAX_SUBSTEP_DT + 1e-12:
            raise ValueError(
                f'ArenaConfig: physics substep control_period / substeps = '
                f'{self.control_period} / {self.substeps} = {dt * 1000:.3f} ms is outside '
                f'[{MIN_SUBSTEP_DT * 1000:.3f}, {MAX_SUBSTEP_DT * 1000:.3f}] ms; choose substeps '
                f'in [{math.ceil(self.control_period / MAX_SUBSTEP_DT - 1e-9)}, '
                f'{math.floor(self.control_period / MIN_SUBSTEP_DT + 1e-9)}]')
        number('rab_range', 0.0, 1000.0, lo_open=True)
        number('rab_range_noise', 0.0, 10.0)
        number('rab_bearing_noise', 0.0, 10.0)
        integer('scatter_every', 0, 2**31 - 1)
        if self.ir_backend not in IR_BACKENDS:
            raise ValueError(f'ArenaConfig.ir_backend must be one of {IR_BACKENDS}, '
                             f'got {self.ir_backend!r}')


@dataclass
class Readings:
    """What the arena reports at one instant (arrays are fresh copies, safe to keep)."""

    time: float                      # simulated seconds since reset
    step: int                        # control steps since reset
    proximity: np.ndarray            # (N, S) measured activations in [0, 1]
    true_proximity: np.ndarray       # (N, S) noiseless, unbiased activations (fitness)
    poses: np.ndarray                # (N, 3) x, y, theta; arena frame, origin at the centre
