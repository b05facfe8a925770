"""The learner-facing side every robot bridge shares: the serial ``hw_bridge`` and the
``ros_robot`` adapter of robots with their own ROS 2 driver.

Both speak the same contract to the learner (``/robot_k/proximity`` out, authenticated
``/robot_k/cmd_vel`` in) with the same parameters for it: ``control_period`` and ``auth``
and ``max_clock_skew_s`` (the experiment's keys, with the schema's meaning and range),
``watchdog_s``, ``robot_name`` and ``keys_file`` (its own key file,
``keys/bridge_robot_<k>.keys``: robot k's link key and public key only). A command is
accepted only when it is finite, within full speed (``command_valid``) and, with
``auth``, tagged under the robot's link key in this bridge's session
(``swarm_pso_node/links.py``; a new session at every start) for one of the two newest
readings and not older than the last accepted command; otherwise it is counted in
``rejected_cmds``, ``unauthenticated_cmds`` or ``replayed_cmds`` (``Link``). Readings
carry the session and their MAC. The learner's ``done`` ends the bridge only from a
status signed by that learner (else counted in ``status_rejected``).
"""
from __future__ import annotations

import time
from typing import Optional

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.node import Node
from swarm_msgs.msg import LearnerStatus, Proximity
from swarm_pso_node import auth, keyring, links
from swarm_pso_node.learning.drive import command_valid
from swarm_pso_node.learning.experiment import PARAMETERS
from swarm_pso_node.learning.robot_profile import RobotProfile
from swarm_pso_node.ros.cdr import stamp_of, verified_status
from swarm_pso_node.ros import qos
from swarm_pso_node.ros.params import descriptor_fields
from swarm_pso_node.ros.qos import STATUS_QOS

_SCHEMA_PERIOD = PARAMETERS['arena']['control_period']
_SCHEMA_AUTH = PARAMETERS['']['auth']
_SCHEMA_SKEW = PARAMETERS['']['max_clock_skew_s']
COMMON = ('control_period', 'watchdog_s', 'robot_name', 'auth', 'keys_file', 'max_clock_skew_s')


class ConfigError(ValueError):
    """An invalid parameter value: reported on one line, exit status 2."""


def floats(lo: float, hi: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]


def ints(lo: int, hi: int) -> list[IntegerRange]:
    return [IntegerRange(from_value=lo, to_value=hi, step=0)]


def string(description: str, constraints: str = '') -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=description,
                               additional_constraints=constraints, read_only=True)


def declare_common(node: Node) -> dict:
    """Declare the learner-facing parameters; their values by name."""
    d = node.declare_parameter
    # The experiment's arena.control_period and auth: the schema's meaning and range.
    d('control_period', _SCHEMA_PERIOD.default, ParameterDescriptor(
        type=ParameterType.PARAMETER_DOUBLE, read_only=True,
        **descriptor_fields(_SCHEMA_PERIOD)))
    d('watchdog_s', 0.5, ParameterDescriptor(
        type=ParameterType.PARAMETER_DOUBLE,
        description='stop the motors when no cmd_vel came for this long, s',
        floating_point_range=floats(0.05, 10.0), read_only=True))
    d('robot_name', '', string('robot name in messages (empty: from the namespace)'))
    d('auth', _SCHEMA_AUTH.default, ParameterDescriptor(
        type=ParameterType.PARAMETER_BOOL, read_only=True,
        **descriptor_fields(_SCHEMA_AUTH)))
    d('keys_file', '', string("this bridge's own key file (keys/bridge_<robot>.keys of the run "
                              'folder, swarm_pso_node/keyring.py format, mode 0600)'))
    d('max_clock_skew_s', _SCHEMA_SKEW.default, ParameterDescriptor(
        type=ParameterType.PARAMETER_DOUBLE, read_only=True,
        **descriptor_fields(_SCHEMA_SKEW)))
    return {name: node.get_parameter(name).value for name in COMMON}


def robot_name(node: Node, value: object) -> str:
    name = str(value).strip() or node.get_namespace().rstrip('/').split('/')[-1]
    if not name:
        raise ConfigError('robot_name is empty and the node runs in the root namespace; '
                          'use -r __ns:=/robot_k or -p robot_name:=robot_k')
    return name


def robot_keys(auth_on: bool, keys_file: str, robot: str, max_clock_skew_s: float
               ) -> tuple[Optional[bytes], Optional[auth.Verifier]]:
    """The robot's link key (its commands) and the checker of its learner's signed status,
    from this bridge's own key file (owner ``bridge_<robot>``); (None, None) without
    auth. ConfigError (one line) for another process's file or a missing key."""
    try:
        ring = auth.load_own(keys_file, f'bridge_{robot}', auth_on)
        if ring is None:
            return None, None
        auth.need(ring, links=(robot,), public=(robot,))
    except auth.KeysError as exc:
        raise ConfigError(str(exc)) from None
    return ring.link(robot), auth.status_verifier(ring, (robot,),
                                                  auth.max_ahead_ns(max_clock_skew_s))


RECENT_READINGS = 2     # a command may answer the newest reading or the one before it


class Link:
    """A robot bridge's side of the learner link: its session (drawn at start), the
    readings it tagged, and which commands it accepts (module docstring)."""

    def __init__(self, robot: str, key: Optional[bytes]) -> None:
        self.robot, self.key = robot, key
        self.session = keyring.new_session()
        self._recent: dict[bytes, int] = {}      # stamp -> step of the newest readings
        self._last_taken = -1                    # step of the last accepted command
        self.last_accepted: Optional[float] = None   # monotonic s of the last accepted one

    def reading(self, step: int, values: list[float], stamp_ns: int) -> Proximity:
        """The learner's reading: activations in the profile's order, wall-clock stamp,
        no true values (hardware has no ground truth), session and auth."""
        msg = proximity(self.robot, step, values, stamp_ns)
        msg.session = list(self.session)
        stamp = stamp_of(msg.header.stamp)
        if self.key is not None:
            msg.auth = list(links.reading_auth(self.key, self.session, self.robot, stamp,
                                               step, values, ()))
        self._recent[stamp] = step
        while len(self._recent) > RECENT_READINGS:
            del self._recent[next(iter(self._recent))]
        return msg

    def accept(self, msg, profile: RobotProfile,
               counters: dict) -> Optional[tuple[float, float]]:
        """(linear, angular) of a learner's TwistStamped, or None (counted)."""
        linear, angular = msg.twist.linear.x, msg.twist.angular.z
        if not command_valid(linear, angular, profile.max_speed, profile.wheel_base):
            counters['rejected_cmds'] += 1
            return None
        if self.key is None:
            return linear, angular
        stamp = stamp_of(msg.header.stamp)
        if not links.command_ok(self.key, self.session, msg.header.frame_id, stamp, linear,
                                angular):
            counters['unauthenticated_cmds'] += 1
            return None
        step = self._recent.get(stamp)
        if step is None or step < self._last_taken:
            counters['replayed_cmds'] = counters.get('replayed_cmds', 0) + 1
            return None
        self._last_taken = step
        self.last_accepted = time.monotonic()
        return linear, angular


def proximity(robot: str, step: int, values: list[float], stamp_ns: int) -> Proximity:
    """A reading without session or auth (``Link.reading`` adds them)."""
    msg = Proximity()
    msg.header.stamp.sec = stamp_ns // 1_000_000_000
    msg.header.stamp.nanosec = stamp_ns % 1_000_000_000
    msg.header.frame_id = robot
    msg.robot = robot
    msg.step = step
    msg.values = values
    return msg


class LearnerWatch:
    """When a robot bridge's run is over: its learner reported ``done`` on its status, or
    (``timeout_s`` > 0) no learner has published commands for that long. A launcher waits
    for its bridges to end by themselves, so a learner restarted after a crash can still
    finish its run (docs/architecture.md section 12). With an authenticating ``link``
    (``Link``; set after construction) "published commands" means accepted ones: an
    outside publisher on cmd_vel does not keep a bridge whose learner left alive."""

    def __init__(self, node: Node, robot: str, timeout_s: float,
                 verifier: Optional[auth.Verifier] = None,
                 counters: Optional[dict] = None) -> None:
        self.node, self.robot, self.timeout_s = node, robot, timeout_s
        self.verifier = verifier        # auth on: only a signed status is believed
        self.counters = counters if counters is not None else {}
        self.counters.setdefault('status_rejected', 0)
        self.done = False
        self._seen = time.monotonic()          # last time a learner was on the graph
        self.link: Optional[Link] = None
        node.create_subscription(LearnerStatus, qos.STATUS, self._on_status, STATUS_QOS,
                                 raw=verifier is not None)

    def _on_status(self, msg) -> None:
        if self.verifier is not None:
            msg = verified_status(self.verifier, self.robot, msg)
            if msg is None:
                self.counters['status_rejected'] += 1
                return
        if msg.phase == 'done' and not self.done:
            self.node.get_logger().info(f'{self.robot}: learner done; stopping')
        self.done = msg.phase == 'done'

    def finished(self) -> bool:
        if self.done:
            return True
        if not self.timeout_s:
            return False
        now = time.monotonic()
        if self.link is not None and self.link.key is not None:
            if self.link.last_accepted is not None:
                self._seen = max(self._seen, self.link.last_accepted)
            if now - self._seen < self.timeout_s:
                return False
        elif self.node.count_publishers(self.node.resolve_topic_name(qos.CMD_VEL)) > 0:
            self._seen = now
            return False
        if now - self._seen < self.timeout_s:
            return False
        self.node.get_logger().info(f'{self.robot}: no learner for {self.timeout_s:g} s; '
                                    'stopping')
        return True


def declare_learner_timeout(node: Node) -> float:
    return float(node.declare_parameter('learner_timeout_s', 0.0, ParameterDescriptor(
        type=ParameterType.PARAMETER_DOUBLE, read_only=True,
        description='exit 0 when no learner published cmd_vel for this long, s '
                    '(0: never; it always exits 0 once its learner reports done)',
        floating_point_range=floats(0.0, 86400.0))).value)
