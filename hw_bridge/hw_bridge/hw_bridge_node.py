"""Hardware bridge: one real robot (e-puck or Khepera III) on the swarm topic contract.

Run one per robot, in the robot's namespace::

    hw_bridge --ros-args -r __ns:=/robot_0 -p backend:=epuck -p port:=/dev/rfcomm0 \\
        -p calibration:=/path/robot_0_ir.yaml

Topics (relative names, so ``/robot_k/...``):

* publishes ``proximity`` (swarm_msgs/Proximity) once per ``control_period`` from the
  robot's IR answer: activations in [0, 1] through the calibration, stamped with the
  wall time of the reading (midpoint of the ``N`` request and its answer), ``step``
  counting published readings, ``true_values`` empty (hardware has no ground truth);
* subscribes ``cmd_vel`` (geometry_msgs/TwistStamped): the twist becomes normalised wheel
  speeds with the robot profile (``twist_to_wheels``), then protocol units; a speed
  command is sent when the wanted speeds differ from the last acknowledged ones;
* publishes ``hw_status`` (std_msgs/String, JSON, latched) every second and on link
  changes: ``robot``, ``backend``, ``port``, ``link_up``, ``step``, ``wheels_units``,
  ``watchdog_active``, ``counters`` {``published``, ``malformed``, ``timeouts``,
  ``discarded_lines``, ``link_drops``, ``reconnects``, ``watchdog_stops``,
  ``rejected_cmds``, ``unauthenticated_cmds``, ``replayed_cmds``}, ``last_error``.

Commands are accepted only from this robot's own learner (``auth``, default on): with
the run's ``keys_file`` a cmd_vel must carry in ``header.frame_id`` the tag of its session
(drawn at every start), stamp and twist under the robot's link key
(``swarm_pso_node/links.py``), else it is dropped and counted in ``unauthenticated_cmds``;
an authentic one for an older reading than the two newest, or older than the last
accepted command, in ``replayed_cmds``; non-finite or out-of-range twists in
``rejected_cmds``. Readings carry the session and their MAC (``learner_side.Link``).

End of a run: the bridge reads its learner's ``status`` and exits 0 once the learner
reports ``done`` (the motors are stopped at exit); it never exits while its learner, or a
copy of it restarted after a crash, still works. With ``learner_timeout_s`` > 0 (the
launcher's hardware swarm sets it) it also exits 0 when no learner has published this
robot's ``cmd_vel`` for that long: a robot whose learner failed and was not restarted
does not keep the run open.

Time is wall time (no /clock). Safety: the motors are stopped when no ``cmd_vel`` came
for ``watchdog_s``, after any protocol error (then the wanted speed is sent again on the
next step), on reconnection, and on shutdown (SIGINT/SIGTERM -> stop, exit 0). A dropped
link (port vanished, I/O error) is logged once, nothing is published while it is down,
and the port is reopened with exponential backoff up to ``reconnect_max_s``. Malformed,
short or garbled answers are rejected (never published) and counted. Invalid
parameters print one line and exit with status 2.

Serial I/O runs in a worker thread (``protocol/link.py``: ``RobotLink`` holds the connect,
backoff, watchdog and tick logic, ``LinkWorker`` owns the port): a transaction can block
for seconds (answer deadlines, drains), and the executor must stay free for the parameter
services and shutdown. The ROS side only hands the latest command to the worker and
publishes the latest reading, once per ``control_period``. At shutdown the worker stops
the motors; if the port hangs, the node exits after ``SHUTDOWN_WAIT_S`` anyway and says
that the stop was not confirmed.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable

import rclpy
import rclpy.executors
import serial
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from std_msgs.msg import String
from swarm_msgs.msg import Proximity
from swarm_pso_node.learning.drive import twist_to_wheels
from swarm_pso_node.learning.robot_profile import RobotProfile, load_profile
from swarm_pso_node.ros.node_main import run_node
from swarm_pso_node.ros.qos import COMMAND_QOS, SENSOR_QOS, STATUS_QOS
from swarm_pso_node.ros import qos

from .learner_side import ConfigError  # noqa: F401 (re-exported: the bridge's config error)
from .learner_side import (LearnerWatch, Link, declare_common,
                           declare_learner_timeout, floats as _floats, ints as _ints,
                           robot_keys, robot_name, string as _string)
from .protocol import (BACKENDS, Backend, CalibrationError, IrCalibration, SerialLink,
                       load_calibration, make_backend)
from .protocol.link import LinkConfigError, LinkWorker, RobotLink

SHUTDOWN_WAIT_S = 2.0     # longest wait for the worker's motor stop at exit


@dataclass(frozen=True)
class BridgeConfig:
    backend: str
    port: str
    baud: int
    calibration: str
    control_period: float
    watchdog_s: float
    answer_timeout_s: float
    reconnect_max_s: float
    profile: str
    firmware: str
    max_units: int
    robot_name: str
    auth: bool = True
    keys_file: str = ''
    learner_timeout_s: float = 0.0
    max_clock_skew_s: float = 30.0


class HardwareBridge(Node):
    """Serial driver of one robot speaking the proximity / cmd_vel contract."""

    def __init__(self, *, transport: Callable[[str, int], Any] = SerialLink,
                 **kwargs: Any) -> None:
        super().__init__('hw_bridge', **kwargs)
        self.worker: LinkWorker | None = None
        try:
            self._setup(transport)
        except BaseException:
            # A half-built node still owns rcl handles: release them before reporting.
            self.destroy_node()
            raise

    def _setup(self, transport: Callable[[str, int], Any]) -> None:
        self.cfg = self._read_config()
        self.profile: RobotProfile = self._load_profile(self.cfg.profile)
        self.backend: Backend = self._make_backend()
        self.calibration: IrCalibration = self._load_calibration()
        if self.calibration.units_per_mps is not None:
            # A measured speed conversion from the calibration file wins.
            self.backend = self._make_backend(self.calibration.units_per_mps)
        self._check_consistency()
        self.counters = dict(published=0, rejected_cmds=0, unauthenticated_cmds=0,
                             replayed_cmds=0)
        self.key, status_check = robot_keys(self.cfg.auth, self.cfg.keys_file,
                                            self.cfg.robot_name, self.cfg.max_clock_skew_s)
        self.link_side = Link(self.cfg.robot_name, self.key)    # session drawn per start
        self.step = 0
        self._last_log = 0.0
        self._logged_counters: dict[str, int] = {}
        self.link = RobotLink(transport(self.cfg.port, self.cfg.baud), self.backend,
                              watchdog_s=self.cfg.watchdog_s,
                              answer_timeout_s=self.cfg.answer_timeout_s,
                              reconnect_max_s=self.cfg.reconnect_max_s, port=self.cfg.port,
                              log=self._log)
        self.worker = LinkWorker(self.link, self.cfg.control_period)

        self.pub = self.create_publisher(Proximity, qos.PROXIMITY, SENSOR_QOS)
        self.status_pub = self.create_publisher(String, qos.HW_STATUS, STATUS_QOS)
        self.create_subscription(TwistStamped, qos.CMD_VEL, self._on_cmd, COMMAND_QOS)
        self.learner = LearnerWatch(self, self.cfg.robot_name, self.cfg.learner_timeout_s,
                                    status_check, self.counters)
        self.learner.link = self.link_side      # liveness by accepted commands
        self.create_timer(self.cfg.control_period, self._tick)
        self.create_timer(1.0, self._publish_status)
        self.worker.start()
        self.get_logger().info(
            f'{self.cfg.robot_name}: {self.backend.name} on {self.cfg.port} @ {self.cfg.baud} '
            f'baud, period {self.cfg.control_period} s, watchdog {self.cfg.watchdog_s} s, '
            f'calibration {self.calibration.source}, profile {self.profile.name} '
            f'(max {self.profile.max_speed} m/s = {self.backend.speed_units(1.0)} units)')

    # ----- configuration -------------------------------------------------------------
    def _read_config(self) -> BridgeConfig:
        d = self.declare_parameter
        d('backend', 'epuck', _string('robot protocol', "one of: " + ', '.join(BACKENDS)))
        d('port', '', _string('serial device path or pyserial URL (required)'))
        d('baud', 115200, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER, description='serial baud rate',
            integer_range=_ints(1200, 4_000_000), read_only=True))
        d('calibration', '', _string('IR calibration YAML (empty: linear default)'))
        common = declare_common(self)
        d('answer_timeout_s', 0.1, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE, description='deadline of one answer, s',
            floating_point_range=_floats(0.005, 5.0), read_only=True))
        d('reconnect_max_s', 2.0, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE,
            description='longest pause between reconnection attempts, s',
            floating_point_range=_floats(0.05, 60.0), read_only=True))
        d('profile', '', _string('robot profile name or YAML path (empty: the backend\'s)'))
        # Dynamically typed: `-p firmware:=3.0` arrives as a double, `:=true` as a bool.
        d('firmware', '', ParameterDescriptor(
            dynamic_typing=True, read_only=True,
            description="Khepera III firmware version (3.0, '2.1', 'old', 'new', or true "
                        'for >= 3.0); empty: assume < 3.0'))
        d('max_units', 0, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER,
            description='wheel speed clamp in protocol units (0: backend default, '
                        'e-puck 1000, Khepera III 43000)',
            integer_range=_ints(0, 48000), read_only=True))
        learner_timeout_s = declare_learner_timeout(self)

        p = {**common, **{name: self.get_parameter(name).value for name in (
            'backend', 'port', 'baud', 'calibration', 'answer_timeout_s', 'reconnect_max_s',
            'profile', 'firmware', 'max_units')}}
        if p['backend'] not in BACKENDS:
            raise ConfigError(f"backend must be one of {', '.join(BACKENDS)}, "
                              f"got {p['backend']!r}")
        port = str(p['port']).strip()
        if not port:
            raise ConfigError('port is required (a device path such as /dev/rfcomm0 or a '
                              'pyserial URL)')
        if '://' in port:
            try:
                serial.serial_for_url(port, do_not_open=True)
            except (ValueError, serial.SerialException) as exc:
                raise ConfigError(f'port {port!r} is not a valid pyserial URL: {exc}') from exc
        if p['watchdog_s'] < p['control_period']:
            raise ConfigError(f"watchdog_s ({p['watchdog_s']}) must be >= control_period "
                              f"({p['control_period']})")
        name = robot_name(self, p['robot_name'])
        return BridgeConfig(
            backend=p['backend'], port=port, baud=int(p['baud']),
            calibration=str(p['calibration']).strip(),
            control_period=float(p['control_period']), watchdog_s=float(p['watchdog_s']),
            answer_timeout_s=float(p['answer_timeout_s']),
            reconnect_max_s=float(p['reconnect_max_s']),
            profile=str(p['profile']).strip() or p['backend'],
            firmware=self._firmware_text(p['firmware']), max_units=int(p['max_units']),
            robot_name=name, auth=bool(p['auth']), keys_file=str(p['keys_file']).strip(),
            learner_timeout_s=learner_timeout_s, max_clock_skew_s=float(p['max_clock_skew_s']))

    def _log(self, level: str, text: str) -> None:
        # One call site per severity: rclpy refuses two severities from one line.
        if level == 'error':
            self.get_logger().error(text)
        elif level == 'warning':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    @staticmethod
    def _firmware_text(value: object) -> str:
        if isinstance(value, bool):
            return 'new' if value else 'old'
        if isinstance(value, (int, float, str)):
            return str(value).strip()
        raise ConfigError(f'firmware must be a version number or string, got {value!r}')

    def _load_profile(self, name: str) -> RobotProfile:
        try:
            return load_profile(name)
        except ValueError as exc:
            raise ConfigError(str(exc)) from exc

    def _make_backend(self, units_per_mps: float | None = None) -> Backend:
        firmware = self.cfg.firmware
        if self.cfg.backend == 'khepera3' and not firmware and units_per_mps is None:
            # The slower assumption is the safe one: a >= 3.0 robot then runs at 0.66x.
            self.get_logger().warning(
                'firmware not set: assuming Khepera III firmware < 3.0 (Kspeed 144.01); '
                "set -p firmware:=3.0 for newer robots (Kspeed 218.72)")
            firmware = '2.0'
        try:
            return make_backend(self.cfg.backend, max_speed_mps=self.profile.max_speed,
                                firmware=firmware or '3.0', units_per_mps=units_per_mps,
                                max_units=self.cfg.max_units or None)
        except ValueError as exc:
            raise ConfigError(str(exc)) from exc

    def _load_calibration(self) -> IrCalibration:
        n = self.backend.n_ir
        if not self.cfg.calibration:
            self.get_logger().warning(
                f'no calibration file: linear default over raw {self.backend.raw_ir_nominal}; '
                'run `calibrate` for learning experiments')
            return IrCalibration.default(n, self.backend.raw_ir_nominal)
        try:
            return load_calibration(self.cfg.calibration, n_sensors=n,
                                    backend=self.backend.name)
        except CalibrationError as exc:
            raise ConfigError(str(exc)) from exc

    def _check_consistency(self) -> None:
        if self.profile.n_sensors != self.backend.n_ir:
            raise ConfigError(f'profile {self.profile.name!r} has {self.profile.n_sensors} IR '
                              f'sensors, backend {self.backend.name!r} reads {self.backend.n_ir}')
        reach = self.backend.max_units / self.backend.units_per_mps
        if reach + 1e-9 < self.profile.max_speed:
            self.get_logger().warning(
                f'profile max_speed {self.profile.max_speed} m/s exceeds the protocol limit '
                f'({self.backend.max_units} units = {reach:.3f} m/s): fast commands saturate')

    # ----- commands ------------------------------------------------------------------
    def _on_cmd(self, msg: TwistStamped) -> None:
        twist = self.link_side.accept(msg, self.profile, self.counters)
        if twist is None:
            return
        linear, angular = twist
        left, right = twist_to_wheels(linear, angular, self.profile.max_speed,
                                      self.profile.wheel_base)
        self.worker.set_command((self.backend.speed_units(left),
                                 self.backend.speed_units(right)))

    def finished(self) -> bool:
        return self.learner.finished()

    # ----- the link (serial I/O in the worker thread) ---------------------------------
    def _tick(self) -> None:
        """Publish the worker's latest reading; never touches the port."""
        if self.worker.fatal is not None:
            exc = self.worker.fatal
            raise (ConfigError(str(exc)) if isinstance(exc, LinkConfigError) else exc)
        reading = self.worker.take_reading()
        if reading is not None:
            self._publish_reading(*reading)
        _, changed = self.worker.status()
        if changed:
            self._publish_status()

    def _publish_reading(self, raw: list[int], stamp_ns: int) -> None:
        self.pub.publish(self.link_side.reading(self.step, self.calibration.apply(raw),
                                                stamp_ns))
        self.step += 1
        self.counters['published'] += 1

    # ----- status --------------------------------------------------------------------
    def status(self) -> dict:
        link, _ = self.worker.status()
        return {
            'robot': self.cfg.robot_name, 'backend': self.backend.name, 'port': self.cfg.port,
            'link_up': link['link_up'], 'step': self.step, 'wheels_units': link['wheels_units'],
            'watchdog_active': link['watchdog_active'],
            'counters': {**self.counters, **link['counters']},
            'last_error': link['last_error'], 'busy_s': link['busy_s'],
        }

    def _publish_status(self) -> None:
        status = self.status()
        self.status_pub.publish(String(data=json.dumps(status, sort_keys=True)))
        now = self.get_clock().now().nanoseconds * 1e-9
        counters = status['counters']
        errors = {k: v for k, v in counters.items() if k != 'published'}
        if errors != {k: v for k, v in self._logged_counters.items() if k != 'published'} \
                and now - self._last_log >= 10.0:
            self._last_log = now
            self._logged_counters = dict(counters)
            self.get_logger().info('counters: ' + json.dumps(counters, sort_keys=True))

    def shutdown(self) -> None:
        """Stop the worker, which stops the motors (shutdown path; never raises, and
        never waits more than SHUTDOWN_WAIT_S for a hanging port)."""
        if self.worker is None:
            return
        if not self.worker.stop(SHUTDOWN_WAIT_S):
            # print, not the logger: at shutdown the context (and /rosout) may be gone.
            print(f'hw_bridge: serial link busy at shutdown (port {self.cfg.port} hangs): '
                  f'motors not confirmed stopped after {SHUTDOWN_WAIT_S} s', file=sys.stderr,
                  flush=True)



def spin_until_finished(node: HardwareBridge) -> int:
    """Serve the node until its run is over (``finished``): exit 0."""
    executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        next_check = 0.0
        while rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            if now >= next_check:
                if node.finished():
                    return 0
                next_check = now + 0.5
        return 0
    finally:
        executor.remove_node(node)
        executor.shutdown()


def main(args: list[str] | None = None) -> int:
    return run_node('hw_bridge', HardwareBridge, spin_until_finished,
                    cleanup=HardwareBridge.shutdown, config_errors=(ConfigError,), args=args)


if __name__ == '__main__':
    sys.exit(main())
