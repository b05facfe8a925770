"""What RViz2 draws of a run: the robots as ``visualization_msgs/MarkerArray`` on
``/swarm/markers`` (``qos.MARKERS``), in the ``arena`` frame of ``/tracking/poses``.

Per robot ``k``: an arrow (namespace ``robots``, id k) at the tracked pose pointing along
the heading, its name above it (``names``, id k) and its IR rays (``ir``, id k: a line
list, one segment per sensor from the body along the sensor's bearing, ``ir_range`` long,
coloured by activation a in [0, 1] as (r, g, b) = (a, 1 - a, 0)); once per message the
arena's walls (``arena``, id 0). The markers carry the stamp of the step whose poses they
show, so a reader can match them with ``/tracking/poses``. ``decode`` reads poses and
activations back (the live view's source: throttled here, at the bridge, so a viewer
costs the run one message per period, not one per robot and step).

The same poses as TF frames on ``/tf`` (``TfFrames``; the frames and the message are
``swarm_pso_node.ros.tf_frames``'s, shared with the hardware world's pose adapter).

Throttled (``MARKER_PERIOD_S`` wall) and only built while someone subscribes: a run
nobody watches pays one subscriber count per period.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from swarm_pso_node.ros import qos, tf_frames

MARKER_PERIOD_S = tf_frames.PERIOD_S          # 10 Hz wall
FRAME = tf_frames.FRAME                       # 'arena'


def _colour(k: int) -> tuple[float, float, float]:
    # matplotlib's tab10, as in trajectories.png, so a robot keeps its colour.
    tab10 = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
             (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5),
             (0.74, 0.74, 0.13), (0.09, 0.75, 0.81))
    return tab10[k % len(tab10)]


def build(names: Sequence[str], radius: float, side: float,
          bearings: Sequence[float] = (), ir_range: float = 0.1) -> MarkerArray:
    """The markers of these robots, filled in place by ``fill`` (never reallocated)."""
    arr = MarkerArray()
    n_rays = len(bearings)
    for k, name in enumerate(names):
        r, g, b = _colour(k)
        arrow = Marker(ns='robots', id=k, type=Marker.ARROW, action=Marker.ADD)
        arrow.header.frame_id = FRAME
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 3.0 * radius, 1.2 * radius, 1.2 * radius
        arrow.color.r, arrow.color.g, arrow.color.b, arrow.color.a = r, g, b, 1.0
        text = Marker(ns='names', id=k, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text=name)
        text.header.frame_id = FRAME
        text.scale.z = 0.05
        text.color.r = text.color.g = text.color.b = text.color.a = 1.0
        ir = Marker(ns='ir', id=k, type=Marker.LINE_LIST, action=Marker.ADD)
        ir.header.frame_id = FRAME
        ir.scale.x = 0.004
        ir.color.a = 1.0
        ir.pose.orientation.w = 1.0
        ir.points = [Point() for _ in range(2 * n_rays)]
        ir.colors = [ColorRGBA(a=1.0) for _ in range(2 * n_rays)]
        arr.markers += [arrow, text, ir]
    walls = Marker(ns='arena', id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    walls.header.frame_id = FRAME
    walls.scale.x = 0.01
    walls.color.r = walls.color.g = walls.color.b = 0.8
    walls.color.a = 1.0
    h = side / 2
    walls.points = [Point(x=x, y=y, z=0.0) for x, y in ((-h, -h), (h, -h), (h, h), (-h, h), (-h, -h))]
    walls.pose.orientation.w = 1.0
    arr.markers.append(walls)
    return arr


def fill(arr: MarkerArray, sec: int, nsec: int, poses: Any, proximity: Any = None,
         height: float = 0.05, radius: float = 0.0, bearings: Sequence[float] = (),
         ir_range: float = 0.1) -> MarkerArray:
    """Put the poses ((N, 3): x, y, theta) and IR activations ((N, S)) of step
    ``sec.nsec`` into ``arr``."""
    n = (len(arr.markers) - 1) // 3
    acts = proximity.tolist() if proximity is not None else None
    for k, (x, y, th) in enumerate(poses.tolist()[:n]):
        arrow, text, ir = arr.markers[3 * k:3 * k + 3]
        for m in (arrow, text, ir):
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
            m.pose.position.x, m.pose.position.y = x, y
        arrow.pose.position.z = height / 2
        text.pose.position.z = height + 0.05
        arrow.pose.orientation.z, arrow.pose.orientation.w = math.sin(th / 2), math.cos(th / 2)
        text.pose.orientation.w = 1.0
        if acts is not None:
            for i, (b, a) in enumerate(zip(bearings, acts[k])):
                c, s = math.cos(th + b), math.sin(th + b)
                p0, p1 = ir.points[2 * i], ir.points[2 * i + 1]
                p0.x, p0.y, p0.z = x + radius * c, y + radius * s, height / 2
                p1.x, p1.y, p1.z = p0.x + ir_range * c, p0.y + ir_range * s, height / 2
                a = min(max(float(a), 0.0), 1.0)
                for col in (ir.colors[2 * i], ir.colors[2 * i + 1]):
                    col.r, col.g, col.b = a, 1.0 - a, 0.0
    walls = arr.markers[-1]
    walls.header.stamp.sec, walls.header.stamp.nanosec = sec, nsec
    return arr


def decode(arr: MarkerArray) -> tuple[int, list[str], list[tuple[float, float, float]],
                                      list[list[float]]]:
    """(stamp ns, robot names, poses (x, y, theta), IR activations per robot) of a
    MarkerArray of ``build``/``fill``."""
    arrows = {m.id: m for m in arr.markers if m.ns == 'robots'}
    names = {m.id: m.text for m in arr.markers if m.ns == 'names'}
    rays = {m.id: [c.r for c in m.colors[::2]] for m in arr.markers if m.ns == 'ir'}
    ids = sorted(arrows)
    poses = [(arrows[i].pose.position.x, arrows[i].pose.position.y,
              2.0 * math.atan2(arrows[i].pose.orientation.z, arrows[i].pose.orientation.w))
             for i in ids]
    stamp = arr.markers[0].header.stamp if arr.markers else None
    t = stamp.sec * 1_000_000_000 + stamp.nanosec if stamp is not None else 0
    return t, [names.get(i, f'robot_{i}') for i in ids], poses, [rays.get(i, []) for i in ids]


class MarkerPublisher:
    """The bridge's /swarm/markers publisher: ``maybe(now, sec, nsec, poses)`` every step."""

    def __init__(self, node: Any, names: Sequence[str], radius: float, side: float,
                 height: float = 0.05, bearings: Sequence[float] = (),
                 ir_range: float = 0.1) -> None:
        self.pub = node.create_publisher(MarkerArray, qos.MARKERS, qos.MARKERS_QOS)
        self.arr = build(names, radius, side, bearings, ir_range)
        self.shape = dict(height=height, radius=radius, bearings=tuple(bearings),
                          ir_range=ir_range)
        self.next = 0.0
        self.published = 0

    def maybe(self, now: float, sec: int, nsec: int, poses: Any, proximity: Any = None) -> None:
        if now < self.next:
            return
        self.next = now + MARKER_PERIOD_S
        if self.pub.get_subscription_count() == 0:
            return
        self.pub.publish(fill(self.arr, sec, nsec, poses, proximity, **self.shape))
        self.published += 1


class TfFrames:
    """The sim bridge's /tf: ``maybe(now, sec, nsec, poses)`` every step, poses (N, 3)
    in robot order (``tf_frames``: throttled like the markers)."""

    def __init__(self, node: Any, names: Sequence[str]) -> None:
        self.tf = tf_frames.TfPublisher(node)
        self.msg = tf_frames.build(names)

    def maybe(self, now: float, sec: int, nsec: int, poses: Any) -> None:
        if self.tf.due(now):
            self.tf.publish(tf_frames.fill(self.msg, sec, nsec, poses.tolist()))
