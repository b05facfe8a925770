"""The simulation bridge: the PyBullet arena behind the topic contract (docs/architecture.md sections 4, 5).

The bridge runs without a namespace and owns simulated time:

=========================  =============================  =================================
name                       type                           meaning
=========================  =============================  =================================
``/clock``                 rosgraph_msgs/Clock            sim time, every control step
``/robot_<k>/proximity``   swarm_msgs/Proximity           IR readings of step s, stamp t_s
``/robot_<k>/cmd_vel``     geometry_msgs/TwistStamped     (subscribed) answer for stamp t_s
``/robot_<k>/range_bearing``  swarm_msgs/RangeBearing     only with ``publish_rab``
``/tracking/poses``        swarm_msgs/TrackedPoses        all poses, every step, frame arena
``/bridge/status``         swarm_msgs/BridgeStatus        ~2 Hz wall and on changes
``/bridge/reset``          std_srvs/Trigger               new random poses (see below)
``/bridge/pause``          std_srvs/SetBool               true pauses, false resumes
=========================  =============================  =================================

Lockstep (default): publish the readings of step s, wait until every *live* robot has
answered with a cmd_vel stamped t_s, apply the commands, step the physics, publish
step s + 1. Rules (the "why" is in the code):

* Time is exact: t_s = s * control_period in integer nanoseconds, so stamps echoed by
  learners compare bit for bit.
* A live robot that has not answered within ``step_timeout`` wall seconds is **stopped**
  for that step (wheels 0: a silent controller must not keep driving) and gets a miss;
  after ``max_misses`` consecutive misses it is *stale* and no longer waited for. Any
  answer (even one for an older step) makes it live again.
* Readings are re-sent to robots that have not answered after a fraction of the timeout
  (a late subscriber or a lost sample would otherwise cost a whole timeout).
* Start-up: step 0 is published (and re-sent) until every robot answered or
  ``startup_timeout`` passed; robots missing then start stale.
* With no live robot at all the bridge still steps, one step per ``step_timeout``, so a
  swarm that died does not burn the CPU while it waits for someone to come back.
* A robot whose learner has left is not waited for at all (no misses, no start-up
  timeout): either its ``cmd_vel`` publisher, seen before, is gone from the ROS graph, or
  the launcher listed it in ``exits_file`` (one ``robot_<k> <exit code>`` line per learner
  that ended; it catches learners that fail before they are ever seen). Checked every
  ``DEPARTURE_POLL_S``; an answer makes it live again, as after a miss.
* ``/bridge/reset``: new random poses for the same robots; the step counter and the sim
  time continue (stamps and /clock never go backwards) and the reset readings are
  published as the next step.
* ``/bridge/pause``: no stepping and no /clock while paused; answers are still taken.

Free run (``mode: free_run``): steps at ``real_time_factor`` x real time (0: as fast as
possible) with each robot's latest command, whatever its stamp; a command older than
``step_timeout`` wall seconds is replaced by a stop (watchdog), and a robot silent for
``max_misses * step_timeout`` is reported stale.

Performance (docs/architecture.md section 10): no executor. The hot path is a ``WaitLoop`` over the cmd_vel
subscriptions only; the services (reset, pause and the parameter services) have a wait
set of their own, polled every ``SERVICE_POLL_S`` wall seconds. By default
(``raw_transport``) the bridge publishes pre-serialised CDR bytes patched in place each
step (one numpy scatter for all robots) and reads stamp and twist of cmd_vel straight
from the received bytes (measured here: +25-30 % RTF at 4-10 robots over message
objects). Parameters are read once: runtime changes are rejected.

Commands are accepted only from the robot's own learner (``auth``, default on): with the
run's ``keys_file`` a cmd_vel must carry in ``header.frame_id`` the tag of its stamp and
twist under the robot's key (``swarm_pso_node/auth.py``); others are dropped and counted
(``unauthenticated_commands``). Non-finite or out-of-range twists (wheel speeds beyond
full speed) are dropped too (``invalid_commands``), never clipped into a full-speed command.

At exit (``max_steps`` / ``max_sim_time`` reached, SIGINT or SIGTERM) one JSON line
``{"event": "bridge_summary", ...}`` goes to stdout (logs go to stderr).
"""
from __future__ import annotations

import array
import json
import math
import re
import struct
import sys
import time
from dataclasses import dataclass
from functools import partial
from typing import Any, Callable, Optional, Sequence

import numpy as np
from swarm_pso_node.ros.cdr import CDR_LE, parse_twist_stamped
from swarm_pso_node.ros.node_main import run_node
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger
from swarm_msgs.msg import BridgeStatus, Proximity, RangeBearing, RobotPose2D, TrackedPoses

from swarm_pso_node import auth
from swarm_pso_node.learning import experiment
from swarm_pso_node.ros.params import descriptor_fields, float_range, integer_range
from swarm_pso_node.learning.drive import command_valid, twist_to_wheels
from swarm_pso_node.ros.qos import CLOCK_QOS, COMMAND_QOS, SENSOR_QOS, STATUS_QOS, TRACKING_QOS
from swarm_pso_node.ros.waitloop import WaitLoop

from sim_bridge.arena import Arena, ArenaConfig, Readings

NODE_NAME = 'sim_bridge'
MODES = ('lockstep', 'free_run')
HETEROGENEITY = ('none', 'offset', 'scale')
STATUS_PERIOD_S = 0.5          # ~2 Hz wall
RESEND_FRACTION = 0.2          # re-send readings after this fraction of step_timeout
STARTUP_RESEND_S = 0.25        # re-send step 0 this often while robots are starting
SERVICE_POLL_S = 0.02          # services are served at least this often (wall)
DEPARTURE_POLL_S = 0.25        # look for learners that have left this often (wall)
_NAME_RE = re.compile(r'[A-Za-z][A-Za-z0-9_]*\Z')


class ConfigError(ValueError):
    """An invalid parameter or parameter combination (exit code 2)."""


# --------------------------------------------------------------------------- config
@dataclass(frozen=True)
class BridgeConfig:
    """The bridge parameters, read once at start (see ``_PARAMETERS`` for meanings)."""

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
    scatter_every: int = 0
    exits_file: str = ''
    auth: bool = True
    keys_file: str = ''

    @property
    def period_ns(self) -> int:
        return int(round(self.control_period * 1e9))

    def arena_config(self) -> ArenaConfig:
        return ArenaConfig(n_robots=self.robots, profile=self.profile, side=self.arena_side,
                           control_period=self.control_period, substeps=self.substeps,
                           sensor_noise=self.sensor_noise, wheel_slip=self.wheel_slip,
                           heterogeneity=self.heterogeneity,
                           heterogeneity_sigma=self.heterogeneity_sigma, seed=self.seed,
                           scatter_every=self.scatter_every)


def _schema(section: str, name: str, default: Any = None) -> tuple[Any, str, dict[str, Any]]:
    """A bridge parameter that is an experiment key: its meaning and range come from the
    one schema (``learning.experiment.PARAMETERS``); only the bridge's default may differ."""
    p = experiment.PARAMETERS[section][name]
    fields = descriptor_fields(p)
    return (p.default if default is None else default), fields.pop('description'), fields


# name -> (default, description, range or constraint text, descriptor extras).
# A default of a Parameter.Type means "optional, no default".
_PARAMETERS: dict[str, tuple[Any, str, dict[str, Any]]] = {
    'robots': _schema('', 'robots'),                   # (ignored if robot_names is set)
    'robot_names': (Parameter.Type.STRING_ARRAY,
                    'explicit robot names (namespaces); overrides robots', {}),
    'profile': _schema('arena', 'profile'),
    'arena_side': _schema('arena', 'side'),
    'control_period': _schema('arena', 'control_period'),
    'substeps': _schema('arena', 'substeps'),
    'sensor_noise': (-1.0, 'IR noise std (< 0: profile default)', float_range(-1.0, 1.0)),
    'wheel_slip': (-1.0, 'relative wheel slip std (< 0: profile default)', float_range(-1.0, 1.0)),
    'heterogeneity': _schema('arena', 'heterogeneity'),
    'heterogeneity_sigma': _schema('arena', 'heterogeneity_sigma'),
    'seed': _schema('', 'seed', default=0),
    'mode': _schema('bridge', 'mode'),
    'real_time_factor': _schema('bridge', 'real_time_factor'),
    'step_timeout': _schema('bridge', 'step_timeout'),
    'max_misses': _schema('bridge', 'max_misses'),
    'startup_timeout': _schema('bridge', 'startup_timeout'),
    'max_steps': (0, 'exit 0 after this many steps (0: unlimited)', integer_range(0, 2**62)),
    'max_sim_time': (0.0, 'exit 0 at this simulated time in s (0: unlimited)',
                     float_range(0.0, 1e9)),
    'publish_rab': (False, 'publish /robot_<k>/range_bearing every step', {}),
    'scatter_every': (0, 're-place all robots at random every this many steps (0: never)',
                      integer_range(0, 2**31 - 1)),
    'start_paused': _schema('bridge', 'start_paused'),
    'raw_transport': (True, 'hot path on pre-serialised bytes (faster; false: message '
                            'objects)', {}),
    'exits_file': ('', "file of 'robot_<k> <code>' lines, one per learner that has ended "
                       "(written by the launcher); those robots are not waited for ('': none)",
                   {}),
    'auth': (True, 'accept only cmd_vel tagged with the robot\'s key from keys_file '
                   '(false: unauthenticated, only when asked for)', {}),
    'keys_file': ('', 'per-robot keys (swarm_pso_node/auth.py format, mode 0600)', {}),
}


# --------------------------------------------------------------------- raw (CDR) codecs
def _find(data: bytes, needle: bytes, what: str) -> int:
    at = data.find(needle)
    if at < 0 or data.find(needle, at + 1) >= 0:
        raise RuntimeError(f'cannot locate {what} in the serialised template')
    return at


class _RawProximity:
    """All robots' Proximity messages as one pre-serialised buffer, patched in place.

    The layout of each message is fixed (names and sensor count never change), so the
    byte offsets of stamp, step, values and true_values are found once by serialising a
    template with sentinel values; a step is then a few vectorised numpy writes.
    """

    def __init__(self, names: Sequence[str], frames: Sequence[str], n_sensors: int) -> None:
        s = n_sensors
        parts: list[bytes] = []
        stamp_at, step_at, values_at, true_at = [], [], [], []
        base = 0
        for name, frame in zip(names, frames):
            msg = Proximity()
            msg.header.frame_id = frame
            msg.header.stamp.sec = 0x1A2B3C4D
            msg.header.stamp.nanosec = 0x5E6F7081
            msg.robot = name
            msg.step = 0x0123456789ABCDEF
            msg.values = array.array('d', (1.0e300 + i * 1e286 for i in range(s)))
            msg.true_values = array.array('d', (-1.0e300 - i * 1e286 for i in range(s)))
            data = bytes(serialize_message(msg))
            if data[:4] != CDR_LE:
                raise RuntimeError('serialised Proximity is not little-endian CDR')
            stamp_at.append(base + _find(data, struct.pack('<iI', 0x1A2B3C4D, 0x5E6F7081),
                                         'stamp'))
            step_at.append(base + _find(data, struct.pack('<Q', 0x0123456789ABCDEF), 'step'))
            values_at.append(base + _find(data, struct.pack('<d', 1.0e300), 'values'))
            true_at.append(base + _find(data, struct.pack('<d', -1.0e300), 'true_values'))
            parts.append(data)
            base += len(data)
        self.buf = bytearray(b''.join(parts))
        self._u8 = np.frombuffer(self.buf, dtype=np.uint8)
        bounds = np.cumsum([0] + [len(p) for p in parts])
        self.slices = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self._mv = memoryview(self.buf)
        self._stamp_idx = np.asarray(stamp_at)[:, None] + np.arange(8)
        self._step_idx = np.asarray(step_at)[:, None] + np.arange(8)
        self._values_idx = np.asarray(values_at)[:, None] + np.arange(8 * s)
        self._true_idx = np.asarray(true_at)[:, None] + np.arange(8 * s)
        self.n = len(parts)
        self.s = s

    def fill(self, stamp: bytes, step: int, values: np.ndarray, true: np.ndarray) -> None:
        """Patch all messages: stamp (8 bytes, sec+nanosec LE), step, (N, S) arrays."""
        u8 = self._u8
        u8[self._stamp_idx] = np.frombuffer(stamp, dtype=np.uint8)
        u8[self._step_idx] = np.frombuffer(struct.pack('<Q', step), dtype=np.uint8)
        u8[self._values_idx] = np.ascontiguousarray(values, dtype='<f8').view(
            np.uint8).reshape(self.n, 8 * self.s)
        u8[self._true_idx] = np.ascontiguousarray(true, dtype='<f8').view(
            np.uint8).reshape(self.n, 8 * self.s)

    def message(self, k: int) -> bytes:
        a, b = self.slices[k]
        return bytes(self._mv[a:b])


class _RawPoses:
    """The TrackedPoses message as a pre-serialised buffer (fixed names, N poses)."""

    def __init__(self, names: Sequence[str], frame: str) -> None:
        msg = TrackedPoses()
        msg.header.frame_id = frame
        msg.header.stamp.sec = 0x1A2B3C4D
        msg.header.stamp.nanosec = 0x5E6F7081
        sentinels = [1.0e300 + k * 1e290 for k in range(len(names))]
        msg.poses = [RobotPose2D(name=n, x=v, y=0.0, theta=0.0)
                     for n, v in zip(names, sentinels)]
        data = bytes(serialize_message(msg))
        if data[:4] != CDR_LE:
            raise RuntimeError('serialised TrackedPoses is not little-endian CDR')
        self._stamp_at = _find(data, struct.pack('<iI', 0x1A2B3C4D, 0x5E6F7081), 'stamp')
        pose_at = [_find(data, struct.pack('<d', v), 'pose') for v in sentinels]
        self.buf = bytearray(data)
        self._u8 = np.frombuffer(self.buf, dtype=np.uint8)
        self._pose_idx = np.asarray(pose_at)[:, None] + np.arange(24)   # x, y, theta

    def fill(self, stamp: bytes, poses: np.ndarray) -> bytes:
        """Serialised message for an (N, 3) pose array."""
        self._u8[self._stamp_at:self._stamp_at + 8] = np.frombuffer(stamp, dtype=np.uint8)
        self._u8[self._pose_idx] = np.ascontiguousarray(poses, dtype='<f8').view(
            np.uint8).reshape(-1, 24)
        return bytes(self.buf)


_STAMP = struct.Struct('<iI')


# --------------------------------------------------------------------------- the node
class SimBridge(Node):
    """Steps the PyBullet arena and serves the per-robot topics (module docstring)."""

    def __init__(self, *, context: Any = None) -> None:
        super().__init__(NODE_NAME, context=context)
        self.cfg = self._read_parameters()
        cfg = self.cfg
        try:
            arena_cfg = cfg.arena_config()
            arena_cfg.validate()
            self.arena = Arena(arena_cfg)
        except (ValueError, FileNotFoundError, OSError) as exc:
            raise ConfigError(str(exc)) from None
        self.profile = self.arena.profile
        self.names: list[str] = list(cfg.robot_names)
        self.n = len(self.names)
        self.n_sensors = self.profile.n_sensors
        self.frames = [f'{name}/base_link' for name in self.names]
        self._keys: list[bytes] | None = None
        if cfg.auth:
            if not cfg.keys_file:
                raise ConfigError('auth is on but no keys_file is given (the launcher writes '
                                  'keys.txt into the run folder); set keys_file, or '
                                  'auth:=false to accept unauthenticated commands')
            try:
                keys = auth.load_keys_file(cfg.keys_file)
            except auth.KeysError as exc:
                raise ConfigError(str(exc)) from None
            missing = [n for n in self.names if n not in keys]
            if missing:
                raise ConfigError(f'keys file {cfg.keys_file}: no key for {", ".join(missing[:3])}')
            self._keys = [keys[n] for n in self.names]

        # -------- publishers, subscriptions, services (the loop takes everything)
        self.loop = WaitLoop(self)
        # Absolute: rclpy's TimeSource listens on /clock whatever the namespace.
        self.clock_pub = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self.poses_pub = self.create_publisher(TrackedPoses, 'tracking/poses', TRACKING_QOS)
        self.status_pub = self.create_publisher(BridgeStatus, 'bridge/status', STATUS_QOS)
        self.prox_pubs = [self.create_publisher(Proximity, f'{name}/proximity', SENSOR_QOS)
                          for name in self.names]
        self.rab_pubs = ([self.create_publisher(RangeBearing, f'{name}/range_bearing',
                                                SENSOR_QOS) for name in self.names]
                         if cfg.publish_rab else [])
        self._rab_msgs: list[RangeBearing] = []
        noop: Callable[[Any], None] = lambda _msg: None  # noqa: E731 (the loop takes them)
        for k, name in enumerate(self.names):
            sub = self.create_subscription(TwistStamped, f'{name}/cmd_vel', noop, COMMAND_QOS,
                                           raw=cfg.raw_transport)
            handler = self._on_cmd_raw if cfg.raw_transport else self._on_cmd_msg
            self.loop.add(sub, partial(handler, k))
        self.create_service(Trigger, 'bridge/reset', self._on_reset)
        self.create_service(SetBool, 'bridge/pause', self._on_pause)
        # Services get a wait set of their own, polled every SERVICE_POLL_S: in the hot
        # wait set their 8 entities (with the parameter services) would be attached and
        # detached on every wake-up, for requests that come a few times per run.
        self.srv_loop = WaitLoop(self)
        for srv in self.services:
            self.srv_loop.add_service(srv)

        # -------- pre-built outgoing messages (filled, never reallocated, per step)
        if cfg.raw_transport:
            self._raw_prox = _RawProximity(self.names, self.frames, self.n_sensors)
            self._raw_poses = _RawPoses(self.names, 'arena')
        else:
            self._prox_msgs = []
            for name, frame in zip(self.names, self.frames):
                m = Proximity()
                m.robot = name
                m.header.frame_id = frame
                self._prox_msgs.append(m)
            self._poses_msg = TrackedPoses()
            self._poses_msg.header.frame_id = 'arena'
            self._poses_msg.poses = [RobotPose2D(name=name) for name in self.names]
        self._clock_msg = Clock()
        self._status_msg = BridgeStatus()
        self._status_msg.header.frame_id = 'arena'
        self._status_msg.mode = cfg.mode

        # -------- stepping state
        self.step = 0
        self._stamp = _STAMP.pack(0, 0)            # stamp of the current step, CDR bytes
        self._live = [True] * self.n
        self._answered = [False] * self.n
        self._misses = [0] * self.n
        self._pending = self.n                     # live robots that have not answered
        self._wheels = np.zeros((self.n, 2))
        self._last_cmd_wall = [-math.inf] * self.n  # free run watchdog
        self._max_speed = float(self.profile.max_speed)
        self._wheel_base = float(self.profile.wheel_base)
        self.timeouts = 0
        self.invalid_commands = 0
        self.unauthenticated_commands = 0
        self.departed = 0
        self._seen_pub = [False] * self.n          # a cmd_vel publisher was seen once
        self._exits_read = 0                       # bytes of exits_file already handled
        self._next_departure = 0.0
        self.paused = cfg.start_paused
        self._status_dirty = True
        self._deadline = 0.0
        self._next_step = 0.0
        self._resend_at = 0.0
        self._resend_every = 0.0
        self._startup = True
        self._readings: Optional[Readings] = None
        self._stopped = False
        # Timing (wall s) for the exit summary: where a step's time goes.
        self._t_start = time.monotonic()
        self._run_start_wall: Optional[float] = None
        self._run_start_step = 0
        self._run_start_cpu = 0.0
        self._paused_wall = 0.0
        self._paused_since: Optional[float] = time.monotonic() if cfg.start_paused else None
        self._t_arena = 0.0
        self._t_publish = 0.0
        self._steps_timed = 0
        self.add_on_set_parameters_callback(self._reject_changes)

        self._readings = self.arena.reset(seed=cfg.seed)
        self._publish_readings(self._readings)
        self.get_logger().info(
            f'{self.n} robot(s) ({self.profile.name}, {self.n_sensors} IR), arena '
            f'{cfg.arena_side} m, {cfg.mode}, control period {cfg.control_period} s x '
            f'{cfg.substeps} substeps, step_timeout {cfg.step_timeout} s, seed {cfg.seed}'
            f'{"" if cfg.raw_transport else ", message objects"}')

    # ----------------------------------------------------------------- parameters
    def _read_parameters(self) -> BridgeConfig:
        values: dict[str, Any] = {}
        for name, (default, description, extras) in _PARAMETERS.items():
            desc = ParameterDescriptor(description=description, read_only=True, **extras)
            try:
                param = self.declare_parameter(name, default, desc)
            except InvalidParameterTypeException:
                expected = ('string array' if isinstance(default, Parameter.Type) else
                            {bool: 'bool', int: 'integer', float: 'double (e.g. 2.0, not 2)',
                             str: 'string'}[type(default)])
                value = self._parameter_overrides[name].value
                raise ConfigError(f'parameter {name!r} = {value!r}: expected a '
                                  f'{expected}') from None
            except InvalidParameterValueException:
                rng = extras.get('integer_range') or extras.get('floating_point_range')
                value = self._parameter_overrides[name].value
                raise ConfigError(f'parameter {name!r} = {value!r} is out of range '
                                  f'[{rng[0].from_value}, {rng[0].to_value}]') from None
            except ParameterException as exc:
                raise ConfigError(f'parameter {name!r}: {exc}') from None
            values[name] = param.value
        unknown = sorted(set(self._parameter_overrides) - set(_PARAMETERS) - {'use_sim_time'}
                         - {n for n in self._parameter_overrides if n.startswith('qos_overrides.')})
        if unknown:
            raise ConfigError(f'unknown parameter(s) {", ".join(unknown)}; known: '
                              f'{", ".join(_PARAMETERS)}')
        # The bridge owns the clock: it must never wait on /clock itself (a shared
        # params file may set use_sim_time for every node).
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warning('use_sim_time ignored: the bridge publishes /clock')
            self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, False)])

        for name, choices in (('mode', MODES), ('heterogeneity', HETEROGENEITY)):
            if values[name] not in choices:
                raise ConfigError(f'parameter {name!r} = {values[name]!r} must be one of '
                                  f'{", ".join(choices)}')
        if not values['profile']:
            raise ConfigError("parameter 'profile' must not be empty")
        names = tuple(values['robot_names'] or ())
        if names:
            bad = [n for n in names if not _NAME_RE.match(n)]
            if bad:
                raise ConfigError(f'parameter robot_names: invalid name(s) {bad} (letters, '
                                  'digits and _, starting with a letter)')
            if len(set(names)) != len(names):
                raise ConfigError('parameter robot_names: names must be unique')
            if not 1 <= len(names) <= 200:
                raise ConfigError('parameter robot_names: 1 to 200 names')
            if 'robots' in self._parameter_overrides and values['robots'] != len(names):
                raise ConfigError(f"parameters robots ({values['robots']}) and robot_names "
                                  f'({len(names)} names) disagree')
        else:
            names = tuple(f'robot_{k}' for k in range(values['robots']))
        return BridgeConfig(
            robots=len(names), robot_names=names, profile=values['profile'],
            arena_side=values['arena_side'], control_period=values['control_period'],
            substeps=values['substeps'],
            sensor_noise=None if values['sensor_noise'] < 0 else values['sensor_noise'],
            wheel_slip=None if values['wheel_slip'] < 0 else values['wheel_slip'],
            heterogeneity=values['heterogeneity'],
            heterogeneity_sigma=values['heterogeneity_sigma'], seed=values['seed'],
            mode=values['mode'], real_time_factor=values['real_time_factor'],
            step_timeout=values['step_timeout'], max_misses=values['max_misses'],
            startup_timeout=values['startup_timeout'], max_steps=values['max_steps'],
            max_sim_time=values['max_sim_time'], publish_rab=values['publish_rab'],
            raw_transport=values['raw_transport'], start_paused=values['start_paused'],
            scatter_every=values['scatter_every'],
            exits_file=values['exits_file'], auth=values['auth'], keys_file=values['keys_file'])

    def _reject_changes(self, params: list[Parameter]) -> SetParametersResult:
        # Read once at start: a runtime change would silently not apply.
        return SetParametersResult(successful=False,
                                   reason='sim_bridge parameters are read once at start')

    # ------------------------------------------------------------------ commands
    def _on_cmd_raw(self, k: int, data: bytes) -> None:
        try:
            stamp, linear, angular, frame = parse_twist_stamped(data)
        except (ValueError, struct.error, TypeError, RuntimeError):
            self.invalid_commands += 1
            return
        self._on_cmd(k, stamp, linear, angular, frame)

    def _on_cmd_msg(self, k: int, msg: TwistStamped) -> None:
        st = msg.header.stamp
        self._on_cmd(k, _STAMP.pack(st.sec, st.nanosec), msg.twist.linear.x,
                     msg.twist.angular.z, msg.header.frame_id)

    def _on_cmd(self, k: int, stamp: bytes, linear: float, angular: float,
                frame: str | bytes) -> None:
        if not command_valid(linear, angular, self._max_speed, self._wheel_base):
            self.invalid_commands += 1
            return
        if self._keys is not None and not auth.command_ok(self._keys[k], frame, stamp,
                                                          linear, angular):
            self.unauthenticated_commands += 1
            return
        if self.cfg.mode == 'free_run':
            self._wheels[k] = twist_to_wheels(linear, angular, self._max_speed,
                                              self._wheel_base)
            self._last_cmd_wall[k] = time.monotonic()
            if not self._live[k]:
                self._live[k] = True
                self._status_dirty = True
            return
        if not self._live[k]:
            # Any answer shows the robot is back: wait for it again from now on.
            self._live[k] = True
            self._misses[k] = 0
            self._status_dirty = True
            if not self._startup:
                self.get_logger().info(f'{self.names[k]} answers again: live')
            if not self._answered[k]:
                self._pending += 1
        if stamp == self._stamp and not self._answered[k]:
            self._answered[k] = True
            self._pending -= 1
            self._misses[k] = 0
            self._wheels[k] = twist_to_wheels(linear, angular, self._max_speed,
                                              self._wheel_base)

    # ------------------------------------------------------------------ services
    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._readings = self.arena.reset()   # no seed: the streams go on, new poses
        self.step += 1
        self._publish_readings(self._readings)
        self._begin_wait(time.monotonic())
        self._status_dirty = True
        response.success = True
        response.message = f'arena reset: new poses at step {self.step} (t = {self.sim_time:.3f} s)'
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        now = time.monotonic()
        if request.data and not self.paused:
            self._paused_since = now
        elif not request.data and self.paused:
            if self._paused_since is not None:
                self._paused_wall += now - self._paused_since
            self._paused_since = None
            # A fresh timeout: nobody is penalised for the pause.
            self._deadline = now + self.cfg.step_timeout
            self._resend_at = now
            self._next_step = now
        self.paused = bool(request.data)
        self._status_dirty = True
        response.success = True
        response.message = (f'{"paused" if self.paused else "running"} at step {self.step} '
                            f'(t = {self.sim_time:.3f} s)')
        self.get_logger().info(response.message)
        return response

    # ---------------------------------------------------------------- publishing
    @property
    def sim_time(self) -> float:
        return self.step * self.cfg.period_ns * 1e-9

    def _publish_readings(self, readings: Readings) -> None:
        ns = self.step * self.cfg.period_ns
        sec, nsec = divmod(ns, 1_000_000_000)
        self._stamp = _STAMP.pack(sec, nsec)
        # Poses, clock and range and bearing first: a learner answering the proximity
        # reading then already has the poses (neighbourhoods), the time and the other
        # robots' range and bearing (aggregation; it waits for that one by stamp anyway).
        if self.rab_pubs:
            self._publish_rab(sec, nsec)
        if self.cfg.raw_transport:
            self.poses_pub.publish(self._raw_poses.fill(self._stamp, readings.poses))
            self.clock_pub.publish(CDR_LE + self._stamp)
            raw = self._raw_prox
            raw.fill(self._stamp, self.step, readings.proximity, readings.true_proximity)
            for k, pub in enumerate(self.prox_pubs):
                pub.publish(raw.message(k))
        else:
            pm = self._poses_msg
            pm.header.stamp.sec, pm.header.stamp.nanosec = sec, nsec
            for pose, (x, y, th) in zip(pm.poses, readings.poses.tolist()):
                pose.x, pose.y, pose.theta = x, y, th
            self.poses_pub.publish(pm)
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = sec, nsec
            self.clock_pub.publish(self._clock_msg)
            for k, (msg, pub) in enumerate(zip(self._prox_msgs, self.prox_pubs)):
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
                msg.step = self.step
                msg.values = readings.proximity[k]
                msg.true_values = readings.true_proximity[k]
                pub.publish(msg)

    def _publish_rab(self, sec: int, nsec: int) -> None:
        """One RangeBearing per robot; drawn once per step (kept for re-sends)."""
        self._rab_msgs = []
        for k, (idx, ranges, bearings) in enumerate(self.arena.range_and_bearing()):
            msg = RangeBearing()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
            msg.header.frame_id = self.frames[k]
            msg.robot = self.names[k]
            msg.names = [self.names[j] for j in idx]
            msg.ranges = np.asarray(ranges, dtype=float)
            msg.bearings = np.asarray(bearings, dtype=float)
            self._rab_msgs.append(msg)
            self.rab_pubs[k].publish(msg)

    def _resend_pending(self) -> None:
        """Re-send the current readings to live robots that have not answered."""
        for k in range(self.n):
            if self._live[k] and not self._answered[k]:
                if k < len(self._rab_msgs):
                    self.rab_pubs[k].publish(self._rab_msgs[k])
                if self.cfg.raw_transport:
                    self.prox_pubs[k].publish(self._raw_prox.message(k))
                else:
                    self.prox_pubs[k].publish(self._prox_msgs[k])

    def live_names(self) -> list[str]:
        return [n for n, live in zip(self.names, self._live) if live]

    def stale_names(self) -> list[str]:
        return [n for n, live in zip(self.names, self._live) if not live]

    def rtf(self, now: Optional[float] = None) -> float:
        if self._run_start_wall is None:
            return 0.0
        now = time.monotonic() if now is None else now
        paused = self._paused_wall + (now - self._paused_since if self._paused_since else 0.0)
        wall = now - self._run_start_wall - paused
        sim = (self.step - self._run_start_step) * self.cfg.period_ns * 1e-9
        return sim / wall if wall > 0 else 0.0

    def _publish_status(self, now: float) -> None:
        m = self._status_msg
        sec, nsec = divmod(self.step * self.cfg.period_ns, 1_000_000_000)
        m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        m.paused = self.paused
        m.step = self.step
        m.sim_time = self.sim_time
        m.real_time_factor = self.rtf(now)
        m.live_robots = self.live_names()
        m.stale_robots = self.stale_names()
        m.timeouts = self.timeouts
        m.invalid_commands = self.invalid_commands
        m.unauthenticated_commands = self.unauthenticated_commands
        m.departed = self.departed
        self.status_pub.publish(m)
        self._status_dirty = False

    # ---------------------------------------------------------------- departures
    def _departures(self) -> list[int]:
        """Robots whose learner has left since the last look (see the module docstring)."""
        gone = []
        for k, name in enumerate(self.names):
            if self.count_publishers(f'/{name}/cmd_vel') > 0:
                self._seen_pub[k] = True
            elif self._seen_pub[k]:
                self._seen_pub[k] = False
                gone.append(k)
        path = self.cfg.exits_file
        if path:
            try:
                with open(path, 'rb') as f:
                    f.seek(self._exits_read)
                    chunk = f.read()
            except OSError:
                chunk = b''
            # Whole lines only: the launcher may be half-way through writing one.
            cut = chunk.rfind(b'\n') + 1
            self._exits_read += cut
            for line in chunk[:cut].decode(errors='replace').splitlines():
                name = line.split()[0] if line.split() else ''
                if name in self.names and self.names.index(name) not in gone:
                    gone.append(self.names.index(name))
        return gone

    def _retire(self, now: float) -> None:
        """Stop waiting for robots whose learner has left."""
        self._next_departure = now + DEPARTURE_POLL_S
        gone = [k for k in self._departures() if self._live[k]]
        for k in gone:
            self._live[k] = False
            self._misses[k] = 0
            self.departed += 1
            self._status_dirty = True
            if not self._answered[k]:
                self._pending -= 1
        if gone:
            self.get_logger().info(f'{[self.names[k] for k in gone]}: learner left, no longer '
                                   'waited for')

    # ------------------------------------------------------------------ stepping
    def _begin_wait(self, now: float) -> None:
        """Start waiting for the answers to the readings just published."""
        self._answered = [False] * self.n
        self._pending = sum(self._live)
        self._wheels.fill(0.0)      # whoever does not answer in time is stopped
        self._deadline = now + self.cfg.step_timeout
        self._resend_every = max(RESEND_FRACTION * self.cfg.step_timeout, 0.001)
        self._resend_at = now + self._resend_every

    def _advance(self) -> None:
        """Apply the commands, step the physics, publish the next readings."""
        t0 = time.perf_counter()
        self.arena.set_wheels(self._wheels)
        readings = self.arena.step()
        t1 = time.perf_counter()
        self.step += 1
        self._readings = readings
        self._publish_readings(readings)
        t2 = time.perf_counter()
        self._t_arena += t1 - t0
        self._t_publish += t2 - t1
        self._steps_timed += 1

    def _limit_reached(self) -> bool:
        cfg = self.cfg
        if cfg.max_steps and self.step >= cfg.max_steps:
            return True
        return bool(cfg.max_sim_time) and self.step * cfg.period_ns >= cfg.max_sim_time * 1e9 - 1

    def _on_timeout(self) -> None:
        """The step deadline passed: count misses, turn silent robots stale."""
        went_stale = []
        for k in range(self.n):
            if self._live[k] and not self._answered[k]:
                if self._startup:
                    went_stale.append(k)     # never answered: not waited for from now on
                    continue
                self.timeouts += 1
                self._misses[k] += 1
                if self._misses[k] >= self.cfg.max_misses:
                    went_stale.append(k)
        for k in went_stale:
            self._live[k] = False
            self._status_dirty = True
        if went_stale:
            names = [self.names[k] for k in went_stale]
            if self._startup:
                self.get_logger().warning(
                    f'start-up: no answer within {self.cfg.startup_timeout} s from {names}; '
                    'starting without them (they join when they answer)')
            else:
                self.get_logger().warning(
                    f'{names} missed {self.cfg.max_misses} step(s) in a row: stale, '
                    'no longer waited for')

    def _end_startup(self, now: float) -> None:
        self._startup = False
        self._run_start_wall = now
        self._run_start_cpu = time.process_time()
        self._run_start_step = self.step
        self._status_dirty = True
        live = sum(self._live)
        self.get_logger().info(f'start: {live}/{self.n} robot(s) live, stepping')

    def run(self) -> int:
        """Step until a limit is reached (returns 0); SIGINT/SIGTERM raise KeyboardInterrupt."""
        if self.cfg.mode == 'free_run':
            return self._run_free()
        return self._run_lockstep()

    def _run_lockstep(self) -> int:
        cfg = self.cfg
        loop = self.loop
        monotonic = time.monotonic
        now = monotonic()
        self._begin_wait(now)
        self._deadline = now + cfg.startup_timeout
        self._resend_every = STARTUP_RESEND_S
        next_status = now
        next_service = now
        while True:
            now = monotonic()
            if not self.paused:
                answered = self._pending <= 0 and (sum(self._live) > 0 or now >= self._deadline)
                if answered or now >= self._deadline:
                    if not answered:
                        self._on_timeout()
                    if self._startup:
                        self._end_startup(now)
                    if self._limit_reached():
                        return 0
                    self._advance()
                    self._begin_wait(monotonic())
                    continue
                if now >= self._resend_at:
                    self._resend_pending()
                    self._resend_at = now + self._resend_every
            if now >= next_service:
                self.srv_loop.spin_once(0.0)
                next_service = now + SERVICE_POLL_S
                continue        # a service may have reset or paused: re-check first
            if now >= self._next_departure:
                self._retire(now)
                continue        # robots may have been retired: re-check the step first
            if self._status_dirty or now >= next_status:
                self._publish_status(now)
                next_status = now + STATUS_PERIOD_S
            wake = min(next_status, next_service, self._next_departure)
            if not self.paused:
                wake = min(wake, self._resend_at, self._deadline)
            loop.spin_once(max(wake - now, 0.0))

    def _run_free(self) -> int:
        cfg = self.cfg
        loop = self.loop
        monotonic = time.monotonic
        period_wall = cfg.control_period / cfg.real_time_factor if cfg.real_time_factor else 0.0
        stop_after = cfg.step_timeout
        stale_after = cfg.step_timeout * cfg.max_misses
        now = monotonic()
        # Free run does not wait for anyone, but gives the robots up to startup_timeout
        # for their first command so the first seconds are not lost to discovery.
        startup_end = now + cfg.startup_timeout
        resend_at = now
        while True:
            now = monotonic()
            if all(c > -math.inf for c in self._last_cmd_wall) or now >= startup_end:
                break
            if now >= resend_at:
                self._resend_pending_all()
                resend_at = now + STARTUP_RESEND_S
            self.srv_loop.spin_once(0.0)
            loop.spin_once(max(min(resend_at, startup_end, now + SERVICE_POLL_S) - now, 0.0))
        now = monotonic()
        self._live = [c > -math.inf for c in self._last_cmd_wall]
        self._end_startup(now)
        self._next_step = now
        next_status = now
        next_service = now
        while True:
            now = monotonic()
            if not self.paused and now >= self._next_step:
                for k in range(self.n):
                    age = now - self._last_cmd_wall[k]
                    if age > stop_after:
                        if self._wheels[k, 0] or self._wheels[k, 1]:
                            self.timeouts += 1
                        self._wheels[k] = 0.0        # watchdog: a silent robot stops
                    if self._live[k] and age > stale_after:
                        self._live[k] = False
                        self._status_dirty = True
                        self.get_logger().warning(f'{self.names[k]} silent for '
                                                  f'{stale_after:.2f} s: stale')
                if self._limit_reached():
                    return 0
                self._advance()
                # Do not try to catch up more than one second of lag in a burst.
                self._next_step = max(self._next_step + period_wall, now - 1.0)
            if now >= next_service:
                self.srv_loop.spin_once(0.0)
                next_service = now + SERVICE_POLL_S
            if self._status_dirty or now >= next_status:
                self._publish_status(now)
                next_status = now + STATUS_PERIOD_S
            wake = min(next_status, next_service)
            if not self.paused:
                wake = min(wake, self._next_step)
            loop.spin_once(max(wake - monotonic(), 0.0))

    def _resend_pending_all(self) -> None:
        for k in range(self.n):
            if self._last_cmd_wall[k] == -math.inf:
                if k < len(self._rab_msgs):
                    self.rab_pubs[k].publish(self._rab_msgs[k])
                if self.cfg.raw_transport:
                    self.prox_pubs[k].publish(self._raw_prox.message(k))
                else:
                    self.prox_pubs[k].publish(self._prox_msgs[k])

    # ------------------------------------------------------------------ shutdown
    def summary(self) -> dict[str, Any]:
        now = time.monotonic()
        steps = self.step - self._run_start_step if self._run_start_wall is not None else 0
        wall = (now - self._run_start_wall - self._paused_wall) if self._run_start_wall else 0.0
        timed = max(self._steps_timed, 1)
        arena_timing = getattr(self.arena, 'timing', {}) or {}
        per_step = wall / steps * 1e3 if steps else 0.0
        arena_ms = self._t_arena / timed * 1e3
        publish_ms = self._t_publish / timed * 1e3
        return {
            'event': 'bridge_summary', 'mode': self.cfg.mode, 'robots': self.n,
            'live': sum(self._live), 'steps': steps, 'step': self.step,
            'sim_time': self.sim_time, 'wall_time': wall, 'rtf': self.rtf(now),
            'ms_per_step': per_step,
            # CPU of the bridge process per step: on a shared 2-core machine the wall
            # time depends on the neighbours, this does much less.
            'cpu_ms_per_step': ((time.process_time() - self._run_start_cpu) / steps * 1e3
                                if steps else 0.0),
            'timeouts': self.timeouts,
            'invalid_commands': self.invalid_commands,
            'unauthenticated_commands': self.unauthenticated_commands,
            'departed': self.departed,
            'raw_transport': self.cfg.raw_transport,
            # Where a step's wall time goes: physics + rays, filling and publishing the
            # messages, and the rest (waiting for answers + handling them).
            'arena_ms': arena_ms, 'publish_ms': publish_ms,
            'wait_ms': max(per_step - arena_ms - publish_ms, 0.0),
            'physics_ms': arena_timing.get('physics_s', 0.0) / timed * 1e3,
            'rays_ms': arena_timing.get('rays_s', 0.0) / timed * 1e3,
            'startup_s': (self._run_start_wall - self._t_start) if self._run_start_wall else None,
        }

    def close(self) -> None:
        """Stop (idempotent): print the summary line, close the arena, free the loop."""
        if self._stopped:
            return
        self._stopped = True
        try:
            print(json.dumps(self.summary()), flush=True)
        except (OSError, ValueError):
            pass      # stdout closed: nothing to report to
        self.arena.close()
        self.loop.destroy()
        self.srv_loop.destroy()



def main(args: Optional[list[str]] = None) -> int:
    """Console script ``bridge``: exit 0 on limits and signals, 2 on a bad configuration."""
    return run_node('sim_bridge', SimBridge, SimBridge.run, cleanup=SimBridge.close,
                    config_errors=(ConfigError,), args=args)


if __name__ == '__main__':
    sys.exit(main())
