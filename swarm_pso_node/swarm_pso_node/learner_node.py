"""The per-robot learner node: one robot's learning, wired to its topics.

Runs in ``/robot_<k>``. It answers every ``proximity`` reading with a ``cmd_vel`` stamped
like the reading (lockstep), shares candidates on ``/swarm/pbest``, reads
``/tracking/poses`` when the neighbourhood depends on distance, and publishes ``status``.
What it does with them lives in ROS-free classes: the learning in
``learning.learner.RobotLearner``, the configuration and the run folder's records and
checkpoint in ``learner_setup``, what it accepts from ``/swarm/pbest`` in ``intake``.
The node reads its parameters (declared from the experiment schema), converts messages
and owns the readers' and writers' life cycle.

Authentication (``auth``, ``links.py``): a reading is used only if its MAC verifies under
the robot's link key (``ReadingGate``: unauthenticated and replayed ones are dropped and
counted in ``readings_rejected``, ``readings_unauthenticated``, ``readings_replayed``;
they change neither the learner's state nor its step, and only a verified reading of a
later session is a restarted bridge); commands are tagged in the session of the reading
they answer; poses are used only when this robot's tag verifies (else ``poses_rejected``).
``/clock`` decides nothing: the learner's time is the stamps of verified readings, and
the clock (``use_sim_time``) only stamps a status sent before the first reading. Liveness
counts verified readings and ``/bridge/status`` messages signed by the bridge's Ed25519
key (``cdr.bridge_status_ok``); the others are dropped and counted in
``bridge_status_rejected``, so an outsider cannot keep a learner waiting on a dead bridge.

Exit codes: 0 done (or SIGINT/SIGTERM: wheels stopped, records intact); 2 bad
configuration or an unusable checkpoint; 3 lost the bridge (no readings or
``/bridge/status`` for ``bridge_timeout_s``, or the bridge restarted: wheels stopped, the
last iteration's checkpoint on disk, so a restart with ``resume: auto`` continues); 4
cannot write records or checkpoint (one line naming the path).
"""
from __future__ import annotations

import math
import re
import sys
import time
from contextlib import contextmanager

import numpy as np
import rclpy
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from swarm_msgs.msg import (BridgeStatus, LearnerStatus, PersonalBests, Proximity, RangeBearing,
                             TrackedPoses)

from . import auth, links
from .intake import Intake
from .ros import cdr
from .ros.cdr import (CdrError, TwistStampedTemplate, parse_pbest_header, parse_proximity_auth,
                      sign_pbest, sign_status, stamp_of, stamp_seconds)
from .ros.convert import msg_to_share, s_to_stamp, share_to_msg, stamp_to_s
from .learner_setup import (LEARNER_KEYS, NODE_PARAMS, ConfigError, OutputError, RobotFiles,
                            configure, keys)
from .learning import experiment
from .learning import plugins
from .learning.drive import wheels_to_twist
from .ros.node_main import NodeExit, run_node
from .ros.params import declare_experiment, descriptor_fields
from .ros import qos
from .ros.qos import (COMMAND_QOS, PBEST_HOT_QOS, PBEST_QOS, PBEST_SUB_QOS, SENSOR_QOS, STATUS_QOS,
                      TRACKING_QOS)
from .ros.waitloop import WaitLoop

EXIT_BRIDGE_LOST = 3
EXIT_OUTPUT = 4
STATUS_PERIOD_S = 1.0     # status is re-published at least this often (wall)
PBEST_POLL_S = 0.001      # /swarm/pbest is taken at most this often (wall)
RESEND_STEPS = 4          # while waiting, the last message is re-sent every this many steps
DISCOVERY_S = 30.0        # wall s the first reading waits for every other learner on /swarm/pbest
MAX_READING_BYTES = 65536  # a Proximity of even 1,000 sensors is ~16 kB: larger is garbage


def _descriptor(name: str, p: experiment.Param) -> ParameterDescriptor:
    # Read once at start (like the experiment keys): a change would silently not apply.
    return ParameterDescriptor(name=name, dynamic_typing=True, read_only=True,
                               **descriptor_fields(p))


class Learner(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('learner', **kwargs)
        exp_raw, own = self._read_parameters()
        s = configure(exp_raw, own, self.get_namespace(), self._on_iteration)
        self.index, self.robot, self.profile = s.index, s.robot, s.profile
        self.n_sensors, self.learner = s.n_sensors, s.learner
        self.exit_when_done = own['exit_when_done']
        self.bridge_timeout = own['bridge_timeout_s']
        log = self.get_logger()
        with _exits():
            self.files = RobotFiles(own['output_dir'], self.robot, self.learner, log.info,
                                    log.warning)
            if s.deploy is None:
                self.files.start_or_resume(own['resume'])
        k = keys(s.exp, own['keys_file'], self.robot)
        self.signer, self.verifier, self.status_signer = k.signer, k.verifier, k.status_signer
        self.bridge_status = k.bridge_status      # None: auth off (any status is liveness)
        self.intake = Intake(self.index, s.exp['robots'], parse_pbest_header, self.verifier,
                             joined=s.deploy is not None)

        self.cmd_pub = self.create_publisher(TwistStamped, qos.CMD_VEL, COMMAND_QOS)
        self.pbest_pub = self.create_publisher(PersonalBests, qos.PBEST, PBEST_QOS)
        self.status_pub = self.create_publisher(LearnerStatus, qos.STATUS, STATUS_QOS)
        self.loop = WaitLoop(self)
        noop = lambda _msg: None  # noqa: E731  (messages are taken by the wait loop)
        # The hot path works on serialised bytes (swarm_pso_node.ros.cdr): see docs/architecture.md section 10.
        self.loop.add(self.create_subscription(Proximity, qos.PROXIMITY, noop,
                                               qos.FLOODED_SUB_QOS, raw=True), self._on_proximity)
        # Polled at most every PBEST_POLL_S: a flood costs a bounded number of wake-ups.
        # Best effort (ros/qos.py PBEST_HOT_QOS); the catch-up reader repairs its losses.
        self.loop.add(self.create_subscription(PersonalBests, qos.PBEST, noop, PBEST_HOT_QOS,
                                               raw=True), self.intake.hot, max_per_spin=1024,
                      min_interval_s=PBEST_POLL_S)
        self.catch_up_sub = None       # the reliable, transient-local reader, while behind
        # Liveness: a paused bridge sends no readings but its status at ~2 Hz.
        self.loop.add(self.create_subscription(BridgeStatus, qos.BRIDGE_STATUS, noop,
                                               qos.BRIDGE_STATUS_SUB_QOS, raw=True),
                      self._on_bridge_status)
        config = self.learner.config
        self.need_rab = plugins.needs_range_and_bearing(config.task)
        self.rab: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}   # stamp -> (ranges, bearings)
        self.pending: tuple[bytes, bytes] | None = None             # a reading waiting for it
        if self.need_rab:
            self.loop.add(self.create_subscription(RangeBearing, qos.RANGE_BEARING, noop,
                                                   SENSOR_QOS), self._on_rab)
        if config.optimiser.neighbourhood in ('closest_k', 'radius'):
            # Only communication-range neighbourhoods need positions; not taking a poses
            # message every step keeps the lockstep hot path short.
            self.loop.add(self.create_subscription(TrackedPoses, qos.TRACKING, noop,
                                                   TRACKING_QOS), self._on_poses)
        # A codec that disagrees with rclpy runs on rclpy's serialisation (one warning).
        cdr.check(log.warning, ('proximity', 'twist_stamped', 'pbest_header'))
        # Robot k's link key (readings, commands) and track key (poses), from its key file.
        self.cmd_template = TwistStampedTemplate(f'{self.robot}/base_link', k.key)
        self.gate = links.ReadingGate(k.key) if k.key is not None else None
        self.track_key = k.track
        self.session = links.NO_SESSION           # of the reading being answered
        self.pose_session: bytes | None = None
        self.cmd = self.cmd_template.set(b'\x00' * 8, 0.0, 0.0)
        self.last_stamp = None
        self.last_step = -1
        self.last_input_wall = time.monotonic()
        # A fresh start answers its first reading once every learner's /swarm/pbest
        # publisher is discovered (or after DISCOVERY_S): under load, discovery between
        # learners can take longer than the first barrier, and robots that have not yet
        # heard of each other would start out marking each other stale. The bridge's
        # start-up waits. A resumed learner rejoins a running swarm at once.
        fresh = s.deploy is None and self.learner.epoch == 0
        self.peers = s.exp['robots'] if fresh else 1
        self.discovery_deadline: float | None = None
        self.held_reading: bytes | None = None
        self.readings_rejected = 0
        self.poses_rejected = 0
        self._last_raw: bytes | None = None                     # last one, before signing
        self._resend_step = 0
        self._next_status = 0.0
        self.done = False
        self.stop_after_answer = False
        self._published_phase = None
        # Parameter and type-description services, and /clock for use_sim_time: served by
        # the wait loop at most every waitloop.SERVICE_POLL_S (no executor).
        self.loop.serve_node(self)
        # Behind from the start: other writers may not know our best-effort reader yet
        # when they send, and a resumed learner needs the running swarm's last messages.
        self._set_catch_up(not self.intake.joined)
        self._publish_status()
        log.info(f'{self.robot}: {config.optimiser.algorithm}, D = {config.dimension}, '
                 f'{config.optimiser.particles_per_robot} particle(s), epoch {self.learner.epoch}'
                 + (', deploy mode' if s.deploy is not None else ''))

    # ----------------------------------------------------------- parameters
    def _read_parameters(self) -> tuple[dict, dict]:
        try:
            exp = declare_experiment(self, LEARNER_KEYS)     # checked by experiment.validate
            own = {name: self._declare(name, p) for name, p in NODE_PARAMS.items()}
        except ParameterException as exc:
            raise ConfigError(str(exc)) from None
        return exp, own

    def _declare(self, full: str, p: experiment.Param):
        value = self.declare_parameter(full, p.default, _descriptor(full, p)).value
        if full == 'resume' and isinstance(value, bool):
            value = 'always' if value else 'never'       # the former boolean parameter
        try:
            return p.check(full, value)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None

    # ------------------------------------------------------------- handlers
    def _on_bridge_status(self, data: bytes) -> None:
        # Signed by the bridge (a few per second): one Ed25519 verify each.
        if self.bridge_status is None or cdr.bridge_status_ok(self.bridge_status, data):
            self.last_input_wall = time.monotonic()

    def _on_proximity(self, data: bytes) -> None:
        try:
            if len(data) > MAX_READING_BYTES:
                raise CdrError('oversized')
            stamp, step, values, true, session, tag = parse_proximity_auth(data)
        except CdrError:
            values = true = None
        if (values is None or values.shape != (self.n_sensors,) or not np.all(np.isfinite(values))
                or (true.size and (true.shape != values.shape or not np.all(np.isfinite(true))))):
            self.readings_rejected += 1
            if self.readings_rejected in (1, 10, 100, 1000):
                self.get_logger().warning(f'rejected {self.readings_rejected} malformed '
                                          f'proximity readings (expected {self.n_sensors} values)')
            return
        if self.gate is not None and not self._authentic(session, tag, stamp, step, values,
                                                         true):
            return
        self.last_input_wall = time.monotonic()
        if stamp == self.last_stamp:
            self.cmd_pub.publish(self.cmd)        # a re-sent reading: answer it again
            return
        if self.last_stamp is None and not self._peers_discovered():
            self.held_reading = data              # answered by run() once they are
            return
        # A newer reading than the held one (peers were discovered in between; a hardware
        # bridge does not wait): the held one is stale, answering it later would look
        # like a bridge that restarted.
        self.held_reading = None
        if self.gate is None and step < self.last_step:
            self.stop_wheels()
            self._bridge_lost(f'the bridge restarted (step {step} after {self.last_step})')
        rab = None
        if self.need_rab and not self.stop_after_answer:
            # The aggregation task answers a reading with the range and bearing of the
            # same step (the bridge sends it first, but topics are not ordered).
            rab = self.rab.get(stamp)
            if rab is None:
                self.pending = (data, stamp)
                return
        self.pending = None
        self.last_stamp = stamp
        self.last_step = step
        self._absorb_pending()
        if self.stop_after_answer:
            left, right = 0.0, 0.0
            self.done = True
        else:
            left, right = self.learner.on_reading(step, stamp_seconds(stamp),
                                                  np.clip(values, 0.0, 1.0),
                                                  np.clip(true, 0.0, 1.0) if true.size else None,
                                                  rab)
        self._update_catch_up()
        if self.learner.outbox:
            ros_stamp = s_to_stamp(stamp_seconds(stamp))
            for share in self.learner.outbox:
                self._last_raw = bytes(serialize_message(share_to_msg(share, ros_stamp)))
                self._send(self._last_raw)
            self.learner.outbox.clear()
            self._resend_step = step + RESEND_STEPS
        elif (self._last_raw is not None and step >= self._resend_step
              and self.learner.phase in ('waiting', 'final_wait')):
            # A message lost on the way (a flood can push it out of a reader's history)
            # would cost the others a barrier timeout: re-send while waiting. Receivers
            # keep one message per sender, so a copy changes nothing (it is signed anew:
            # the same seq twice would be a replay).
            self._send(self._last_raw)
            self._resend_step = step + RESEND_STEPS
        v, w = wheels_to_twist(left, right, self.profile.max_speed, self.profile.wheel_base)
        self.cmd = self.cmd_template.set(stamp, v, w, self.session)
        self.cmd_pub.publish(self.cmd)
        if self.learner.phase != self._published_phase:
            self._publish_status()
        if self.learner.finished and not self.stop_after_answer:
            self._write_final()
            # Answer one more reading with a stop so the bridge keeps a stopped robot.
            self.stop_after_answer = True

    def _authentic(self, session: bytes, tag: bytes, stamp: bytes, step: int,
                   values: np.ndarray, true: np.ndarray) -> bool:
        """Verify a reading before it may change anything (links.ReadingGate): cheap
        session check, then the MAC; a verified reading of a later session means the
        bridge restarted (exit 3). Drops are counted and logged (rarely)."""
        gate = self.gate
        if not gate.plausible_session(session):
            gate.reject_early()
            verdict = gate.UNAUTHENTICATED
        else:
            verdict = gate.check(session, tag, links.reading_auth(
                gate.key, session, self.robot, stamp, step, values, true), step)
        if verdict == gate.OK:
            self.session = gate.session
            return True
        if verdict == gate.RESTARTED:
            self.stop_wheels()
            self._bridge_lost(f'the bridge restarted (a new session at step {step})')
        n = gate.unauthenticated + gate.replayed
        if n in (1, 10, 100, 1000, 10000):
            self.get_logger().warning(
                f'{self.robot}: dropped {gate.unauthenticated} unauthenticated and '
                f'{gate.replayed} replayed proximity readings')
        return False

    def _send(self, raw: bytes) -> None:
        if self.signer is not None:
            raw = sign_pbest(raw, self.signer)
        self.intake.sent(raw)
        self.pbest_pub.publish(raw)

    def _on_rab(self, msg: RangeBearing) -> None:
        ranges = np.asarray(msg.ranges, dtype=float)
        bearings = np.asarray(msg.bearings, dtype=float)
        stamp = stamp_of(msg.header.stamp)
        if (ranges.shape != bearings.shape or ranges.ndim != 1 or not np.all(np.isfinite(ranges))
                or not np.all(np.isfinite(bearings))):
            self.readings_rejected += 1
            return
        if self.gate is not None:
            # Its session must be the one of the readings (the same bridge sends both).
            session = bytes(msg.session)
            if (self.gate.session is not None and session != self.gate.session) or \
                    not links.rab_ok(self.gate.key, session, msg.auth, self.robot, stamp,
                                     list(msg.names), ranges, bearings):
                self.gate.reject_early()
                return
        self.rab[stamp] = (ranges, bearings)
        while len(self.rab) > 8:
            del self.rab[next(iter(self.rab))]
        if self.pending is not None and self.pending[1] == stamp:
            self._on_proximity(self.pending[0])

    def _set_catch_up(self, on: bool) -> None:
        """Open or close the reliable, transient-local /swarm/pbest reader: on opening the
        writers deliver their last messages (PBEST_QOS history) and anything the
        best-effort reader lost that they still hold."""
        if on == (self.catch_up_sub is not None):
            return
        if on:
            self.catch_up_sub = self.create_subscription(
                PersonalBests, qos.PBEST, lambda _msg: None, PBEST_SUB_QOS, raw=True)
            self.intake.opened(time.time_ns())
            self.loop.add(self.catch_up_sub,
                          lambda data, info: self.intake.catch_up(
                              data, info.get('source_timestamp', 0)),
                          max_per_spin=1024, min_interval_s=PBEST_POLL_S, with_info=True)
        else:
            self.loop.remove(self.catch_up_sub)
            self.destroy_subscription(self.catch_up_sub)
            self.catch_up_sub = None
            self.intake.closed()

    def _update_catch_up(self) -> None:
        lr = self.learner
        self._set_catch_up(self.intake.behind(lr.waits_completed, lr.phase, lr.overdue_steps()))

    def _absorb_pending(self) -> None:
        """Once per control step: deserialise and use the newest message of each sender."""
        datas, floods = self.intake.step()
        for name, count in floods:
            self.get_logger().warning(
                f'{self.robot}: {count} /swarm/pbest messages from {name!r} in one '
                'control step: flood (only its newest message is used)')
        for data in datas:
            try:
                share = msg_to_share(deserialize_message(data, PersonalBests))
            except (ValueError, TypeError, RuntimeError):
                self.intake.rejected += 1
                continue
            self.learner.on_message(share)

    def _on_poses(self, msg: TrackedPoses) -> None:
        n = self.learner.config.n_robots
        if self.track_key is not None and not self._poses_authentic(msg):
            self.poses_rejected += 1
            return
        positions = np.full((n, 2), np.nan)
        for p in msg.poses:
            m = re.fullmatch(r'robot_(\d+)', p.name)
            if m and int(m.group(1)) < n and math.isfinite(p.x) and math.isfinite(p.y):
                positions[int(m.group(1))] = (p.x, p.y)
            else:
                self.poses_rejected += 1
        self.learner.on_poses(stamp_to_s(msg.header.stamp), positions)

    def _poses_authentic(self, msg: TrackedPoses) -> bool:
        """Our tag in the poses verifies under our track key, in the pose source's
        session or a later one (an earlier session is a replay)."""
        session = bytes(msg.session)
        if len(session) != links.SESSION_BYTES or (
                self.pose_session is not None and session != self.pose_session
                and not links.later(session, self.pose_session)):
            return False
        data = links.poses_bytes(stamp_of(msg.header.stamp), [p.name for p in msg.poses],
                                 [(p.x, p.y, p.theta) for p in msg.poses])
        if not links.pose_tag_ok(self.track_key, self.index, session, bytes(msg.tags), data):
            return False
        self.pose_session = session
        return True

    def rejections(self) -> dict:
        c = self.intake.counts()
        pbest = self.learner.rejected + self.intake.rejected
        auth_drops = sum(c[k] for k in auth.COUNT_KEYS)
        g = self.gate
        unauth, replayed = (g.unauthenticated, g.replayed) if g is not None else (0, 0)
        readings = self.readings_rejected + unauth + replayed
        bs = self.bridge_status.rejected() if self.bridge_status is not None else 0
        return {'messages_rejected': pbest + readings + self.poses_rejected
                + c['own_name_rejected'] + auth_drops + bs,
                'pbest_rejected': pbest,
                **{k: c[k] for k in auth.COUNT_KEYS},
                'readings_rejected': readings,
                'readings_unauthenticated': unauth,
                'readings_replayed': replayed,
                'poses_rejected': self.poses_rejected,
                'bridge_status_rejected': bs,
                **{k: c[k] for k in ('own_name_rejected', 'pbest_superseded', 'flood_senders',
                                     'catch_ups')}}

    def _bridge_lost(self, why: str) -> None:
        it = self.learner.agent.iteration
        ck = self.files.checkpoint_path
        kept = (f'checkpoint of iteration {it - 1} kept in {ck}'
                if ck is not None and ck.exists()
                else 'no checkpoint yet')
        raise NodeExit(EXIT_BRIDGE_LOST,
                       f'{self.robot}: lost the bridge ({why}) in iteration {it}: wheels '
                       f'stopped, {kept}; exit {EXIT_BRIDGE_LOST} (restart to resume)')

    def _on_iteration(self, record: dict) -> None:
        if record['type'] != 'deploy':
            record['rejections'] = self.rejections()
        with _exits():
            self.files.iteration(record)
        self._publish_status()

    def _write_final(self) -> None:
        if self.learner.final_best is not None:
            with _exits():
                self.files.final({**self.learner.final_record(), 'rejections': self.rejections()})
        self._publish_status()
        self.get_logger().info(f'{self.robot}: done')

    def _publish_status(self) -> None:
        lr = self.learner
        s = LearnerStatus()
        s.header.stamp = s_to_stamp(lr.time) if lr.time > 0 else self.get_clock().now().to_msg()
        s.robot = self.robot
        s.epoch = lr.epoch
        s.algorithm = lr.config.optimiser.algorithm
        s.phase = lr.phase
        s.iteration = lr.agent.iteration
        s.round = lr.agent.round
        s.evaluations = lr.agent.evaluations
        _, est, n = lr.agent.best()
        s.best_fitness = float(est) if n > 0 and math.isfinite(est) else float('nan')
        s.neighbours = [f'robot_{k}' for k in lr.neighbours]
        r = self.rejections()
        s.messages_rejected = r['messages_rejected']
        s.readings_rejected = r['readings_rejected']
        s.poses_rejected = r['poses_rejected']
        s.own_name_rejected = r['own_name_rejected']
        s.pbest_superseded = r['pbest_superseded']
        s.pbest_unauthenticated = r['pbest_unauthenticated']
        s.pbest_bad_tag = r['pbest_bad_tag']
        s.pbest_replayed = r['pbest_replayed']
        s.pbest_ahead = r['pbest_ahead']
        s.bridge_status_rejected = r['bridge_status_rejected']
        s.flood_senders = r['flood_senders']
        if self.status_signer is not None:
            # Signed (seq, auth last): the bridges trust `done` only from a verified status.
            self.status_pub.publish(sign_status(bytes(serialize_message(s)), self.status_signer))
        else:
            self.status_pub.publish(s)
        self._published_phase = lr.phase
        self._next_status = time.monotonic() + STATUS_PERIOD_S

    # ------------------------------------------------------------------ run
    def _peers_discovered(self) -> bool:
        if self.peers <= 1 or self.count_publishers(qos.PBEST) >= self.peers:
            return True
        now = time.monotonic()
        if self.discovery_deadline is None:
            self.discovery_deadline = now + DISCOVERY_S
        if now < self.discovery_deadline:
            return False
        self.get_logger().warning(
            f'{self.robot}: {self.count_publishers(qos.PBEST)} of {self.peers} learners '
            f'discovered after {DISCOVERY_S:g} s; starting anyway')
        self.peers = 1                            # warn once
        return True

    def run(self) -> None:
        if self.files.already_done and self.exit_when_done:
            return
        timeout = self.bridge_timeout
        while rclpy.ok(context=self.context) and not (self.done and self.exit_when_done):
            self.loop.spin_once(0.2 if self.held_reading is None else 0.02)
            if self.held_reading is not None and self._peers_discovered():
                data, self.held_reading = self.held_reading, None
                self._on_proximity(data)
            now = time.monotonic()
            if now >= self._next_status:
                self._publish_status()
            if timeout and not self.done and now - self.last_input_wall > timeout:
                self.stop_wheels()
                self._bridge_lost(f'no readings or /bridge/status for {timeout:g} s')

    def stop_wheels(self) -> None:
        """Best effort: command a stop (the context may already be shutting down)."""
        try:
            stamp = self.last_stamp or b'\x00' * 8
            self.cmd_pub.publish(self.cmd_template.set(stamp, 0.0, 0.0, self.session))
        except Exception:  # noqa: BLE001  (shutdown races must not turn exit 0 into a crash)
            pass

    def close(self) -> None:
        self.files.close()
        self.loop.destroy()



@contextmanager
def _exits():
    """Records or checkpoint that cannot be written end the node: exit 4, one line."""
    try:
        yield
    except OutputError as exc:
        raise NodeExit(EXIT_OUTPUT, str(exc)) from None


def _cleanup(node: Learner) -> None:
    node.stop_wheels()
    node.close()


def main(args: list[str] | None = None) -> int:
    return run_node('learner', Learner, Learner.run, cleanup=_cleanup,
                    config_errors=(ConfigError,), args=args, own_signals=True)


if __name__ == '__main__':
    sys.exit(main())
