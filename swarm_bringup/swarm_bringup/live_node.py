"""The live view of a ros-engine run: a node that reads the swarm's topics and the run
folder's records and serves them to Foxglove (``live.LiveView``; channels and layout
there). A separate process, started beside the run:

    python -m swarm_bringup.live_node RUN_DIR [--port 8765] [--host 127.0.0.1]
        [--source markers|topics] [--scene-hz 10] [--record FILE.mcap]

It reads RUN_DIR/experiment.yaml (robots, arena side, profile). The scene comes from
``/swarm/markers`` (``--source markers``, default: the sim bridge's poses and IR
activations, throttled at the bridge to 10 Hz wall, so the viewer costs the run one
message per period) or, where no sim bridge publishes markers (the hardware world:
``--source topics``), from best-effort depth-1 readers of ``/tracking/poses`` and
``/robot_<k>/proximity`` taken at most ``--scene-hz`` times per wall second (every sample
still reaches the reader: a cost per step). Always: ``/robot_<k>/status`` (phase,
neighbours), ``/bridge/status`` (RTF), ``/rosout`` (log lines), and the series from
RUN_DIR/robot_<k>.jsonl (``live.RecordTail``). A port in use ends it at once with one
line (exit 2). It ends on SIGINT/SIGTERM.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .live import (DEFAULT_HOST, DEFAULT_PORT, SCENE_HZ, LiveError, LiveView, RecordTail,
                   view_for_run)

RECORDS_POLL_S = 0.5


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='live_node', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('run', help='the run folder (its experiment.yaml and robot_<k>.jsonl)')
    ap.add_argument('--port', type=int, default=DEFAULT_PORT, help='WebSocket port (8765)')
    ap.add_argument('--host', default=DEFAULT_HOST, help='listen address (127.0.0.1)')
    ap.add_argument('--source', choices=('markers', 'topics'), default='markers',
                    help='where the scene comes from (markers: /swarm/markers of the sim '
                         'bridge; topics: /tracking/poses and the proximity topics)')
    ap.add_argument('--scene-hz', type=float, default=SCENE_HZ,
                    help='with --source topics: scene messages per wall second at most (10)')
    ap.add_argument('--record', help='also write the live channels into this MCAP file')
    return ap


class LiveNode:
    """Topics -> LiveView (thin: only translates messages)."""

    def __init__(self, context: Any, view: LiveView, run: Path, scene_hz: float,
                 source: str = 'markers') -> None:
        from rcl_interfaces.msg import Log
        from rclpy.node import Node
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from swarm_msgs.msg import BridgeStatus, LearnerStatus, Proximity, TrackedPoses
        from visualization_msgs.msg import MarkerArray

        from swarm_pso_node.ros import qos
        from swarm_pso_node.ros.waitloop import WaitLoop
        self.view = view
        self.node = Node('live_view', context=context)
        self.loop = WaitLoop(self.node)
        self.tail = RecordTail(run, view.names)
        self.rtf = float('nan')
        self.prox: dict[int, np.ndarray] = {}
        every = 1.0 / scene_hz if scene_hz > 0 else 0.0
        # Best effort, depth 1: the viewer takes the latest sample and costs the bridge no
        # acknowledgements or repairs; taken at most every scene period.
        latest = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                            reliability=ReliabilityPolicy.BEST_EFFORT)
        noop = lambda _m: None  # noqa: E731 (the loop takes them)

        def add(msg_type: Any, topic: str, handler: Any, profile: Any, interval: float) -> None:
            sub = self.node.create_subscription(msg_type, topic, noop, profile)
            self.loop.add(sub, handler, min_interval_s=interval)

        if source == 'markers':
            add(MarkerArray, qos.MARKERS, self._on_markers, qos.MARKERS_QOS, 0.0)
        else:
            add(TrackedPoses, qos.TRACKING, self._on_poses, latest, every)
            for k, name in enumerate(view.names):
                add(Proximity, qos.robot_topic(name, qos.PROXIMITY),
                    lambda m, k=k: self.prox.__setitem__(k, np.asarray(m.values)), latest, every)
        for k, name in enumerate(view.names):
            add(LearnerStatus, qos.robot_topic(name, qos.STATUS), self._on_status,
                qos.STATUS_QOS, 0.0)
        add(BridgeStatus, qos.BRIDGE_STATUS, self._on_bridge, qos.STATUS_QOS, 0.0)
        add(Log, '/rosout', self._on_log, QoSProfile(depth=100), 0.0)
        self.next_records = 0.0

    def _on_poses(self, m: Any) -> None:
        index = {n: k for k, n in enumerate(self.view.names)}
        poses = np.zeros((len(self.view.names), 3))
        for p in m.poses:
            if p.name in index:
                poses[index[p.name]] = (p.x, p.y, p.theta)
        prox = None
        if len(self.prox) == len(self.view.names) and len(self.view.bearings):
            prox = np.array([self.prox[k] for k in range(len(self.view.names))])
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        self.view.poses(t, poses, prox)

    def _on_markers(self, m: Any) -> None:
        from sim_bridge.markers import decode
        t, names, poses, acts = decode(m)
        index = {n: k for k, n in enumerate(names)}
        if not all(n in index for n in self.view.names):
            return
        order = [index[n] for n in self.view.names]
        prox = np.array([acts[i] for i in order]) if all(acts[i] for i in order) else None
        self.view.poses(t * 1e-9, np.array([poses[i] for i in order]), prox)

    def _on_status(self, m: Any) -> None:
        self.view.status(m.robot, m.phase, list(m.neighbours))

    def _on_bridge(self, m: Any) -> None:
        self.rtf = float(m.real_time_factor)

    def _on_log(self, m: Any) -> None:
        if m.name != 'live_view':
            level = {10: 'debug', 20: 'info', 30: 'warning', 40: 'error', 50: 'fatal'}.get(
                int(m.level), 'info')
            self.view.log(m.msg, level, m.name)

    def spin_once(self, timeout_s: float) -> None:
        now = time.monotonic()
        if now >= self.next_records:
            self.tail.poll(self.view, self.rtf)
            self.next_records = now + RECORDS_POLL_S
        self.loop.spin_once(min(timeout_s, max(self.next_records - now, 0.0)))

    def destroy(self) -> None:
        self.loop.destroy()
        self.node.destroy_node()


def main(argv: Optional[list[str]] = None) -> int:
    args = _parser().parse_args(argv)
    if not (0 < args.port < 65536):
        print(f'live_node: error: --port {args.port}: expected 1-65535', file=sys.stderr)
        return 2
    if not (math.isfinite(args.scene_hz) and args.scene_hz > 0):
        print('live_node: error: --scene-hz must be > 0', file=sys.stderr)
        return 2
    try:
        # Markers are throttled at the bridge: the view sends each one.
        view = view_for_run(args.run, port=args.port, host=args.host,
                            scene_hz=args.scene_hz if args.source == 'topics' else 0.0,
                            record=args.record)
    except (ValueError, LiveError) as exc:
        print(f'live_node: error: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    import signal
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    node = LiveNode(ctx, view, Path(args.run), args.scene_hz, args.source)
    print(f'live view: ws://{args.host}:{view.port} (Foxglove: open connection, layout '
          'viz/foxglove_layout.json)', flush=True)
    try:
        while not stop:
            node.spin_once(0.1)
        node.tail.poll(view, node.rtf)
    finally:
        node.destroy()
        view.close()
        ctx.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
