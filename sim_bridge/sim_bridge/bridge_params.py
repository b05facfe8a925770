"""The sim bridge's parameters, ROS-free: which experiment keys it takes, its own ones,
and the params file the launcher writes for it.

Parameters that are experiment keys carry the key's own dotted name (``arena.side``,
``bridge.step_timeout``) and take default, meaning and range from the one schema
(``learning.schema.PARAMETERS``). A key the experiment leaves unset (null, e.g.
``arena.sensor_noise``: the profile's default) is left out of the params file and
declared without a value. The node (``bridge_node``) turns these into ROS declarations.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Optional, Sequence

from swarm_pso_node import auth
from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.schema import param

_NAME_RE = re.compile(r'[A-Za-z][A-Za-z0-9_]*\Z')

# The experiment keys the bridge is configured by.
EXPERIMENT_KEYS: tuple[str, ...] = (
    'robots', 'seed', 'auth', 'max_clock_skew_s',
    'arena.profile', 'arena.side', 'arena.control_period', 'arena.substeps',
    'arena.sensor_noise', 'arena.wheel_slip', 'arena.heterogeneity',
    'arena.heterogeneity_sigma', 'arena.scatter_s',
    'bridge.mode', 'bridge.real_time_factor', 'bridge.step_timeout', 'bridge.max_misses',
    'bridge.startup_timeout', 'bridge.start_paused',
)

# The bridge's own parameters: name -> (default, description, (low, high) or None).
# A default of None: a string array without a default (robot_names).
OWN: dict[str, tuple[Any, str, Optional[tuple[float, float]]]] = {
    'robot_names': (None, 'explicit robot names (namespaces); overrides robots', None),
    'max_steps': (0, 'exit 0 after this many steps (0: unlimited)', (0, 2**62)),
    'max_sim_time': (0.0, 'exit 0 at this simulated time in s (0: unlimited)', (0.0, 1e9)),
    'publish_rab': (False, 'publish /robot_<k>/range_bearing every step (the launcher sets '
                           'it for learning.task aggregation)', None),
    'raw_transport': (True, 'hot path on pre-serialised bytes (faster; false: message '
                            'objects)', None),
    'exits_file': ('', "file of 'robot_<k> <code>' lines, one per learner that has ended "
                       "(written by the launcher); those robots are not waited for ('': none)",
                   None),
    'keys_file': ('', "the bridge's own key file (keys/bridge.keys of the run folder, "
                      'swarm_pso_node/keyring.py format, mode 0600)', None),
}


schema = param                       # the schema's entry of a dotted key
experiment_value = experiment.value  # a dotted key's value in an experiment


def params_from_experiment(exp: dict[str, Any], **own: Any) -> dict[str, Any]:
    """The bridge's params file entries (dotted names) for a validated experiment, plus
    its own parameters given by keyword. Unset (null) keys are left out."""
    unknown = set(own) - set(OWN)
    if unknown:
        raise KeyError(f'not a sim bridge parameter: {", ".join(sorted(unknown))}')
    out = {k: experiment_value(exp, k) for k in EXPERIMENT_KEYS}
    out = {k: v for k, v in out.items() if v is not None}
    out.update(own)
    return out


def robot_names(names: Sequence[str], robots: int, robots_given: bool) -> tuple[str, ...]:
    """The robots' names: ``robot_names`` if given (checked), else robot_0..N-1.
    ValueError (one line, naming the parameter) on bad names or a disagreeing count."""
    names = tuple(names or ())
    if not names:
        return tuple(f'robot_{k}' for k in range(robots))
    bad = [n for n in names if not _NAME_RE.match(n)]
    if bad:
        raise ValueError(f'parameter robot_names: invalid name(s) {bad} (letters, '
                         'digits and _, starting with a letter)')
    if len(set(names)) != len(names):
        raise ValueError('parameter robot_names: names must be unique')
    if not 1 <= len(names) <= 200:
        raise ValueError('parameter robot_names: 1 to 200 names')
    if robots_given and robots != len(names):
        raise ValueError(f'parameters robots ({robots}) and robot_names '
                         f'({len(names)} names) disagree')
    return names


@dataclass(frozen=True)
class BridgeConfig:
    """The bridge parameters, read once at start (meanings: the schema and ``OWN``)."""

    robots: int
    robot_names: tuple[str, ...]
    profile: str
    arena_side: float
    control_period: float
    substeps: int
    sensor_noise: Optional[float]      # None: profile default
    wheel_slip: Optional[float]        # None: profile default
    heterogeneity: str
    heterogeneity_sigma: float
    seed: int
    mode: str
    real_time_factor: float
    step_timeout: float
    max_misses: int
    startup_timeout: float
    max_steps: int
    max_sim_time: float
    publish_rab: bool
    raw_transport: bool
    start_paused: bool = False
    scatter_s: float = 0.0
    exits_file: str = ''
    auth: bool = True
    keys_file: str = ''
    max_clock_skew_s: float = 30.0

    @property
    def period_ns(self) -> int:
        return int(round(self.control_period * 1e9))

    @property
    def scatter_every(self) -> int:
        """``arena.scatter_s`` in control steps, as the learners count it."""
        return experiment.scatter_steps({'arena': {'scatter_s': self.scatter_s,
                                                   'control_period': self.control_period}})

    @classmethod
    def from_values(cls, v: dict[str, Any], names: tuple[str, ...]) -> 'BridgeConfig':
        """From {parameter name: value} (experiment keys already checked by the schema)."""
        return cls(
            robots=len(names), robot_names=names, profile=v['arena.profile'],
            arena_side=v['arena.side'], control_period=v['arena.control_period'],
            substeps=v['arena.substeps'], sensor_noise=v['arena.sensor_noise'],
            wheel_slip=v['arena.wheel_slip'], heterogeneity=v['arena.heterogeneity'],
            heterogeneity_sigma=v['arena.heterogeneity_sigma'], seed=v['seed'],
            mode=v['bridge.mode'], real_time_factor=v['bridge.real_time_factor'],
            step_timeout=v['bridge.step_timeout'], max_misses=v['bridge.max_misses'],
            startup_timeout=v['bridge.startup_timeout'], max_steps=v['max_steps'],
            max_sim_time=v['max_sim_time'], publish_rab=v['publish_rab'],
            raw_transport=v['raw_transport'], start_paused=v['bridge.start_paused'],
            scatter_s=v['arena.scatter_s'], exits_file=v['exits_file'], auth=v['auth'],
            keys_file=v['keys_file'], max_clock_skew_s=v['max_clock_skew_s'])

    def keyring(self) -> Optional[auth.Keyring]:
        """The bridge's own keys (owner ``bridge``: every robot's link key and public key);
        None with ``auth`` off. ValueError (one line) for another process's file or a
        missing key."""
        try:
            ring = auth.load_own(self.keys_file, 'bridge', self.auth)
            if ring is not None:
                auth.need(ring, links=self.robot_names, public=self.robot_names, signing=True)
        except auth.KeysError as exc:
            raise ValueError(str(exc)) from None
        return ring

    def command_keys(self, ring: Optional[auth.Keyring] = None) -> Optional[list[bytes]]:
        """Each robot's link key (in ``robot_names`` order) to check its commands with;
        None with ``auth`` off. ValueError (one line) when a key cannot be had."""
        ring = ring if ring is not None else self.keyring()
        return None if ring is None else [ring.link(n) for n in self.robot_names]

    def status_signer(self, ring: Optional[auth.Keyring]) -> Optional[auth.Signer]:
        """The signer of /bridge/status (the bridge's Ed25519 key); None: auth off."""
        return None if ring is None else auth.Signer(ring.signing_key(), auth.BRIDGE_STATUS)

    def status_verifier(self, ring: Optional[auth.Keyring]) -> Optional[auth.Verifier]:
        """The checker of the learners' signed status (their public keys); None: auth off."""
        if ring is None:
            return None
        return auth.status_verifier(ring, self.robot_names,
                                    auth.max_ahead_ns(self.max_clock_skew_s))

    def arena_config(self) -> Any:
        """The arena of these parameters, by the one experiment-to-arena adapter."""
        from sim_bridge.arena.config import arena_config
        arena = {'profile': self.profile, 'side': self.arena_side,
                 'control_period': self.control_period, 'substeps': self.substeps,
                 'sensor_noise': self.sensor_noise, 'wheel_slip': self.wheel_slip,
                 'heterogeneity': self.heterogeneity,
                 'heterogeneity_sigma': self.heterogeneity_sigma, 'scatter_s': self.scatter_s}
        return arena_config({'robots': self.robots, 'seed': self.seed, 'arena': arena})
