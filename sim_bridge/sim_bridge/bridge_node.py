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
``/swarm/markers``         visualization_msgs/MarkerArray robots, IR rays; 10 Hz wall, if read
``/tf``                    tf2_msgs/TFMessage             arena -> robot_<k>/base_link, as markers
``/bridge/reset``          swarm_msgs/Reset               new random poses (see below)
``/bridge/pause``          swarm_msgs/Pause               true pauses, false resumes
=========================  =============================  =================================

Parameters: the experiment keys of ``bridge_params.EXPERIMENT_KEYS`` under their own
dotted names (``arena.side``, ``bridge.step_timeout``, ...; meaning and range from the
schema) and the bridge's own (``bridge_params.OWN``).

Lockstep (default, ``bridge.mode``; scheduling in ``lockstep.py``): publish the readings of step s, wait until every *live* robot has
answered with a cmd_vel stamped t_s, apply the commands, step the physics, publish
step s + 1. Rules (the "why" is in the code):

* Time is exact: t_s = s * control_period in integer nanoseconds, so stamps echoed by
  learners compare bit for bit.
* A live robot that has not answered within ``bridge.step_timeout`` wall seconds is **stopped**
  for that step (wheels 0: a silent controller must not keep driving) and gets a miss;
  after ``bridge.max_misses`` consecutive misses it is *stale* and no longer waited for. An
  authentic answer for the current step makes it live again; an older one (a replay, or
  late) never does, but gets it the current reading again so a slow learner rejoins.
* Readings are re-sent to robots that have not answered after a fraction of the timeout
  (a late subscriber or a lost sample would otherwise cost a whole timeout).
* Start-up: step 0 is published (and re-sent) until every robot answered or
  ``bridge.startup_timeout`` passed; robots missing then start stale.
* With no live robot at all the bridge still steps, one step per step timeout, so a
  swarm that died does not burn the CPU while it waits for someone to come back.
* A robot whose learner has left is not waited for at all (no misses, no start-up
  timeout): either its ``cmd_vel`` publisher, seen before, is gone from the ROS graph, or
  the launcher listed it in ``exits_file`` (one ``robot_<k> <exit code>`` line per learner
  that ended; it catches learners that fail before they are ever seen). Checked every
  ``DEPARTURE_POLL_S``; an answer makes it live again, as after a miss.
* ``/bridge/reset``: new random poses for the same robots; the step counter and the sim
  time continue (stamps and /clock never go backwards) and the reset readings are
  published as the next step.
* ``/bridge/pause``: no stepping and no /clock while paused; answers are still taken,
  and robots that are not live get the current readings again every ``STARTUP_RESEND_S``
  (a learner restarted during a pause answers and is live before the swarm resumes).
* End of the run (``lockstep.py``): a robot has work left while its learner answers,
  whatever its phase (learning, final-pool re-test, final test). A learner that is done
  (``done`` on ``/robot_<k>/status``, logged; with ``auth`` only from a status signed by
  that learner, others are dropped and counted in ``status_rejected``) answers once more
  with a stop and leaves; its robot is parked: wheels stopped, body and readings kept.
  Once some learner has finished or left and no robot is live any more, the bridge exits
  0 (``"end": "learners_done"`` in its summary line); a stale robot still on the graph
  holds that for up to ``bridge.startup_timeout``. So a learner restarted after a crash, behind the
  others, is stepped alone until it is done.

Free run (``bridge.mode: free_run``): steps at ``bridge.real_time_factor`` x real time
(0: as fast as possible) with each robot's latest command, whatever its stamp; a command older than
the step timeout (wall seconds) is replaced by a stop (watchdog), and a robot silent for
``max_misses`` step timeouts is reported stale.

Performance (docs/architecture.md section 10): no executor. The hot path is a ``WaitLoop`` over the cmd_vel
subscriptions only; the services (reset, pause and the parameter services) have a wait
set of their own, polled every ``SERVICE_POLL_S`` wall seconds. By default
(``raw_transport``) the bridge publishes pre-serialised CDR bytes patched in place each
step (one numpy scatter for all robots) and reads stamp and twist of cmd_vel straight
from the received bytes (codecs: ``swarm_pso_node/ros/cdr.py``; measured here: +25-30 %
RTF at 4-10 robots over message objects). Parameters are read once: runtime changes are rejected.

Sessions and authentication (``auth``, default on; ``swarm_pso_node/links.py``): the
bridge draws a session at every start. Readings and range and bearing carry it and a MAC
under the robot's link key (from the bridge's own ``keys_file``, keys/bridge.keys), poses one tag per robot under its track key. A cmd_vel must
carry in ``header.frame_id`` the tag of its session, stamp and twist under the robot's
key; others are dropped and counted (``unauthenticated_commands``), cheapest checks first
(size, then the twist, then the MAC). An authentic command for another step than the one
waited for (a replay within the session, or late) is dropped and counted
(``replayed_commands``) and never revives a robot. Departures: with auth, a learner has
left when the cmd_vel publisher that delivered its authentic commands is gone from the
graph, whatever other publishers remain (``links.PublisherWatch``). Non-finite or
out-of-range twists (wheel speeds beyond full speed) are dropped too
(``invalid_commands``), never clipped into a full-speed command.

The control services serve only the operator (``swarm_pso_node/control.py``): a request
carries ``seq`` and ``auth``, the operator key's tag of service name, fields and seq; the
bridge refuses (``success`` false, the reason in ``message``), counts
(``control_refused``) and logs every request whose tag does not verify, whose seq is not
fresh, or that was signed before this bridge started (a replay after a restart). The key:
the operator's, which the bridge's own key file holds (``auth`` on; with ``auth`` off
control is open to any caller, with a warning).

At exit (every learner done, ``max_steps`` / ``max_sim_time`` reached, SIGINT or
SIGTERM) one JSON line ``{"event": "bridge_summary", ...}`` goes to stdout (logs go to
stderr); its ``end`` says why: ``learners_done``, ``limit`` or ``signal``.
"""
from __future__ import annotations

import json
import sys
import time
from functools import partial
from typing import Any, Callable, Optional

import numpy as np
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from swarm_msgs.msg import (BridgeStatus, LearnerStatus, Proximity, RangeBearing, RobotPose2D,
                             TrackedPoses)
from swarm_msgs.srv import Pause, Reset

from swarm_pso_node import auth, control, keyring, links
from swarm_pso_node.learning.drive import command_valid, twist_to_wheels
from swarm_pso_node.ros import cdr
from swarm_pso_node.ros.node_main import run_node
from swarm_pso_node.ros.params import descriptor_fields, float_range, integer_range
from swarm_pso_node.ros.qos import CLOCK_QOS, SENSOR_QOS, STATUS_QOS, TRACKING_QOS
from swarm_pso_node.ros import qos
from swarm_pso_node.ros.waitloop import WaitLoop

from sim_bridge.arena import Arena, Readings
from sim_bridge.bridge_params import EXPERIMENT_KEYS, OWN, BridgeConfig, robot_names, schema
from sim_bridge.lockstep import STARTUP_RESEND_S, ExitsFile, RunClock, make_scheduler
from sim_bridge.markers import MarkerPublisher, TfFrames

NODE_NAME = 'sim_bridge'
STATUS_PERIOD_S = 0.5          # ~2 Hz wall
SERVICE_POLL_S = 0.02          # services are served at least this often (wall)
DEPARTURE_POLL_S = 0.25        # look for learners that have left this often (wall)
MAX_COMMAND_BYTES = 512        # a TwistStamped with a tagged frame is ~120 bytes
FREE_RUN_STAMPS = 256          # free run: commands for this many recent steps are current
_TYPES = {bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER,
          float: Parameter.Type.DOUBLE, str: Parameter.Type.STRING}
_TYPE_TEXT = {Parameter.Type.BOOL: 'bool', Parameter.Type.INTEGER: 'integer',
              Parameter.Type.DOUBLE: 'double (e.g. 2.0, not 2)', Parameter.Type.STRING: 'string',
              Parameter.Type.STRING_ARRAY: 'string array'}


class ConfigError(ValueError):
    """An invalid parameter or parameter combination (exit code 2)."""


def declarations() -> dict[str, tuple[Any, dict[str, Any]]]:
    """name -> (default value, or a Parameter.Type for "declared without a value";
    ParameterDescriptor fields). Experiment keys from the schema, then the bridge's own."""
    out: dict[str, tuple[Any, dict[str, Any]]] = {}
    for key in EXPERIMENT_KEYS:
        p = schema(key)
        # Unset in the schema (null: e.g. the profile's sensor noise): typed, no value.
        out[key] = (p.default if p.default is not None else Parameter.Type.DOUBLE,
                    descriptor_fields(p))
    for name, (default, text, rng) in OWN.items():
        fields: dict[str, Any] = {'description': text}
        if rng is not None:
            fields.update(integer_range(*rng) if isinstance(default, int) else float_range(*rng))
        out[name] = (Parameter.Type.STRING_ARRAY if default is None else default, fields)
    return out


# --------------------------------------------------------------------------- the node
class SimBridge(Node):
    """Steps the PyBullet arena and serves the per-robot topics (module docstring)."""

    def __init__(self, *, context: Any = None) -> None:
        super().__init__(NODE_NAME, context=context)
        self.cfg = cfg = self._read_parameters()
        try:                   # the ROS-free parts: arena, keys (bridge_params, arena)
            arena_cfg = cfg.arena_config()
            arena_cfg.validate()
            self.arena = Arena(arena_cfg)
            ring = cfg.keyring()                  # its own key file (owner bridge)
            # Robot k's link key (readings, commands) and track key (poses).
            self._keys = cfg.command_keys(ring)
            self._tracks = None if ring is None else [ring.track(r) for r in cfg.robot_names]
            self._status_check = cfg.status_verifier(ring)
            # Its own status is signed: learners take only a verified one as liveness.
            self._status_signer = cfg.status_signer(ring)
            # The control services' key: the operator's, which the bridge's file holds too.
            self._operator_key = ring.operator_key() if ring is not None else None
        except (ValueError, FileNotFoundError, OSError) as exc:
            raise ConfigError(str(exc)) from None
        self.profile = self.arena.profile
        self.names: list[str] = list(cfg.robot_names)
        self.n = len(self.names)
        self.n_sensors = self.profile.n_sensors
        self.frames = [f'{name}/base_link' for name in self.names]
        # A new session at every start (--resume too): nothing tagged in another session
        # (commands captured before a restart) verifies in this one.
        self.session = keyring.new_session()
        if cfg.raw_transport:
            # A codec that disagrees with rclpy runs on rclpy's serialisation (one warning).
            cdr.check(self.get_logger().warning,
                      ('proximity', 'twist_stamped', 'tracked_poses', 'clock'))
        self._create_endpoints()
        self._prebuild_messages()
        # Stepping state: who is waited for is the scheduler's (lockstep.py), the wall
        # time accounting the clock's.
        now = time.monotonic()
        self.sched = make_scheduler(cfg, now, self._log)
        self.clock = RunClock(now, paused=cfg.start_paused)
        self.step = 0
        self._stamp = cdr.stamp_bytes(0, 0)       # stamp of the current step, CDR bytes
        self._wheels = np.zeros((self.n, 2))
        self._max_speed = float(self.profile.max_speed)
        self._wheel_base = float(self.profile.wheel_base)
        self.invalid_commands = 0
        self.unauthenticated_commands = 0
        self.replayed_commands = 0     # authentic, this session, but not for the step waited for
        self._seen_pub = [False] * self.n          # a cmd_vel publisher was seen once
        self._watch = [links.PublisherWatch() for _ in self.names]
        self._late_resend = [0.0] * self.n         # last re-send to a robot that is not live
        self._steps_of = {}                        # free run: stamp -> step, recent steps
        self._last_taken = [-1] * self.n           # free run: step of k's last accepted command
        self._exits = ExitsFile(cfg.exits_file)
        self.paused = cfg.start_paused
        self._status_dirty = True
        self._stopped = False
        self._end = 'signal'        # why run() ended: learners_done, limit (else a signal)
        self.add_on_set_parameters_callback(self._reject_changes)

        self._readings: Optional[Readings] = self.arena.reset(seed=cfg.seed)
        self._publish_readings(self._readings)
        self.get_logger().info(
            f'{self.n} robot(s) ({self.profile.name}, {self.n_sensors} IR), arena '
            f'{cfg.arena_side} m, {cfg.mode}, control period {cfg.control_period} s x '
            f'{cfg.substeps} substeps, step_timeout {cfg.step_timeout} s, seed {cfg.seed}'
            f'{"" if cfg.raw_transport else ", message objects"}')

    def _create_endpoints(self) -> None:
        """Publishers, subscriptions and services; the two wait loops take everything."""
        raw = self.cfg.raw_transport
        self.loop = WaitLoop(self)
        # Absolute: rclpy's TimeSource listens on /clock whatever the namespace.
        self.clock_pub = self.create_publisher(Clock, qos.CLOCK, CLOCK_QOS)
        self.poses_pub = self.create_publisher(TrackedPoses, qos.TRACKING, TRACKING_QOS)
        self.status_pub = self.create_publisher(BridgeStatus, qos.BRIDGE_STATUS, STATUS_QOS)
        self.markers = MarkerPublisher(self, self.names, self.profile.radius, self.cfg.arena_side,
                                       self.profile.height, self.profile.ir_bearings,
                                       self.profile.ir_range)
        self.tf = TfFrames(self, self.names)
        self.prox_pubs = [self.create_publisher(Proximity, f'{name}/{qos.PROXIMITY}', SENSOR_QOS)
                          for name in self.names]
        self.rab_pubs = ([self.create_publisher(RangeBearing, f'{name}/{qos.RANGE_BEARING}',
                                                SENSOR_QOS) for name in self.names]
                         if self.cfg.publish_rab else [])
        noop: Callable[[Any], None] = lambda _msg: None  # noqa: E731 (the loop takes them)
        handler = self._on_cmd_raw if raw else self._on_cmd_msg
        for k, name in enumerate(self.names):
            sub = self.create_subscription(TwistStamped, f'{name}/{qos.CMD_VEL}', noop,
                                           qos.FLOODED_SUB_QOS, raw=raw)
            self.loop.add(sub, partial(handler, k))
        self._gate = self._control_gate()
        self.create_service(Reset, qos.BRIDGE_RESET, self._on_reset)
        self.create_service(Pause, qos.BRIDGE_PAUSE, self._on_pause)
        # Services get a wait set of their own, polled every SERVICE_POLL_S: in the hot
        # wait set their 8 entities (with the parameter services) would be attached and
        # detached on every wake-up, for requests that come a few times per run.
        self.srv_loop = WaitLoop(self)
        for srv in self.services:
            self.srv_loop.add_service(srv)
        # The learners' status (a few messages per iteration) says who is done: polled
        # with the services, off the hot path.
        for k, name in enumerate(self.names):
            sub = self.create_subscription(LearnerStatus, f'{name}/{qos.STATUS}', noop, STATUS_QOS,
                                           raw=self._status_check is not None)
            self.srv_loop.add(sub, partial(self._on_status, k))

    def _prebuild_messages(self) -> None:
        """Outgoing messages, filled in place every step (never reallocated)."""
        if self.cfg.raw_transport:
            self._raw_prox = cdr.ProximityTemplate(self.names, self.frames, self.n_sensors,
                                                   self.session, self._keys)
            self._raw_poses = cdr.TrackedPosesTemplate(self.names, 'arena', self.session,
                                                       self._tracks)
        else:
            self._prox_msgs = []
            for name, frame in zip(self.names, self.frames):
                m = Proximity()
                m.robot = name
                m.header.frame_id = frame
                m.session = list(self.session)
                self._prox_msgs.append(m)
            self._poses_msg = TrackedPoses()
            self._poses_msg.header.frame_id = 'arena'
            self._poses_msg.poses = [RobotPose2D(name=name) for name in self.names]
            self._poses_msg.session = list(self.session)
        self._rab_msgs: list[RangeBearing] = []
        self._clock_msg = Clock()
        self._status_msg = BridgeStatus()
        self._status_msg.header.frame_id = 'arena'
        self._status_msg.mode = self.cfg.mode

    def _log(self, level: str, text: str) -> None:
        # One call site per severity: rclpy refuses two severities from one line.
        if level == 'warning':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # ----------------------------------------------------------------- parameters
    def _read_parameters(self) -> BridgeConfig:
        values: dict[str, Any] = {}
        decls = declarations()
        for name, (default, fields) in decls.items():
            desc = ParameterDescriptor(read_only=True, **fields)
            try:
                param = self.declare_parameter(name, default, desc)
            except InvalidParameterTypeException:
                expected = _TYPE_TEXT[default if isinstance(default, Parameter.Type)
                                      else _TYPES[type(default)]]
                value = self._parameter_overrides[name].value
                raise ConfigError(f'parameter {name!r} = {value!r}: expected a '
                                  f'{expected}') from None
            except InvalidParameterValueException:
                rng = fields.get('integer_range') or fields.get('floating_point_range')
                value = self._parameter_overrides[name].value
                raise ConfigError(f'parameter {name!r} = {value!r} is out of range '
                                  f'[{rng[0].from_value}, {rng[0].to_value}]') from None
            except ParameterException as exc:
                raise ConfigError(f'parameter {name!r}: {exc}') from None
            values[name] = param.value
        unknown = sorted(set(self._parameter_overrides) - set(decls) - {'use_sim_time'}
                         - {n for n in self._parameter_overrides if n.startswith('qos_overrides.')})
        if unknown:
            raise ConfigError(f'unknown parameter(s) {", ".join(unknown)}; known: '
                              f'{", ".join(decls)}')
        # The bridge owns the clock: it must never wait on /clock itself (a shared
        # params file may set use_sim_time for every node).
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warning('use_sim_time ignored: the bridge publishes /clock')
            self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, False)])
        # One rule set for the experiment keys: the schema's (choices, null, type).
        for key in EXPERIMENT_KEYS:
            try:
                values[key] = schema(key).check(key, values[key])
            except ValueError as exc:
                raise ConfigError(f'parameter {exc}') from None
        if not values['arena.profile']:
            raise ConfigError("parameter 'arena.profile' must not be empty")
        try:
            names = robot_names(values['robot_names'], values['robots'],
                                'robots' in self._parameter_overrides)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        return BridgeConfig.from_values(values, names)

    def _reject_changes(self, params: list[Parameter]) -> SetParametersResult:
        # Read once at start: a runtime change would silently not apply.
        return SetParametersResult(successful=False,
                                   reason='sim_bridge parameters are read once at start')

    # ------------------------------------------------------------------ commands
    def _on_cmd_raw(self, k: int, data: bytes) -> None:
        if len(data) > MAX_COMMAND_BYTES:        # cheap checks first (floods)
            self.invalid_commands += 1
            return
        try:
            stamp, linear, angular, frame = cdr.parse_twist_stamped(data)
        except cdr.CdrError:
            self.invalid_commands += 1
            return
        self._on_cmd(k, stamp, linear, angular, frame)

    def _on_cmd_msg(self, k: int, msg: TwistStamped) -> None:
        self._on_cmd(k, cdr.stamp_of(msg.header.stamp), msg.twist.linear.x,
                     msg.twist.angular.z, msg.header.frame_id)

    def _on_cmd(self, k: int, stamp: bytes, linear: float, angular: float,
                frame: str | bytes) -> None:
        if not command_valid(linear, angular, self._max_speed, self._wheel_base):
            self.invalid_commands += 1
            return
        if self._keys is not None:
            if not links.command_ok(self._keys[k], self.session, frame, stamp, linear, angular):
                self.unauthenticated_commands += 1
                return
            self._watch[k].authenticated()
        now = time.monotonic()
        if not self._fresh(k, stamp):
            # Authentic but not for the step waited for: a replay, or a late answer. It
            # never revives a robot; one that is not live gets the current reading again
            # (at most every STARTUP_RESEND_S), so a slow learner rejoins by answering it.
            self.replayed_commands += 1
            self._status_dirty = self._status_dirty or self.replayed_commands in (1, 10, 100)
            if not self.sched.live[k] and now - self._late_resend[k] >= STARTUP_RESEND_S:
                self._late_resend[k] = now
                self._resend([k])
            return
        if self.sched.command(k, True, now):
            self._wheels[k] = twist_to_wheels(linear, angular, self._max_speed,
                                              self._wheel_base)

    def _fresh(self, k: int, stamp: bytes) -> bool:
        """The command's stamp is the one the bridge waits for: in lockstep the current
        step's; in free run a step of the last few seconds, not older than k's last
        accepted command (a copy of it is harmless; to come back, a robot that is not
        live needs a newer one)."""
        if self.cfg.mode != 'free_run':
            return stamp == self._stamp
        step = self._steps_of.get(stamp)
        if step is None or step < self._last_taken[k] or (
                step == self._last_taken[k] and not self.sched.live[k]):
            return False
        self._last_taken[k] = step
        return True

    def _on_status(self, k: int, msg: LearnerStatus | bytes) -> None:
        if self._status_check is not None:
            # auth on: only a status signed by robot k's learner can park robot k.
            msg = cdr.verified_status(self._status_check, self.names[k], msg)
            if msg is None:
                self._status_dirty = True         # status_rejected changed
                return
        # Finished (parked) or not: only the phase counts.
        self.sched.finish(k, msg.phase == 'done')

    @property
    def status_rejected(self) -> int:
        """Learner statuses dropped: unsigned, wrongly signed, replayed or far ahead."""
        return self._status_check.rejected() if self._status_check is not None else 0

    # ------------------------------------------------------------------ services
    def _control_gate(self) -> Optional[control.Gate]:
        if self._operator_key is None:          # auth off (with auth on the key is there)
            self.get_logger().warning('control services open to any caller (auth off)')
            return None
        return control.Gate(self._operator_key, auth.max_ahead_ns(self.cfg.max_clock_skew_s))

    @property
    def control_refused(self) -> int:
        return self._gate.refused_total if self._gate is not None else 0

    def _refused(self, service: str, fields: bytes, request: Any, response: Any) -> bool:
        """True (response filled: success false and the reason) unless the operator sent
        it; refusals are counted and logged (throttled: a flood of calls floods no log)."""
        if self._gate is None:
            return False
        reason = self._gate.check(service, fields, request.seq, bytes(request.auth))
        if reason is None:
            return False
        response.success = False
        response.message = f'refused: {control.reason_text(reason)}'
        self._status_dirty = True
        self.get_logger().warning(f'{service} call refused ({reason}; '
                                  f'{self.control_refused} refused so far)',
                                  throttle_duration_sec=1.0)
        return True

    def _on_reset(self, request: Reset.Request, response: Reset.Response) -> Reset.Response:
        if self._refused(qos.BRIDGE_RESET, control.reset_fields(), request, response):
            return response
        self._readings = self.arena.reset()   # no seed: the streams go on, new poses
        self.step += 1
        self._publish_readings(self._readings)
        self.sched.begin(time.monotonic())
        self._status_dirty = True
        response.success = True
        response.message = f'arena reset: new poses at step {self.step} (t = {self.sim_time:.3f} s)'
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: Pause.Request, response: Pause.Response) -> Pause.Response:
        if self._refused(qos.BRIDGE_PAUSE, control.pause_fields(request.data), request,
                         response):
            return response
        now = time.monotonic()
        if request.data and not self.paused:
            self.clock.pause(now)
        elif not request.data and self.paused:
            self.clock.resume(now)
            self.sched.resume(now)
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
        self._stamp = cdr.stamp_bytes(sec, nsec)
        if self.cfg.mode == 'free_run':
            self._steps_of[self._stamp] = self.step
            if len(self._steps_of) > FREE_RUN_STAMPS:
                del self._steps_of[next(iter(self._steps_of))]
        # Poses, clock and range and bearing first: a learner answering the proximity
        # reading then already has the poses (neighbourhoods), the time and the other
        # robots' range and bearing (aggregation; it waits for that one by stamp anyway).
        if self.rab_pubs:
            self._publish_rab(sec, nsec)
        if self.cfg.raw_transport:
            self.poses_pub.publish(self._raw_poses.fill(self._stamp, readings.poses))
            self.clock_pub.publish(cdr.encode_clock(self._stamp))
            raw = self._raw_prox
            raw.fill(self._stamp, self.step, readings.proximity, readings.true_proximity)
            for k, pub in enumerate(self.prox_pubs):
                pub.publish(raw.message(k))
        else:
            pm = self._poses_msg
            pm.header.stamp.sec, pm.header.stamp.nanosec = sec, nsec
            for pose, (x, y, th) in zip(pm.poses, readings.poses.tolist()):
                pose.x, pose.y, pose.theta = x, y, th
            if self._keys is not None:
                pm.tags = list(links.poses_tags(self._tracks, self.session, links.poses_bytes(
                    self._stamp, self.names, readings.poses)))
            self.poses_pub.publish(pm)
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = sec, nsec
            self.clock_pub.publish(self._clock_msg)
            for k, (msg, pub) in enumerate(zip(self._prox_msgs, self.prox_pubs)):
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
                msg.step = self.step
                msg.values = readings.proximity[k]
                msg.true_values = readings.true_proximity[k]
                if self._keys is not None:
                    msg.auth = list(links.reading_auth(
                        self._keys[k], self.session, self.names[k], self._stamp, self.step,
                        readings.proximity[k], readings.true_proximity[k]))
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
            msg.session = list(self.session)
            if self._keys is not None:
                msg.auth = list(links.rab_auth(self._keys[k], self.session, msg.robot,
                                               cdr.stamp_bytes(sec, nsec), msg.names,
                                               msg.ranges, msg.bearings))
            self._rab_msgs.append(msg)
            self.rab_pubs[k].publish(msg)

    def _resend(self, ks: list[int]) -> None:
        """Re-send the current readings to these robots (late subscriber, lost sample)."""
        for k in ks:
            if k < len(self._rab_msgs):
                self.rab_pubs[k].publish(self._rab_msgs[k])
            if self.cfg.raw_transport:
                self.prox_pubs[k].publish(self._raw_prox.message(k))
            else:
                self.prox_pubs[k].publish(self._prox_msgs[k])

    # The scheduler's view, kept for the status message, tests and tools.
    @property
    def timeouts(self) -> int:
        return self.sched.timeouts

    @property
    def departed(self) -> int:
        return self.sched.departed

    def live_names(self) -> list[str]:
        return self.sched.live_names()

    def stale_names(self) -> list[str]:
        return self.sched.stale_names()

    def rtf(self, now: Optional[float] = None) -> float:
        now = time.monotonic() if now is None else now
        return self.clock.rtf(now, self.step, self.cfg.period_ns)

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
        m.status_rejected = self.status_rejected
        m.replayed_commands = self.replayed_commands
        m.departed = self.departed
        m.control_refused = self.control_refused
        if self._status_signer is not None:
            # A few per second: serialising and signing here costs little (bench_auth).
            self.status_pub.publish(cdr.sign_status(bytes(serialize_message(m)),
                                                    self._status_signer))
        else:
            self.status_pub.publish(m)
        self._status_dirty = False
        self.sched.changed = False

    # ---------------------------------------------------------------- departures
    def _departures(self) -> list[int]:
        """Robots whose learner has left since the last look (see the module docstring):
        a cmd_vel publisher seen before is gone from the graph, or exits_file lists it."""
        gone = []
        for k, name in enumerate(self.names):
            topic = qos.robot_topic(name, qos.CMD_VEL)
            if self._keys is not None:
                # Authenticated liveness: an outside publisher on the topic cannot hide
                # that the learner's publisher is gone (links.PublisherWatch).
                present = [bytes(i.endpoint_gid) for i in self.get_publishers_info_by_topic(topic)]
                if self._watch[k].look(present):
                    gone.append(k)
                continue
            if self.count_publishers(topic) > 0:
                self._seen_pub[k] = True
            elif self._seen_pub[k]:
                self._seen_pub[k] = False
                gone.append(k)
        gone += [self.names.index(n) for n in self._exits.new_names() if n in self.names]
        return gone

    # ------------------------------------------------------------------ stepping
    def _advance(self) -> None:
        """Apply the commands, step the physics, publish the next readings."""
        t0 = time.perf_counter()
        self.arena.set_wheels(self._wheels)
        readings = self.arena.step()
        t1 = time.perf_counter()
        self.step += 1
        self._readings = readings
        self._publish_readings(readings)
        self.markers.maybe(time.monotonic(), *divmod(self.step * self.cfg.period_ns,
                                                     1_000_000_000), readings.poses,
                           readings.proximity)
        self.tf.maybe(time.monotonic(), *divmod(self.step * self.cfg.period_ns, 1_000_000_000),
                      readings.poses)
        self.clock.timed_step(t1 - t0, time.perf_counter() - t1)

    def _limit_reached(self) -> bool:
        cfg = self.cfg
        if cfg.max_steps and self.step >= cfg.max_steps:
            return True
        return bool(cfg.max_sim_time) and self.step * cfg.period_ns >= cfg.max_sim_time * 1e9 - 1

    def _end_startup(self, now: float) -> None:
        self.clock.started(now, self.step, time.process_time())
        self._status_dirty = True
        self.get_logger().info(f'start: {len(self.live_names())}/{self.n} robot(s) live, '
                               'stepping')

    def run(self) -> int:
        """Step until a limit is reached (returns 0); SIGINT/SIGTERM raise KeyboardInterrupt.

        One loop for both modes: the scheduler says when a step is due and whom to
        re-send to; services, departures and the status are polled between steps.
        """
        sched = self.sched
        loop = self.loop
        monotonic = time.monotonic
        now = monotonic()
        next_status = next_service = next_departure = now
        while True:
            now = monotonic()
            if not self.paused:
                if sched.due(now):
                    report = sched.close_step(now)
                    self._wheels[report.stopped] = 0.0   # whoever did not answer stops
                    if report.started:
                        self._end_startup(now)
                    if self._limit_reached():
                        self._end = 'limit'
                        return 0
                    if sched.over(now):
                        return self._run_over()
                    self._advance()
                    sched.begin(monotonic())
                    continue
                ks = sched.resend(now)
                if ks:
                    self._resend(ks)
            else:
                ks = sched.rejoin(now)
                if ks:
                    self._resend(ks)
            if now >= next_service:
                self.srv_loop.spin_once(0.0)
                next_service = now + SERVICE_POLL_S
                continue        # a service may have reset or paused: re-check first
            if now >= next_departure:
                sched.retire(self._departures())
                next_departure = now + DEPARTURE_POLL_S
                if sched.over(now):          # also while paused: nobody is left to resume for
                    return self._run_over()
                continue        # robots may have been retired: re-check the step first
            if self._status_dirty or sched.changed or now >= next_status:
                self._publish_status(now)
                next_status = now + STATUS_PERIOD_S
            wake = min(next_status, next_service, next_departure)
            if not self.paused:
                wake = min(wake, sched.wake(now))
            loop.spin_once(max(wake - now, 0.0))

    def _run_over(self) -> int:
        self._end = 'learners_done'
        done = self.sched.finished_names()
        self.get_logger().info(
            f'run over at step {self.step}: no live learner has work left (finished: '
            f'{", ".join(done) or "none"}; the others left or are stale)')
        return 0

    # ------------------------------------------------------------------ shutdown
    def summary(self) -> dict[str, Any]:
        now = time.monotonic()
        timing = self.clock.report(now, self.step, self.cfg.period_ns, time.process_time(),
                                   getattr(self.arena, 'timing', {}) or {})
        return {
            'event': 'bridge_summary', 'end': self._end, 'mode': self.cfg.mode,
            'robots': self.n, 'finished': self.sched.finished_names(),
            'live': len(self.live_names()), 'steps': timing['steps'], 'step': self.step,
            'sim_time': self.sim_time, 'wall_time': timing['wall_time'],
            'rtf': timing['rtf'], 'ms_per_step': timing['ms_per_step'],
            'cpu_ms_per_step': timing['cpu_ms_per_step'],
            'timeouts': self.timeouts,
            'invalid_commands': self.invalid_commands,
            'unauthenticated_commands': self.unauthenticated_commands,
            'status_rejected': self.status_rejected,
            'replayed_commands': self.replayed_commands,
            'departed': self.departed,
            'control_refused': self.control_refused,
            'raw_transport': self.cfg.raw_transport,
            # Where a step's wall time goes: physics + rays, filling and publishing the
            # messages, and the rest (waiting for answers + handling them).
            **{k: timing[k] for k in ('arena_ms', 'publish_ms', 'wait_ms', 'physics_ms',
                                      'rays_ms', 'startup_s')},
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
                    config_errors=(ConfigError,), args=args, own_signals=True)


if __name__ == '__main__':
    sys.exit(main())
