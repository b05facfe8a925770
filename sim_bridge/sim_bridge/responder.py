"""A trivial robot controller for benchmarks and tests of the bridge.

Runs in ``/robot_<k>`` and answers every ``proximity`` reading at once with a
``cmd_vel`` carrying the same stamp (lockstep), like a learner with no learning:

* ``behaviour: braitenberg`` (default): obstacle avoider from the profile's IR bearings;
* ``behaviour: constant``: both wheels at ``speed``;
* ``behaviour: stop``: wheels 0.

It is as lean as the bridge's hot path (a WaitLoop and raw CDR bytes by default), so a
benchmark measures the bridge and DDS, not the responder.

    python -m sim_bridge.responder --ros-args -r __ns:=/robot_0 -p behaviour:=constant

With ``keys_file`` (the run's keys, swarm_pso_node/auth.py) its commands carry the
robot's tag in the reading's session like a learner's (swarm_pso_node/links.py), so an
authenticating bridge accepts them (the readings are not verified: a benchmark tool).
"""
from __future__ import annotations

import sys
import time
from typing import Optional

import numpy as np
from swarm_pso_node.ros.node_main import run_node
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from swarm_msgs.msg import Proximity

from swarm_pso_node import auth, links
from swarm_pso_node.ros import cdr
from swarm_pso_node.learning.drive import wheels_to_twist
from swarm_pso_node.learning.robot_profile import load_profile
from swarm_pso_node.ros.qos import COMMAND_QOS, SENSOR_QOS
from swarm_pso_node.ros import qos
from swarm_pso_node.ros.waitloop import WaitLoop

BEHAVIOURS = ('braitenberg', 'constant', 'stop')


class Responder(Node):
    """Answers each proximity reading with a cmd_vel of the same stamp."""

    def __init__(self) -> None:
        super().__init__('responder')
        try:
            self.behaviour = self.declare_parameter(
                'behaviour', 'braitenberg',
                ParameterDescriptor(description="'braitenberg', 'constant' or 'stop'")).value
            self.speed = self.declare_parameter(
                'speed', 0.6, ParameterDescriptor(
                    description='forward wheel speed, fraction of the max speed',
                    floating_point_range=[FloatingPointRange(from_value=-1.0, to_value=1.0)])
            ).value
            profile_name = self.declare_parameter(
                'profile', 'khepera3',
                ParameterDescriptor(description='robot profile name or YAML path')).value
            self.raw = self.declare_parameter(
                'raw_transport', True,
                ParameterDescriptor(description='answer from raw CDR bytes')).value
            keys_file = self.declare_parameter(
                'keys_file', '', ParameterDescriptor(
                    description="sign commands with this robot's link key, from its "
                                "learner's key file keys/<robot>.keys ('': unsigned)")).value
        except ParameterException as exc:
            raise ValueError(str(exc)) from None
        if self.behaviour not in BEHAVIOURS:
            raise ValueError(f'behaviour must be one of {BEHAVIOURS}, got {self.behaviour!r}')
        profile = load_profile(profile_name)
        self.max_speed = profile.max_speed
        self.wheel_base = profile.wheel_base
        bearings = np.asarray(profile.ir_bearings, dtype=float)
        # Braitenberg: an obstacle on the left (bearing > 0) speeds up the left wheel;
        # frontal obstacles slow both down and turn on the spot.
        self._side = np.sin(bearings) * (np.cos(bearings) > -0.2)
        self._front = np.clip(np.cos(bearings), 0.0, None) ** 4

        robot = self.get_namespace().strip('/') or 'robot'
        # It stands in for robot <k>'s learner, so it takes that learner's key file.
        ring = auth.load_own(keys_file, robot) if keys_file else None
        self.key = ring.link(robot) if ring is not None else None
        self.cmd = TwistStamped()
        self.cmd.header.frame_id = f'{robot}/base_link'
        self.frame = self.cmd.header.frame_id
        self.pub = self.create_publisher(TwistStamped, qos.CMD_VEL, COMMAND_QOS)
        self.loop = WaitLoop(self)
        sub = self.create_subscription(Proximity, qos.PROXIMITY, lambda _m: None, SENSOR_QOS,
                                       raw=self.raw)
        self.loop.add(sub, self._on_raw if self.raw else self._on_msg)
        if self.raw:
            self._template = cdr.TwistStampedTemplate(self.frame, self.key)
            cdr.check(self.get_logger().warning, ('proximity', 'twist_stamped'))
        self.answered = 0
        self.rejected = 0                # malformed readings (counted, not answered)
        self._cpu0: Optional[float] = None
        self._thread0 = 0.0

    def _wheels(self, values: np.ndarray) -> tuple[float, float]:
        if self.behaviour == 'stop':
            return 0.0, 0.0
        if self.behaviour == 'constant' or values.size != self._side.size:
            return self.speed, self.speed
        turn = float(self._side @ values)
        front = min(float(self._front @ values), 1.0)
        base = self.speed * (1.0 - front)
        return (max(-1.0, min(1.0, base + 1.5 * turn + front)),
                max(-1.0, min(1.0, base - 1.5 * turn - front)))

    def _twist(self, values: np.ndarray) -> tuple[float, float]:
        left, right = self._wheels(values)
        return wheels_to_twist(left, right, self.max_speed, self.wheel_base)

    def _on_raw(self, data: bytes) -> None:
        if self._cpu0 is None:
            self._cpu0 = time.process_time()
            self._thread0 = time.thread_time()
        try:
            stamp, _step, values, _true, session, _auth = cdr.parse_proximity_auth(data)
        except cdr.CdrError:
            self.rejected += 1
            return
        v, w = self._twist(values if self.behaviour == 'braitenberg' else self._side[:0])
        # The stamp is echoed bit for bit.
        # Tagged in the reading's session, unverified: it stands for a learner's cost of
        # answering, the bridge is what is measured.
        self.pub.publish(self._template.set(stamp, v, w, session))
        self.answered += 1

    def _on_msg(self, msg: Proximity) -> None:
        if self._cpu0 is None:
            self._cpu0 = time.process_time()
            self._thread0 = time.thread_time()
        v, w = self._twist(np.asarray(msg.values, dtype=float))
        self.cmd.header.stamp = msg.header.stamp
        self.cmd.twist.linear.x = v
        self.cmd.twist.angular.z = w
        if self.key is not None:
            tag = links.command_tag(self.key, bytes(msg.session), cdr.stamp_of(msg.header.stamp),
                                    v, w)
            self.cmd.header.frame_id = f'{self.frame}{links.CMD_TAG_SEP}{tag}'
        self.pub.publish(self.cmd)
        self.answered += 1

    def report(self) -> None:
        """Log how much CPU an answer cost (benchmarks: where the time goes)."""
        if self._cpu0 is not None and self.answered > 1:
            n = self.answered - 1
            cpu = (time.process_time() - self._cpu0) / n * 1e6
            main = (time.thread_time() - self._thread0) / n * 1e6
            # print, not the logger: at shutdown the context (and /rosout) is gone.
            print(f'{self.get_namespace().strip("/")}: answered {self.answered} readings '
                  f'({self.rejected} malformed ones rejected), '
                  f'{cpu:.0f} us CPU each ({main:.0f} us in the Python thread, the rest in '
                  'DDS)', file=sys.stderr, flush=True)

    def spin(self) -> None:
        while True:
            self.loop.spin_once(1.0)



def _cleanup(node: Responder) -> None:
    node.report()
    node.loop.destroy()


def main(args: Optional[list[str]] = None) -> int:
    return run_node('responder', Responder, Responder.spin, cleanup=_cleanup,
                    config_errors=(ValueError,), args=args, own_signals=True)


if __name__ == '__main__':
    sys.exit(main())
