"""``ros2 bag``: record, info and play MCAP bags in rosbag2's layout.

A bag is a directory, as rosbag2 writes it: ``metadata.yaml`` plus ``<name>_0.mcap``. The
MCAP file follows the ``ros2`` profile (message encoding ``cdr``, schemas ``ros2msg``: the
complete .msg definition of each type with its dependencies), so ``ros2 bag info`` /
``ros2 bag play`` of a real ROS 2 install and Foxglove open it. Messages are recorded as
the raw CDR bytes DDS delivers (never deserialised), on the wait loop of the learner and
the bridge (``swarm_pso_node.ros.waitloop``), so a recorder costs the swarm little.

``scripts/run_swarm.sh --record [TOPICS]`` runs ``bag record`` beside the swarm and writes
``<run>/bag/``.
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Optional, Sequence

import yaml

from .common import (EXIT_OK, Session, ToolError, import_message_type, is_hidden,
                     nonnegative_float, normalise_topic, operator_key, positive_float, run)

PROG = 'ros2 bag'
STORAGE_ID = 'mcap'
METADATA_VERSION = 8
DELIMITER = '=' * 80
PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}


# --------------------------------------------------------------------------------------
# Message definitions (the ros2msg schemas)
# --------------------------------------------------------------------------------------


def _share_roots() -> list[Path]:
    roots = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    # The PyPI wheels install their share/ into the environment's prefix (.venv).
    roots.append(Path(sys.prefix))
    return roots


def msg_file(type_name: str) -> Path:
    """The .msg file of 'pkg/msg/Name' in the installed share directories."""
    pkg, _, name = type_name.split('/')
    for root in _share_roots():
        path = root / 'share' / pkg / 'msg' / f'{name}.msg'
        if path.is_file():
            return path
    raise ToolError(f"no .msg definition of {type_name} found (searched AMENT_PREFIX_PATH "
                    f"and {sys.prefix}/share)")


def _field_types(text: str, package: str) -> list[str]:
    """The message types 'pkg/msg/Name' that the fields of a .msg text use."""
    out = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        base = re.split(r'[\[<]', line.split()[0], maxsplit=1)[0]
        if base in PRIMITIVES:
            continue
        if '/' in base:
            parts = base.split('/')
            pkg, name = parts[0], parts[-1]
        else:
            pkg, name = package, base
        out.append(f'{pkg}/msg/{name}')
    return out


def message_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of a type: its .msg text, then every type it
    depends on (recursively, each once) after an 80 '=' line and 'MSG: pkg/msg/Name'."""
    text = msg_file(type_name).read_text()
    parts = [text.rstrip('\n')]
    seen = {type_name}
    queue = _field_types(text, type_name.split('/')[0])
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dep_text = msg_file(dep).read_text()
        parts.append(f'{DELIMITER}\nMSG: {dep}\n{dep_text.rstrip(chr(10))}')
        queue.extend(_field_types(dep_text, dep.split('/')[0]))
    return '\n'.join(parts) + '\n'


# --------------------------------------------------------------------------------------
# Writing (ROS-free: bytes in, a rosbag2 directory out)
# --------------------------------------------------------------------------------------


@dataclass
class TopicInfo:
    name: str
    type: str
    qos: str = ''            # rosbag2's offered_qos_profiles (YAML text)
    count: int = 0
    channel_id: int = 0


@dataclass
class BagInfo:
    path: Path
    files: list[Path]
    topics: list[TopicInfo]
    start_ns: int
    end_ns: int
    ros_distro: str = ''
    size: int = 0

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)


def qos_yaml(profiles: Sequence[Any]) -> str:
    """rosbag2's offered_qos_profiles text for a list of rclpy QoSProfiles."""
    def duration(d: Any) -> dict[str, int]:
        ns = getattr(d, 'nanoseconds', 0)
        if ns >= 2 ** 63 - 1 or ns == 0:   # infinite / default
            return {'sec': 2147483647, 'nsec': 4294967295} if ns else {'sec': 0, 'nsec': 0}
        return {'sec': ns // 10 ** 9, 'nsec': ns % 10 ** 9}
    out = [{'history': int(q.history), 'depth': int(q.depth),
            'reliability': int(q.reliability), 'durability': int(q.durability),
            'deadline': duration(q.deadline), 'lifespan': duration(q.lifespan),
            'liveliness': int(q.liveliness),
            'liveliness_lease_duration': duration(q.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': False} for q in profiles]
    return yaml.safe_dump(out, sort_keys=False) if out else ''


class BagWriter:
    """A rosbag2-style MCAP bag being written: ``add_topic``, ``write``, ``close``."""

    def __init__(self, directory: Path, compression: str = 'none') -> None:
        from mcap.writer import CompressionType, Writer
        self.directory = Path(directory)
        if self.directory.exists():
            raise ToolError(f"output folder '{self.directory}' already exists")
        self.directory.mkdir(parents=True)
        self.file = self.directory / f'{self.directory.name}_0.mcap'
        self._stream = open(self.file, 'wb')
        self._writer = Writer(self._stream, compression=CompressionType[compression.upper()])
        self._writer.start(profile='ros2', library='swarm-learning ros2 bag')
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicInfo] = {}
        self.start_ns: Optional[int] = None
        self.end_ns = 0
        self._closed = False
        self._write_metadata()        # a bag killed before close still says what it is

    def add_topic(self, name: str, type_name: str, qos: str = '') -> TopicInfo:
        """Declare a topic; its MCAP channel is registered with its first message, so a
        topic that never carried one is not in the bag (as with rosbag2)."""
        info = self.topics.get(name)
        if info is None:
            message_definition(type_name)        # fail now, not at the first message
            info = TopicInfo(name, type_name, qos, 0, -1)
            self.topics[name] = info
        return info

    def _register(self, info: TopicInfo) -> None:
        schema = self._schemas.get(info.type)
        if schema is None:
            schema = self._writer.register_schema(
                info.type, 'ros2msg', message_definition(info.type).encode())
            self._schemas[info.type] = schema
        info.channel_id = self._writer.register_channel(
            info.name, 'cdr', schema, {'offered_qos_profiles': info.qos})

    def write(self, info: TopicInfo, data: bytes, time_ns: int) -> None:
        if info.channel_id < 0:
            self._register(info)
        info.count += 1
        if self.start_ns is None:
            self.start_ns = time_ns
        self.end_ns = max(self.end_ns, time_ns)
        self._writer.add_message(info.channel_id, time_ns, data, time_ns, info.count - 1)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._stream.close()
        self._write_metadata()

    def _write_metadata(self) -> None:
        start = self.start_ns or 0
        duration = max(0, self.end_ns - start) if self.start_ns is not None else 0
        count = sum(t.count for t in self.topics.values())
        info = {'rosbag2_bagfile_information': {
            'version': METADATA_VERSION,
            'storage_identifier': STORAGE_ID,
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': t.name, 'type': t.type,
                                    'serialization_format': 'cdr',
                                    'offered_qos_profiles': t.qos,
                                    'type_description_hash': ''},
                 'message_count': t.count} for t in self.topics.values() if t.count],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file.name],
            'files': [{'path': self.file.name,
                       'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': count}],
            'custom_data': None,
            'ros_distro': os.environ.get('ROS_DISTRO', 'jazzy'),
        }}
        tmp = self.directory / 'metadata.yaml.tmp'
        tmp.write_text(yaml.safe_dump(info, sort_keys=False))
        tmp.replace(self.directory / 'metadata.yaml')


# --------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------


def _bag_files(path: Path) -> list[Path]:
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise ToolError(f"no bag at '{path}'")
    meta = path / 'metadata.yaml'
    if meta.is_file():
        doc = yaml.safe_load(meta.read_text()) or {}
        rel = doc.get('rosbag2_bagfile_information', {}).get('relative_file_paths') or []
        files = [path / r for r in rel if (path / r).is_file()]
        if files:
            return files
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise ToolError(f"'{path}' holds no .mcap file")
    return files


def read_info(path: Path) -> BagInfo:
    """Topics, counts and times of a bag (from the MCAP summaries, else by a scan)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    topics: dict[str, TopicInfo] = {}
    start, end, size = None, 0, 0
    files = _bag_files(path)
    for file in files:
        size += file.stat().st_size
        with open(file, 'rb') as stream:
            try:
                summary = make_reader(stream).get_summary()
            except McapError:
                summary = None
            if summary is not None and summary.statistics is not None:
                stats = summary.statistics
                for cid, channel in summary.channels.items():
                    schema = summary.schemas.get(channel.schema_id)
                    info = topics.setdefault(channel.topic, TopicInfo(
                        channel.topic, schema.name if schema else '',
                        channel.metadata.get('offered_qos_profiles', '')))
                    info.count += stats.channel_message_counts.get(cid, 0)
                if stats.message_count:
                    start = min(start, stats.message_start_time) if start is not None \
                        else stats.message_start_time
                    end = max(end, stats.message_end_time)
                continue
        for schema, channel, message in _iter_file(file):
            info = topics.setdefault(channel.topic, TopicInfo(
                channel.topic, schema.name if schema else '',
                channel.metadata.get('offered_qos_profiles', '')))
            info.count += 1
            start = message.log_time if start is None else min(start, message.log_time)
            end = max(end, message.log_time)
    distro = ''
    meta = Path(path) / 'metadata.yaml'
    if meta.is_file():
        distro = (yaml.safe_load(meta.read_text()) or {}).get(
            'rosbag2_bagfile_information', {}).get('ros_distro', '') or ''
    return BagInfo(Path(path), files, sorted(topics.values(), key=lambda t: t.name),
                   start or 0, end if start is not None else 0, distro, size)


def _iter_file(file: Path) -> Iterator[tuple[Any, Any, Any]]:
    """(schema, channel, message) of one MCAP file in log-time order; a file whose
    writer was killed (no summary) is read up to its last complete record."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    with open(file, 'rb') as stream:
        reader = make_reader(stream)
        try:
            yield from reader.iter_messages(log_time_order=True)
        except (McapError, EOFError, ValueError):
            return


def iter_messages(path: Path, topics: Optional[Sequence[str]] = None
                  ) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, raw CDR) of every message of a bag, in time order."""
    for file in _bag_files(path):
        for schema, channel, message in _iter_file(file):
            if topics and channel.topic not in topics:
                continue
            yield channel.topic, schema.name if schema else '', message.log_time, message.data


# --------------------------------------------------------------------------------------
# Commands
# --------------------------------------------------------------------------------------


def _size_text(size: int) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if size < 1024 or unit == 'GiB':
            return f'{size} {unit}' if unit == 'B' else f'{size:.1f} {unit}'
        size /= 1024
    return f'{size} B'


def _time_text(ns: int) -> str:
    stamp = datetime.datetime.fromtimestamp(ns / 1e9, datetime.timezone.utc).astimezone()
    return (f"{stamp.strftime('%b %e %Y %H:%M:%S')}.{ns % 10 ** 9:09d} "
            f'({ns // 10 ** 9}.{ns % 10 ** 9:09d})')


def format_info(info: BagInfo) -> str:
    """``ros2 bag info``'s text."""
    duration = (info.end_ns - info.start_ns) / 1e9
    lines = ['',
             f"Files:             {', '.join(f.name for f in info.files)}",
             f'Bag size:          {_size_text(info.size)}',
             f'Storage id:        {STORAGE_ID}',
             f'ROS Distro:        {info.ros_distro or "unknown"}',
             f'Duration:          {duration:.9f}s',
             f'Start:             {_time_text(info.start_ns)}',
             f'End:               {_time_text(info.end_ns)}',
             f'Messages:          {info.message_count}']
    label = 'Topic information: '
    if not info.topics:
        lines.append(label)
    for k, t in enumerate(info.topics):
        lines.append(f"{label if k == 0 else ' ' * len(label)}Topic: {t.name} | Type: "
                     f'{t.type} | Count: {t.count} | Serialization Format: cdr')
    lines += ['Services:          0', 'Service information: ']
    return '\n'.join(lines)


def cmd_info(args: argparse.Namespace) -> int:
    print(format_info(read_info(Path(args.bag_path))))
    return EXIT_OK


def _matches(topic: str, args: argparse.Namespace, wanted: set[str]) -> bool:
    if args.exclude and re.search(args.exclude, topic):
        return False
    if wanted:
        return topic in wanted
    if is_hidden(topic) and not args.include_hidden_topics:
        return False
    if args.regex:
        return re.search(args.regex, topic) is not None
    return bool(args.all)


class SwarmStarter:
    """``bag record --start-swarm``: once every robot's publishers are matched by the
    recorder's subscriptions, resume the bridge (``/bridge/pause`` false), which
    ``run_swarm.sh --record`` starts paused; so the bag misses no step however long
    discovery takes. After ``timeout`` s it resumes the bridge anyway (with a warning):
    a recorder never stalls a run. The request is signed with the operator key (``key``;
    None: unsigned, for a bridge with auth off), swarm_pso_node/control.py."""

    def __init__(self, session: Session, robots: int, timeout: float,
                 key: Optional[bytes] = None) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from swarm_pso_node.ros import qos
        from swarm_pso_node.ros.control_client import ControlClients
        self.robots = robots
        self.deadline = time.monotonic() + timeout
        self.wanted = {qos.CLOCK: 1, qos.PBEST: robots}
        for k in range(robots):
            for leaf in (qos.PROXIMITY, qos.CMD_VEL, qos.STATUS):
                self.wanted[qos.robot_topic(f'robot_{k}', leaf)] = 1
        # A node of its own: the recorder's node is never spun (its subscriptions belong
        # to the wait loop), this one is, for the service client only.
        self.node = Node(f'_ros2bag_starter_{os.getpid()}', context=session.context,
                         enable_rosout=False, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=session.context)
        self.executor.add_node(self.node)
        self.clients = ControlClients(self.node, key)
        self.client = self.clients.pause
        self.future: Any = None

    def poll(self, subs: dict[str, Any]) -> bool:
        """True once the bridge has said it runs (then this starter is done)."""
        self.executor.spin_once(timeout_sec=0)
        if self.future is None:
            missing = [t for t, n in self.wanted.items()
                       if t in subs and subs[t].get_publisher_count() < n]
            late = time.monotonic() > self.deadline
            if (missing and not late) or not self.client.service_is_ready():
                return False
            if missing:
                print(f'[WARN] [ros2bag]: starting the swarm without matched publishers '
                      f'on {", ".join(missing)}', file=sys.stderr, flush=True)
            self.future = self.client.call_async(self.clients.pause_request(False))
            return False
        if not self.future.done():
            return False
        res = self.future.result()
        if res.success:
            print(f'[INFO] [ros2bag]: swarm started: {res.message}', flush=True)
        else:
            print(f'[ERROR] [ros2bag]: the bridge refused to start the swarm: {res.message}',
                  file=sys.stderr, flush=True)
        self.close()
        return True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def cmd_record(args: argparse.Namespace) -> int:
    from rclpy.qos import QoSProfile
    from swarm_pso_node.ros.qos import contract_topics
    from swarm_pso_node.ros.waitloop import WaitLoop
    wanted = {normalise_topic(t) for t in args.topics}
    if wanted and (args.all or args.regex):
        raise ToolError('give topics, or -a/--all, or -e/--regex, not several')
    if not wanted and not (args.all or args.regex):
        raise ToolError('nothing to record: give topics, -a/--all or -e/--regex')
    if args.start_swarm and not args.contract:
        raise ToolError('--start-swarm needs --contract ROBOTS')
    if args.operator_keys and not args.start_swarm:
        raise ToolError('--operator-keys is for --start-swarm')
    key = operator_key(args.operator_keys) if args.operator_keys else None
    out = Path(args.output or datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    with Session('_ros2bag') as session:
        writer = BagWriter(out, args.compression)
        loop = WaitLoop(session.node)
        skipped: set[str] = set()
        subs: dict[str, Any] = {}

        def subscribe(topic: str, type_name: str, qos: Any, offered: str) -> None:
            try:
                msg_type = import_message_type(type_name)
                info = writer.add_topic(topic, type_name, offered)
            except ToolError as exc:
                print(f'[WARN] [ros2bag]: not recording {topic}: {exc}', file=sys.stderr,
                      flush=True)
                skipped.add(topic)
                return
            sub = session.node.create_subscription(
                msg_type, topic, lambda _m: None,
                QoSProfile(depth=max(args.qos_depth, qos.depth), history=qos.history,
                           reliability=qos.reliability, durability=qos.durability),
                raw=True)
            write = writer.write
            # Raw CDR straight into the MCAP chunk, stamped with the time DDS received it
            # (rmw's received_timestamp, wall clock, as rosbag2's receive time). Woken
            # at most every --take-interval s per topic: the messages wait in the DDS
            # reader's history (acknowledged to reliable writers on arrival), so the
            # recorder costs the swarm a few wake-ups per second, not one per message.
            loop.add(sub, lambda data, meta, i=info, w=write: w(
                i, data, meta.get('received_timestamp') or time.time_ns()),
                min_interval_s=args.take_interval, with_info=True)
            subs[topic] = sub
            print(f"[INFO] [ros2bag]: Subscribed to topic '{topic}'", flush=True)

        # The swarm's own topics at once, with the contract's types and QoS: the graph
        # can take longer to show a topic than a short lockstep run lasts.
        if args.contract:
            for topic, (type_name, qos) in contract_topics(args.contract).items():
                if _matches(topic, args, wanted):
                    subscribe(topic, type_name, qos, qos_yaml([qos]))
        starter = SwarmStarter(session, args.contract, args.start_timeout, key) \
            if args.start_swarm else None
        next_scan = 0.0
        print(f'[INFO] [ros2bag]: Recording into {out}', flush=True)
        try:
            deadline = time.monotonic() + args.duration if args.duration else None
            while deadline is None or time.monotonic() < deadline:
                now = time.monotonic()
                if now >= next_scan:
                    next_scan = now + args.polling_interval
                    for topic, types in session.node.get_topic_names_and_types():
                        if topic in writer.topics or topic in skipped or len(types) != 1 \
                                or not _matches(topic, args, wanted):
                            continue
                        pubs = session.node.get_publishers_info_by_topic(topic)
                        subscribe(topic, types[0],
                                  session.qos_for(topic, None, None, args.qos_depth),
                                  qos_yaml([p.qos_profile for p in pubs]))
                timeout = next_scan - time.monotonic()
                if deadline is not None:
                    timeout = min(timeout, deadline - time.monotonic())
                if starter is not None and starter.poll(subs):
                    starter = None
                    timeout = 0.0
                loop.spin_once(max(0.0, min(timeout, 0.05) if starter else timeout))
        finally:
            if starter is not None:
                starter.close()
            writer.close()
            loop.destroy()
            count = sum(t.count for t in writer.topics.values())
            print(f'[INFO] [ros2bag]: Recorded {count} messages into {out}', flush=True)
    return EXIT_OK


def cmd_play(args: argparse.Namespace) -> int:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    info = read_info(Path(args.bag_path))
    chosen = {normalise_topic(t) for t in args.topics} if args.topics else None
    with Session('_ros2bag_play') as session:
        publishers = {}
        for t in info.topics:
            if chosen is not None and t.name not in chosen:
                continue
            if '/msg/' not in t.type:      # the live view's Foxglove channels: not ROS
                continue
            msg_type = import_message_type(t.type)
            qos = QoSProfile(depth=10)
            try:
                offered = yaml.safe_load(t.qos) if t.qos else None
                if offered:
                    qos.reliability = ReliabilityPolicy(int(offered[0]['reliability']))
                    qos.durability = DurabilityPolicy(int(offered[0]['durability']))
            except (yaml.YAMLError, KeyError, TypeError, ValueError):
                pass
            publishers[t.name] = session.node.create_publisher(msg_type, t.name, qos)
        if not publishers:
            raise ToolError('none of the chosen topics is in the bag')
        if args.delay:
            session.spin_for(args.delay)
        while True:
            wall0 = None
            for topic, _, stamp, data in iter_messages(Path(args.bag_path), list(publishers)):
                if wall0 is None:
                    wall0, bag0 = time.monotonic(), stamp
                due = wall0 + (stamp - bag0) / 1e9 / args.rate
                wait = due - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                publishers[topic].publish(data)
            if not args.loop:
                break
        session.spin_for(0.2)     # let the last messages leave
    return EXIT_OK


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description='Record, inspect and replay '
                                     'ROS 2 bags (MCAP, rosbag2 layout; a subset of '
                                     '`ros2 bag`).')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)

    p = sub.add_parser('record', help='record topics into a bag',
                       description='Record topics (raw CDR) into an MCAP bag directory '
                       'until Ctrl-C, SIGTERM or --duration. Topics that appear later are '
                       'picked up every --polling-interval seconds.')
    p.add_argument('topics', nargs='*', help='topics to record')
    p.add_argument('-a', '--all', action='store_true', help='record every topic')
    p.add_argument('-e', '--regex', metavar='REGEX', help='record topics matching REGEX')
    p.add_argument('-x', '--exclude', metavar='REGEX', help='leave out topics matching REGEX')
    p.add_argument('--include-hidden-topics', action='store_true',
                   help="also hidden topics (a name token starting with '_')")
    p.add_argument('-o', '--output', metavar='DIR',
                   help='bag directory to create (default: rosbag2_<date>-<time>)')
    p.add_argument('-s', '--storage', choices=[STORAGE_ID], default=STORAGE_ID,
                   help='storage format (only mcap)')
    p.add_argument('--compression', choices=['none', 'lz4', 'zstd'], default='none',
                   help='MCAP chunk compression (default: none)')
    p.add_argument('-d', '--duration', type=positive_float, metavar='S',
                   help='stop after S seconds (default: until Ctrl-C/SIGTERM)')
    p.add_argument('--polling-interval', type=positive_float, default=0.5, metavar='S',
                   help='seconds between scans for new topics (default: 0.5)')
    p.add_argument('--qos-depth', type=int, default=1000, metavar='N',
                   help='subscription queue depth (default: 1000)')
    p.add_argument('--take-interval', type=nonnegative_float, default=0.05, metavar='S',
                   help='take the queued messages of a topic at most every S seconds (they '
                   'keep the time DDS received them; 0: on every message; default: 0.05)')
    p.add_argument('--contract', type=int, default=0, metavar='ROBOTS',
                   help="subscribe at once, without waiting for discovery, to the swarm's "
                   'topics (docs/architecture.md section 4) for robot_0 ... '
                   'robot_{ROBOTS-1} that match the selection (run_swarm.sh --record '
                   'does this)')
    p.add_argument('--start-swarm', action='store_true',
                   help='with --contract: resume the paused sim bridge (/bridge/pause '
                   'false) once every robot\'s publishers are matched (run_swarm.sh '
                   '--record starts the bridge paused and passes this)')
    p.add_argument('--operator-keys', metavar='FILE',
                   help='with --start-swarm: the operator key file (RUN/keys/operator.keys) '
                   'to sign the resume request with; the bridge refuses unsigned ones '
                   'unless auth is off')
    p.add_argument('--start-timeout', type=positive_float, default=120.0, metavar='S',
                   help='with --start-swarm: resume the bridge after S seconds even if '
                   'publishers are missing (default: 120)')
    p.set_defaults(func=cmd_record)

    p = sub.add_parser('info', help='print the contents of a bag',
                       description='Print the files, size, duration, message counts and '
                       'topics of a bag (a bag directory or an .mcap file).')
    p.add_argument('bag_path', help='bag directory or .mcap file')
    p.add_argument('-s', '--storage', choices=[STORAGE_ID], default=STORAGE_ID,
                   help='storage format (only mcap)')
    p.set_defaults(func=cmd_info)

    p = sub.add_parser('play', help='republish a bag',
                       description='Publish the messages of a bag with their recorded '
                       'timing (scaled by --rate).')
    p.add_argument('bag_path', help='bag directory or .mcap file')
    p.add_argument('-r', '--rate', type=positive_float, default=1.0, metavar='R',
                   help='playback speed factor (default: 1)')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='only these topics')
    p.add_argument('-l', '--loop', action='store_true', help='play again and again')
    p.add_argument('-d', '--delay', type=nonnegative_float, default=0.0, metavar='S',
                   help='seconds to wait after creating the publishers (default: 0)')
    p.add_argument('-s', '--storage', choices=[STORAGE_ID], default=STORAGE_ID,
                   help='storage format (only mcap)')
    p.set_defaults(func=cmd_play)
    return parser


def main(argv: Optional[Sequence[str]] = None, prog: str = PROG) -> int:
    return run(build_parser(prog), argv)


if __name__ == '__main__':
    sys.exit(main())
