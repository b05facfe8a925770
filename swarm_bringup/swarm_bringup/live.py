"""The live view of a run in Foxglove (ROS-free): a Foxglove WebSocket server
(foxglove-sdk) that the Foxglove app opens at ``ws://HOST:PORT`` (default 127.0.0.1:8765),
with the layout ``viz/foxglove_layout.json``.

Any engine feeds it through the same plain-Python hook, ``LiveView``:

=====================  ===============================  ====================================
channel                schema                           what
=====================  ===============================  ====================================
``/live/scene``        foxglove.SceneUpdate (protobuf)  walls; per robot its body coloured
                                                        by phase, heading arrow, name, IR
                                                        rays coloured by activation;
                                                        neighbour links
``/live/tf``           foxglove.FrameTransforms         ``arena`` -> ``robot_<k>``
``/live/robot_<k>``    JSON                             per evaluation: fitness, best
                                                        personal-best estimate, iteration
``/live/swarm``        JSON                             per iteration: best and mean personal
                                                        best, diversity; RTF
``/live/log``          foxglove.Log                     the run's log lines
=====================  ===============================  ====================================

Throttled: the scene and the transforms go out at most ``scene_hz`` times per wall second
(``poses`` drops what comes in between, so a caller may hand it every step; 0: every call,
for sources throttled already, such as the bridge's /swarm/markers); series and
logs are a few messages per iteration. Nothing is encoded while no client is connected
and nothing is recorded (``has_sinks``).

``record`` also writes every channel into an MCAP file (foxglove's own writer), which
Foxglove replays with the same layout; ``merge_into_bag`` puts such a recording into a
run's rosbag2 bag (``run_swarm.sh --record --live``).

Feeds: ``live_node`` (the ros engine: a separate process reading the topics and the run
folder's records), ``RecordTail`` (any engine, any process: the series from
``robot_<k>.jsonl``), ``EngineFeed`` (``run_swarm.sh --engine inprocess|batch --live``:
the engine's per-step hook, its records and progress lines, in its own process).
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np

DEFAULT_PORT = 8765
DEFAULT_HOST = '127.0.0.1'
SCENE_HZ = 10.0
FRAME = 'arena'
TOPICS = {'scene': '/live/scene', 'tf': '/live/tf', 'swarm': '/live/swarm', 'log': '/live/log'}

# Phases of swarm_msgs/LearnerStatus as body colours (r, g, b).
PHASE_COLOURS = {
    'evaluating': (0.20, 0.55, 0.95),    # learning: blue
    'waiting': (0.60, 0.60, 0.60),       # waiting for the neighbours: grey
    'final_wait': (0.60, 0.60, 0.60),
    'pool_wait': (0.60, 0.60, 0.60),
    'pool_test': (0.95, 0.65, 0.10),     # re-test of the final pool: orange
    'final_test': (0.90, 0.20, 0.20),    # final test: red
    'deploy': (0.30, 0.80, 0.30),        # running the chosen controller: green
    'done': (0.15, 0.15, 0.15),          # finished: dark
}
UNKNOWN_PHASE = (1.0, 1.0, 1.0)


class LiveError(RuntimeError):
    """The live view could not start (one line: e.g. the port is in use)."""


def robot_topic(name: str) -> str:
    return f'/live/{name}'


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def _series_schema(name: str, fields: dict[str, str]) -> Any:
    """A named JSON schema (Foxglove's plots offer the fields)."""
    import foxglove
    doc = {'type': 'object', 'properties': {k: {'type': v} for k, v in fields.items()}}
    return foxglove.Schema(name=name, encoding='jsonschema', data=json.dumps(doc).encode())


class LiveView:
    """Serve a run to Foxglove. ``names``: the robots; ``side``: arena side (m);
    ``radius`` and ``ir_bearings`` (rad) / ``ir_range`` (m) of the robot profile."""

    def __init__(self, names: Sequence[str], side: float, radius: float,
                 ir_bearings: Sequence[float] = (), ir_range: float = 0.1, *,
                 port: int = DEFAULT_PORT, host: str = DEFAULT_HOST, scene_hz: float = SCENE_HZ,
                 record: Optional[str | Path] = None, name: str = 'swarm run') -> None:
        import foxglove
        from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel
        self.names = list(names)
        self.side = float(side)
        self.radius = float(radius)
        self.bearings = np.asarray(ir_bearings, dtype=float)
        self.ir_range = float(ir_range)
        self.period = 1.0 / scene_hz if scene_hz > 0 else 0.0
        self._next = 0.0
        self.phase = {n: '' for n in self.names}
        self.neighbours: dict[str, list[str]] = {n: [] for n in self.names}
        self.scenes_sent = 0
        self.ctx = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=name, host=host, port=port, context=self.ctx)
        except RuntimeError as exc:
            why = 'in use' if 'in use' in str(exc) else str(exc).split(':')[-1].strip()
            raise LiveError(f'live view: cannot serve on {host}:{port}: {why} '
                            f'(give another port: --live PORT)') from None
        self.port = self.server.port
        self.scene = SceneUpdateChannel(TOPICS['scene'], context=self.ctx)
        self.tf = FrameTransformsChannel(TOPICS['tf'], context=self.ctx)
        self.logs = LogChannel(TOPICS['log'], context=self.ctx)
        swarm_fields = {'sim_time': 'number', 'iteration': 'integer', 'best_estimate': 'number',
                        'mean_estimate': 'number', 'diversity': 'number', 'rtf': 'number'}
        robot_fields = {'sim_time': 'number', 'iteration': 'integer', 'fitness': 'number',
                        'best_estimate': 'number', 'phase': 'string'}
        self.swarm_ch = foxglove.Channel(TOPICS['swarm'], context=self.ctx, message_encoding='json',
                                         schema=_series_schema('swarm_series', swarm_fields))
        self.robot_ch = {n: foxglove.Channel(robot_topic(n), context=self.ctx,
                                             message_encoding='json',
                                             schema=_series_schema('robot_series', robot_fields))
                         for n in self.names}
        self.mcap = foxglove.open_mcap(str(record), allow_overwrite=True, context=self.ctx) \
            if record is not None else None
        self._static = self._walls()

    # ------------------------------------------------------------------ the hook
    def poses(self, sim_time: float, poses: Any, proximity: Any = None,
              now: Optional[float] = None) -> bool:
        """Poses ((N, 3): x, y, theta in the arena frame) of sim time ``sim_time`` and the IR
        activations ((N, S) in [0, 1], optional). Sent if the throttle allows and someone
        listens; returns whether it was sent."""
        now = time.monotonic() if now is None else now
        if not self.due(now):
            return False
        self._next = now + self.period
        from foxglove.messages import (FrameTransform, FrameTransforms, Quaternion,
                                       SceneUpdate, Timestamp, Vector3)
        ns = _ns(sim_time)
        stamp = Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)
        p = np.asarray(poses, dtype=float)
        prox = None if proximity is None else np.asarray(proximity, dtype=float)
        entities = [self._static(stamp)]
        entities += [self._robot(k, p[k], None if prox is None else prox[k], stamp)
                     for k in range(min(len(self.names), len(p)))]
        entities.append(self._links(p, stamp))
        self.scene.log(SceneUpdate(entities=entities), log_time=time.time_ns())
        self.tf.log(FrameTransforms(transforms=[FrameTransform(
            timestamp=stamp, parent_frame_id=FRAME, child_frame_id=n,
            translation=Vector3(x=x, y=y, z=0.0),
            rotation=Quaternion(z=math.sin(th / 2), w=math.cos(th / 2)))
            for n, (x, y, th) in zip(self.names, p.tolist())]))
        self.scenes_sent += 1
        return True

    def due(self, now: Optional[float] = None) -> bool:
        """Whether ``poses`` would send a scene now (the throttle allows, someone listens):
        a per-step caller asks this first and builds nothing in between."""
        now = time.monotonic() if now is None else now
        return now >= self._next and self.scene.has_sinks()

    def status(self, robot: str, phase: str, neighbours: Iterable[str] = ()) -> None:
        """A robot's phase (body colour) and current neighbourhood (links)."""
        if robot in self.phase:
            self.phase[robot] = phase
            self.neighbours[robot] = [n for n in neighbours if n in self.phase and n != robot]

    def evaluation(self, robot: str, sim_time: float, fitness: float, iteration: int,
                   best_estimate: float = float('nan')) -> None:
        """One evaluation of a robot: its fitness and its best personal-best estimate."""
        ch = self.robot_ch.get(robot)
        if ch is not None:
            ch.log(_finite({'sim_time': sim_time, 'iteration': int(iteration),
                            'fitness': fitness, 'best_estimate': best_estimate,
                            'phase': self.phase.get(robot, '')}))

    def swarm(self, sim_time: float, iteration: int = -1, best: float = float('nan'),
              mean: float = float('nan'), diversity: float = float('nan'),
              rtf: float = float('nan')) -> None:
        """Swarm series: best and mean personal-best estimate, diversity, RTF."""
        self.swarm_ch.log(_finite({'sim_time': sim_time, 'iteration': int(iteration),
                                   'best_estimate': best, 'mean_estimate': mean,
                                   'diversity': diversity, 'rtf': rtf}))

    def log(self, text: str, level: str = 'info', name: str = 'run') -> None:
        from foxglove.messages import Log, LogLevel, Timestamp
        lv = {'debug': LogLevel.Debug, 'warning': LogLevel.Warning, 'warn': LogLevel.Warning,
              'error': LogLevel.Error, 'fatal': LogLevel.Fatal}.get(level.lower(), LogLevel.Info)
        ns = time.time_ns()
        self.logs.log(Log(timestamp=Timestamp(ns // 1_000_000_000, ns % 1_000_000_000),
                          level=lv, message=text, name=name))

    def close(self) -> None:
        """Stop serving and finish the recording (idempotent)."""
        if self.mcap is not None:
            self.mcap.close()
            self.mcap = None
        if self.server is not None:
            self.server.stop()
            self.server = None

    # ----------------------------------------------------------------- the scene
    def _walls(self):
        from foxglove.messages import (Color, LinePrimitive, LinePrimitiveLineType, Point3,
                                       SceneEntity)
        h = self.side / 2
        pts = [Point3(x=x, y=y, z=0.0) for x, y in ((-h, -h), (h, -h), (h, h), (-h, h))]
        line = LinePrimitive(type=LinePrimitiveLineType.LineLoop, thickness=0.01, points=pts,
                             color=Color(r=0.85, g=0.85, b=0.85, a=1.0))
        return lambda stamp: SceneEntity(timestamp=stamp, frame_id=FRAME, id='arena',
                                         lines=[line])

    def _robot(self, k: int, pose: np.ndarray, act: Optional[np.ndarray], stamp: Any):
        from foxglove.messages import (ArrowPrimitive, Color, CylinderPrimitive, LinePrimitive,
                                       LinePrimitiveLineType, Point3, Pose, Quaternion,
                                       SceneEntity, TextPrimitive, Vector3)
        name = self.names[k]
        x, y, th = (float(v) for v in pose)
        r, g, b = PHASE_COLOURS.get(self.phase.get(name, ''), UNKNOWN_PHASE)
        q = Quaternion(z=math.sin(th / 2), w=math.cos(th / 2))
        body = CylinderPrimitive(pose=Pose(position=Vector3(x=x, y=y, z=0.02), orientation=q),
                                 size=Vector3(x=2 * self.radius, y=2 * self.radius, z=0.04),
                                 bottom_scale=1.0, top_scale=1.0, color=Color(r=r, g=g, b=b, a=0.9))
        arrow = ArrowPrimitive(pose=Pose(position=Vector3(x=x, y=y, z=0.045), orientation=q),
                               shaft_length=1.5 * self.radius, shaft_diameter=0.3 * self.radius,
                               head_length=0.6 * self.radius, head_diameter=0.7 * self.radius,
                               color=Color(r=1.0, g=1.0, b=1.0, a=1.0))
        text = TextPrimitive(pose=Pose(position=Vector3(x=x, y=y, z=0.09),
                                       orientation=Quaternion(w=1.0)),
                             billboard=True, font_size=14.0, scale_invariant=True,
                             color=Color(r=1.0, g=1.0, b=1.0, a=1.0), text=name)
        lines = []
        if act is not None and len(self.bearings):
            pts, cols = [], []
            for a, bearing in zip(np.clip(act, 0.0, 1.0).tolist(), self.bearings.tolist()):
                c, s = math.cos(th + bearing), math.sin(th + bearing)
                x0, y0 = x + self.radius * c, y + self.radius * s
                x1, y1 = x0 + self.ir_range * c, y0 + self.ir_range * s
                pts += [Point3(x=x0, y=y0, z=0.02), Point3(x=x1, y=y1, z=0.02)]
                # green (nothing seen) -> red (touching)
                col = Color(r=a, g=1.0 - a, b=0.0, a=0.4 + 0.6 * a)
                cols += [col, col]
            lines.append(LinePrimitive(type=LinePrimitiveLineType.LineList, thickness=0.004,
                                       points=pts, colors=cols))
        return SceneEntity(timestamp=stamp, frame_id=FRAME, id=name, cylinders=[body],
                           arrows=[arrow], texts=[text], lines=lines,
                           metadata=[_kv('phase', self.phase.get(name, ''))])

    def _links(self, p: np.ndarray, stamp: Any):
        from foxglove.messages import (Color, LinePrimitive, LinePrimitiveLineType, Point3,
                                       SceneEntity)
        idx = {n: k for k, n in enumerate(self.names)}
        pts = []
        for a, ns in self.neighbours.items():
            for b in ns:
                if idx[a] < len(p) and idx[b] < len(p):
                    pts += [Point3(x=float(p[idx[a], 0]), y=float(p[idx[a], 1]), z=0.05),
                            Point3(x=float(p[idx[b], 0]), y=float(p[idx[b], 1]), z=0.05)]
        lines = [LinePrimitive(type=LinePrimitiveLineType.LineList, thickness=0.003, points=pts,
                               color=Color(r=0.9, g=0.9, b=0.3, a=0.6))] if pts else []
        return SceneEntity(timestamp=stamp, frame_id=FRAME, id='neighbour_links', lines=lines)


def learner_hook(view: LiveView) -> Callable[[float, Any, Any, Sequence[Any]], None]:
    """A per-step hook for engines that hold the learners in-process
    (``run_in_process(..., on_step=learner_hook(view))``): poses and IR of the step, and
    each learner's phase and neighbours (``RobotLearner.phase``, ``.neighbours``)."""
    return EngineFeed(view).in_process_step


def _kv(key: str, value: str):
    from foxglove.messages import KeyValuePair
    return KeyValuePair(key=key, value=value)


def _finite(d: dict[str, Any]) -> dict[str, Any]:
    """JSON has no NaN: non-finite numbers are left out (Foxglove's plots skip them)."""
    return {k: v for k, v in d.items()
            if not (isinstance(v, float) and not math.isfinite(v))}


class SeriesFeed:
    """Records -> series: ``feed`` one robot's record (an iteration record: one
    ``LiveView.evaluation`` per fitness sample, and the robot's neighbours; a final
    record: a log line), ``flush`` the swarm series of every iteration all robots wrote
    (best and mean estimate, diversity). Any engine's records (``robot_<k>.jsonl``)."""

    def __init__(self, names: Sequence[str]) -> None:
        self.n = len(names)
        self.per_iter: dict[int, dict[str, dict]] = {}
        self.sent_iter = -1

    def feed(self, view: LiveView, name: str, rec: dict[str, Any]) -> None:
        if rec.get('type') == 'iteration':
            it = int(rec['iteration'])
            best = rec.get('best_estimate', float('nan'))
            if rec.get('neighbours') is not None:     # the links, where no status says them
                view.status(name, view.phase.get(name, ''), rec['neighbours'])
            for f in rec.get('fitness_samples') or []:
                view.evaluation(name, float(rec.get('sim_time', 0.0)), float(f), it,
                                float('nan') if best is None else float(best))
            self.per_iter.setdefault(it, {})[name] = rec
        elif rec.get('type') == 'final':
            view.log(f"{name}: final test done, mean "
                     f"{np.mean(rec.get('samples') or [float('nan')]):.3f}", name=name)

    def flush(self, view: LiveView, rtf: float = float('nan')) -> None:
        # An iteration is complete once every robot wrote it (or a later one exists).
        for it in sorted(self.per_iter):
            recs = self.per_iter[it]
            if it <= self.sent_iter or (len(recs) < self.n and max(self.per_iter) == it):
                continue
            ests = [float(r['best_estimate']) for r in recs.values()
                    if r.get('best_estimate') is not None]
            pb = [float(p['pbest_mean']) for r in recs.values()
                  for p in r.get('particles', []) if p.get('pbest_mean') is not None]
            div = [r['swarm_diversity'] for r in recs.values() if r.get('swarm_diversity')]
            d = max(div, key=lambda x: x.get('pbests', 0))['euclidean'] if div else float('nan')
            view.swarm(max(float(r.get('sim_time', 0.0)) for r in recs.values()), it,
                       max(ests) if ests else float('nan'),
                       float(np.mean(pb or ests)) if (pb or ests) else float('nan'), d, rtf)
            self.sent_iter = it
            del self.per_iter[it]


class RecordTail(SeriesFeed):
    """The series of a run folder (any engine, any process): reads each robot's new
    ``robot_<k>.jsonl`` lines and feeds them (``SeriesFeed``)."""

    def __init__(self, folder: str | Path, names: Sequence[str]) -> None:
        super().__init__(names)
        self.paths = {n: Path(folder) / f'{n}.jsonl' for n in names}
        self.offsets = {n: 0 for n in names}
        self.partial = {n: '' for n in names}

    def poll(self, view: LiveView, rtf: float = float('nan')) -> int:
        """Feed the lines written since the last poll; returns how many records."""
        count = 0
        for name, path in self.paths.items():
            try:
                with path.open('r') as f:
                    f.seek(self.offsets[name])
                    text = f.read()
                    self.offsets[name] = f.tell()
            except OSError:
                continue
            text = self.partial[name] + text
            lines = text.split('\n')
            self.partial[name] = lines.pop()          # an incomplete last line waits
            for line in lines:
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue
                count += 1
                self.feed(view, name, rec)
        self.flush(view, rtf)
        return count


def view_for_run(run: str | Path, **kw: Any) -> LiveView:
    """A LiveView for the robots and arena of a run folder's experiment.yaml."""
    from swarm_pso_node.learning.robot_profile import load_profile
    from swarm_pso_node.learning.run_folder import read_run
    exp = read_run(run)
    prof = load_profile(exp['arena']['profile'])
    names = [f'robot_{k}' for k in range(int(exp['robots']))]
    return LiveView(names, float(exp['arena']['side']), float(prof.radius),
                    [float(b) for b in prof.ir_bearings], float(prof.ir_range), **kw)


def merge_into_bag(live_file: str | Path, bag_dir: str | Path) -> int:
    """Write the live channels of ``live_file`` (a ``LiveView(record=...)`` recording)
    into the MCAP file of the rosbag2 folder ``bag_dir``, in log-time order with its ROS
    topics, so that Foxglove replays the run's bag with the live layout. The schemas and
    channels are copied as the live view wrote them (it alone defines them); both files
    stamp their messages with wall-clock nanoseconds. The bag file is replaced atomically;
    returns how many live messages went in."""
    import heapq

    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    bag_dir = Path(bag_dir)
    files = sorted(bag_dir.glob('*.mcap'))
    if len(files) != 1:
        raise ValueError(f'{bag_dir}: expected one .mcap file, found {len(files)}')
    bag_file = files[0]
    tmp = bag_file.with_name(bag_file.name + '.tmp')
    copied = 0
    with open(bag_file, 'rb') as fa, open(live_file, 'rb') as fb, open(tmp, 'wb') as out:
        ra, rb = make_reader(fa), make_reader(fb)
        header = ra.get_header()
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile=header.profile, library=header.library)
        schemas: dict[tuple[int, int], int] = {}
        channels: dict[tuple[int, int], int] = {}

        def tagged(source: int, reader: Any) -> Iterable[tuple[int, int, Any, Any, Any]]:
            for schema, channel, msg in reader.iter_messages(log_time_order=True):
                yield msg.log_time, source, schema, channel, msg

        for _t, source, schema, channel, msg in heapq.merge(
                tagged(0, ra), tagged(1, rb), key=lambda item: (item[0], item[1])):
            key = (source, channel.id)
            if key not in channels:
                sid = 0
                if schema is not None:
                    skey = (source, schema.id)
                    if skey not in schemas:
                        schemas[skey] = writer.register_schema(schema.name, schema.encoding,
                                                               schema.data)
                    sid = schemas[skey]
                channels[key] = writer.register_channel(channel.topic, channel.message_encoding,
                                                        sid, dict(channel.metadata))
            writer.add_message(channels[key], msg.log_time, msg.data, msg.publish_time,
                               msg.sequence)
            copied += source
        writer.finish()
    tmp.replace(bag_file)
    return copied


# Phases of the batch engine's runs (runner._Run.phase) as the learners name them.
BATCH_PHASES = {'learning': 'evaluating', 'pool': 'pool_test', 'final': 'final_test',
                'done': 'done'}


class EngineFeed:
    """The live view of an engine that runs in this process (``--engine inprocess`` or
    ``batch``): the scene from the engine's per-step hook (throttled by the view: between
    two scenes a step costs one clock reading), the series from its records as they are
    written (``on_record``), and log lines (``say``). RTF: simulated over wall seconds
    since the first step."""

    def __init__(self, view: LiveView) -> None:
        self.view = view
        self.series = SeriesFeed(view.names)
        self.t0: Optional[tuple[float, float]] = None
        self.rtf = float('nan')

    def _clock(self, sim_time: float) -> None:
        now = time.monotonic()
        if self.t0 is None:
            self.t0 = (now, sim_time)
        elif now > self.t0[0]:
            self.rtf = (sim_time - self.t0[1]) / (now - self.t0[0])

    def in_process_step(self, sim_time: float, poses: Any, proximity: Any,
                        learners: Sequence[Any]) -> None:
        """``run_in_process(on_step=...)``: poses, IR and each learner's phase/neighbours."""
        if not self.view.due():
            return
        self._clock(sim_time)
        names = self.view.names
        for k, lr in enumerate(learners[:len(names)]):
            self.view.status(names[k], lr.phase,
                             [names[j] for j in lr.neighbours if j < len(names)])
        self.view.poses(sim_time, poses, proximity)

    def batch_step(self, arena: int = 0, period: float = 0.0
                   ) -> Callable[[int, Any, Sequence[int], Sequence[Any]], None]:
        """``run_batch(on_step=...)`` for run ``arena`` of the batch (its index in the items),
        whose control period is ``period`` s: its robots' poses (no IR: the batch engine
        keeps no readings between steps) and its phase. The scene's clock counts simulated
        control steps (the exchanges, which stand the robots still, cost none)."""
        n = len(self.view.names)

        def hook(step: int, world: Any, members: Sequence[int], runs: Sequence[Any]) -> None:
            if arena not in members or not self.view.due():
                return
            j = list(members).index(arena)
            sim_time = step * period
            self._clock(sim_time)
            phase = BATCH_PHASES.get(runs[j].phase, runs[j].phase)
            for name in self.view.names:
                self.view.status(name, phase, self.view.neighbours.get(name, ()))
            self.view.poses(sim_time, world.poses[j * n:(j + 1) * n])
        return hook

    def on_record(self, record: dict[str, Any]) -> None:
        """An engine's record sink (``on_iteration``): the series."""
        name = record.get('robot')
        if name in self.view.phase:
            self.series.feed(self.view, name, record)
            self.series.flush(self.view, self.rtf)

    def say(self, text: str) -> None:
        self.view.log(text)
