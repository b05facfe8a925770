"""The robots as TF frames on ``/tf`` (``qos.TF``, ``tf2_msgs/TFMessage``), for RViz2: one
transform per robot, parent ``arena`` (the frame of ``/tracking/poses``), child
``<name>/base_link``, at the tracked pose (z = 0, yaw = heading), stamped with the step or
tracking time it shows. Published by the sim bridge and by the hardware world's pose
adapter, throttled (``PERIOD_S`` wall) and only while someone subscribes. Where the PyPI
wheels have no tf2_msgs, ros2_ws builds upstream's message (msgs/vendor/tf2_msgs)."""
from __future__ import annotations

import math
from typing import Any, Sequence

from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from swarm_pso_node.ros import qos

FRAME = 'arena'
PERIOD_S = 0.1                 # 10 Hz wall, as /swarm/markers


def child_frame(name: str) -> str:
    """The TF frame of robot ``name`` (``robot_<k>/base_link``, REP 105's body frame)."""
    return f'{name}/base_link'


def build(names: Sequence[str], parent: str = FRAME) -> TFMessage:
    """One transform ``parent`` -> ``<name>/base_link`` per robot, filled by ``fill``."""
    msg = TFMessage()
    for name in names:
        t = TransformStamped(child_frame_id=child_frame(name))
        t.header.frame_id = parent
        t.transform.rotation.w = 1.0
        msg.transforms.append(t)
    return msg


def fill(msg: TFMessage, sec: int, nsec: int, poses: Sequence[Sequence[float]]) -> TFMessage:
    """Put the poses (x, y, theta per robot, in ``build``'s order) of time ``sec.nsec``
    into ``msg`` (z = 0: the frame is the robot's footprint on the floor)."""
    for t, (x, y, th) in zip(msg.transforms, poses):
        t.header.stamp.sec, t.header.stamp.nanosec = sec, nsec
        t.transform.translation.x, t.transform.translation.y = float(x), float(y)
        t.transform.rotation.z = math.sin(float(th) / 2)
        t.transform.rotation.w = math.cos(float(th) / 2)
    return msg


def decode(msg: TFMessage) -> dict[str, tuple[str, int, tuple[float, float, float]]]:
    """child frame -> (parent frame, stamp ns, pose (x, y, theta)) of a TFMessage."""
    out = {}
    for t in msg.transforms:
        q, p = t.transform.rotation, t.transform.translation
        stamp = t.header.stamp.sec * 1_000_000_000 + t.header.stamp.nanosec
        out[t.child_frame_id] = (t.header.frame_id, stamp,
                                 (p.x, p.y, 2.0 * math.atan2(q.z, q.w)))
    return out


class TfPublisher:
    """A node's /tf publisher: ``due(now)`` says whether to publish now (at most every
    ``PERIOD_S`` of ``now``, wall seconds, and only while someone subscribes)."""

    def __init__(self, node: Any) -> None:
        self.pub = node.create_publisher(TFMessage, qos.TF, qos.TF_QOS)
        self.next = 0.0
        self.published = 0

    def due(self, now: float) -> bool:
        if now < self.next:
            return False
        self.next = now + PERIOD_S
        return self.pub.get_subscription_count() > 0

    def publish(self, msg: TFMessage) -> None:
        self.pub.publish(msg)
        self.published += 1
