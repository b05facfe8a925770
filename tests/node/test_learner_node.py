"""The learner node: lockstep answers, shared candidates, validation, parameters, signals."""
from __future__ import annotations

import json
import math
import signal
import struct
import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_msgs.msg import BridgeStatus, Candidate, LearnerStatus, PersonalBests, Proximity

from swarm_pso_node import auth, keyring, links
from swarm_pso_node.ros.cdr import parse_pbest_header, sign_pbest, sign_status, verified_status
from swarm_pso_node.learner_node import Learner
from swarm_pso_node.ros.qos import COMMAND_QOS, PBEST_QOS, PBEST_SUB_QOS, SENSOR_QOS, STATUS_QOS

ROOT = Path(__file__).resolve().parents[2]
LEARNER = ROOT / 'ros2_ws' / 'install' / 'swarm_pso_node' / 'lib' / 'swarm_pso_node' / 'learner'
PERIOD_NS = 128_000_000

SHORT = {'robots': 2, 'learning.iterations': 1, 'learning.eval_s': 0.256,
         'learning.randomise_s': 0.0, 'learning.final_runs': 2, 'learning.final_eval_s': 0.256,
         'learning.exchange_s': 0.256, 'learning.barrier_timeout_s': 1.0,
         'optimiser.population': 2, 'seed': 3, 'auth': False}


class FakeBridge:
    """Publishes readings one step at a time and collects what the learner sends back."""

    def __init__(self, context, key: bytes | None = None) -> None:
        # With robot_0's link key its readings carry a session and their MAC, like the
        # sim bridge's (swarm_pso_node/links.py).
        self.key = key
        self.session = keyring.new_session()
        self.node = Node('fake_bridge', context=context)
        self.prox = self.node.create_publisher(Proximity, '/robot_0/proximity', SENSOR_QOS)
        self.pbest_pub = self.node.create_publisher(PersonalBests, '/swarm/pbest', PBEST_QOS)
        self.cmds: list[TwistStamped] = []
        self.pbests: list[PersonalBests] = []
        self.status: list[LearnerStatus] = []
        self.node.create_subscription(TwistStamped, '/robot_0/cmd_vel', self.cmds.append, COMMAND_QOS)
        self.node.create_subscription(PersonalBests, '/swarm/pbest', self._pbest, PBEST_SUB_QOS)
        self.pbest_raw: list[bytes] = []      # every /swarm/pbest message, as received
        self.node.create_subscription(PersonalBests, '/swarm/pbest', self.pbest_raw.append,
                                      PBEST_SUB_QOS, raw=True)
        self.node.create_subscription(LearnerStatus, '/robot_0/status', self.status.append, STATUS_QOS)
        self.status_raw: list[bytes] = []     # as received (signed with auth on)
        self.node.create_subscription(LearnerStatus, '/robot_0/status', self.status_raw.append,
                                      STATUS_QOS, raw=True)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def learner_hears_pbest(self) -> bool:
        """pbest_pub is matched with the learner's two /swarm/pbest readers (its hot one
        and the catch-up one it holds until its first wait is over) besides our two."""
        return self.pbest_pub.get_subscription_count() >= 4

    def _pbest(self, msg: PersonalBests) -> None:
        if msg.robot == 'robot_0':
            self.pbests.append(msg)

    def spin_until(self, cond, timeout: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
            if cond():
                return True
        return False

    def reading(self, k: int, values=(0.0,) * 9, key: bytes | None = None,
                session: bytes | None = None) -> Proximity:
        """Step k's reading, tagged under ``key`` (default: ours) in ``session``."""
        key = self.key if key is None else key
        session = self.session if session is None else session
        msg = Proximity(robot='robot_0', step=k)
        sec, nsec = divmod(k * PERIOD_NS, 1_000_000_000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.values = [float(v) for v in values]
        msg.true_values = [float(v) for v in values]
        msg.session = list(session)
        if key is not None:
            msg.auth = list(links.reading_auth(key, session, 'robot_0', struct.pack(
                '<iI', sec, nsec), k, msg.values, msg.true_values))
        return msg

    def step(self, k: int, values=(0.0,) * 9) -> TwistStamped:
        msg = self.reading(k, values)
        n = len(self.cmds)
        for _ in range(20):            # re-send like the bridge if an answer is late
            self.prox.publish(msg)
            if self.spin_until(lambda: len(self.cmds) > n, 0.5):
                break
        assert len(self.cmds) > n, f'no answer to step {k}'
        return self.cmds[-1]


def start_learner(context, out: Path, settings: dict) -> tuple[Learner, threading.Thread]:
    """robot_0's learner with SHORT and ``settings``, running in a thread; keys_file
    'write': the key files of two robots are written into ``out``/keys first, and the
    learner gets robot_0's."""
    settings = {**SHORT, **settings}
    if settings.get('keys_file') == 'write':
        paths = keyring.write_all(out, keyring.generate(2))
        settings['keys_file'] = str(paths['robot_0'])
    overrides = [Parameter(k, value=v) for k, v in settings.items()]
    overrides.append(Parameter('output_dir', value=str(out)))
    node = Learner(context=context, namespace='/robot_0', parameter_overrides=overrides)
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    return node, thread


@pytest.fixture
def learner(rclpy_context, tmp_path, request):
    node, thread = start_learner(rclpy_context, tmp_path, getattr(request, 'param', {}))
    yield node, thread, tmp_path
    node.done = True
    thread.join(timeout=5)
    node.close()
    node.destroy_node()


def test_lockstep_answers_share_candidates_and_finish(learner, rclpy_context):
    node, thread, out = learner
    bridge = FakeBridge(rclpy_context)
    assert bridge.spin_until(lambda: bridge.node.count_subscribers('/robot_0/proximity') > 0)
    # The first status (transient local) must be in before the first phase change.
    assert bridge.spin_until(lambda: bool(bridge.status))
    steps = 0
    while thread.is_alive() and steps < 400:
        cmd = bridge.step(steps)
        stamp = cmd.header.stamp
        assert stamp.sec * 1_000_000_000 + stamp.nanosec == steps * PERIOD_NS   # echoes the reading
        assert math.isfinite(cmd.twist.linear.x) and math.isfinite(cmd.twist.angular.z)
        steps += 1
    assert not thread.is_alive(), 'the learner did not finish'
    # One particle per robot: 1 evaluation (2 steps), barrier (timeout: robot_1 is silent),
    # the final announcement, the re-test of the final pool (its own personal best only:
    # all 5 runs are robot_1's, a claimant never confirms itself, so robot_0 stands still),
    # its (empty) results, then the final test of 1 run of 2 steps.
    assert bridge.spin_until(lambda: bridge.pbests and bridge.status[-1].phase == 'done', 5)
    msg, pool = bridge.pbests[-2], bridge.pbests[-1]
    assert (msg.robot_index, msg.iteration, msg.final) == (0, 0, True)
    assert msg.candidates and all(len(c.position) == 24 for c in msg.candidates)
    assert any(c.is_pbest and c.count == 1 for c in msg.candidates)
    assert (pool.robot_index, pool.iteration, pool.final) == (0, 1, True)
    assert list(pool.candidates) == []
    final = [json.loads(r) for r in (out / 'robot_0.jsonl').read_text().splitlines()][-1]
    assert final['selection'] == 'estimate'          # nobody else confirmed anything
    phases = [s.phase for s in bridge.status]
    assert 'evaluating' in phases and 'waiting' in phases and phases[-1] == 'done'
    records = (out / 'robot_0.jsonl').read_text().splitlines()
    assert len(records) == 2 and (out / 'checkpoints' / 'robot_0.json').is_file()
    assert 'robot_1' in bridge.status[-1].neighbours or bridge.status[-1].neighbours == []


def test_lying_neighbours_are_rejected_and_counted(learner, rclpy_context):
    node, thread, _ = learner
    bridge = FakeBridge(rclpy_context)
    assert bridge.spin_until(bridge.learner_hears_pbest)
    bad = PersonalBests(robot='robot_1', robot_index=1, iteration=0, round=0, final=True)
    c = Candidate(particle=1, born=0, is_pbest=True, count=1, mean=float('nan'), m2=0.0)
    c.position = [0.0] * 24
    short = Candidate(particle=1, born=0, is_pbest=True, count=1, mean=0.5, m2=0.0)
    short.position = [0.0] * 3
    for cand in (c, short):
        bad.candidates = [cand]
        bridge.pbest_pub.publish(bad)
    impostor = PersonalBests(robot='robot_7', robot_index=7)
    bridge.pbest_pub.publish(impostor)
    # Someone else speaking under the learner's own name.
    own = PersonalBests(robot='robot_0', robot_index=0, iteration=0, round=0)
    bridge.pbest_pub.publish(own)
    assert bridge.spin_until(lambda: node.rejections()['pbest_rejected'] >= 1 and node.intake.own_name_rejected >= 1, 10)
    # Per sender only the newest message is validated, at the next control step: the two
    # bad robot_1 messages cost one validation (rejected) and one is superseded.
    for k in range(3):
        bridge.step(k)
    assert node.rejections()['pbest_rejected'] >= 2
    assert node.rejections()['pbest_rejected'] + node.intake.superseded >= 3
    assert bridge.spin_until(lambda: bridge.status and bridge.status[-1].messages_rejected >= 3, 5)
    st = bridge.status[-1]
    assert st.own_name_rejected == 1 and st.messages_rejected >= 3
    assert 1 not in node.learner.latest


def test_a_flood_is_latest_only_and_counted(learner, rclpy_context):
    node, thread, _ = learner
    bridge = FakeBridge(rclpy_context)
    assert bridge.spin_until(bridge.learner_hears_pbest)
    bridge.step(0)
    msg = PersonalBests(robot='robot_1', robot_index=1, iteration=0, round=0)
    c = Candidate(particle=1, born=0, is_pbest=True, count=1, mean=0.5, m2=0.0)
    c.position = [0.0] * 24
    msg.candidates = [c]
    for _ in range(40):
        bridge.pbest_pub.publish(msg)
    assert bridge.spin_until(lambda: node.intake.superseded >= 20, 10)
    bridge.step(1)
    assert node.intake.flood_senders == {'robot_1'}
    assert 1 in node.learner.latest                  # the newest one was used
    assert bridge.spin_until(lambda: bridge.status and list(bridge.status[-1].flood_senders)
                             == ['robot_1'], 10)


def test_catch_up_reader_brings_what_the_hot_reader_cannot(rclpy_context, tmp_path):
    """The learner's own /swarm/pbest reader is best effort and gets no history: a robot's
    message sent before the learner started reaches it through the catch-up reader, which
    is open until the first wait is over and again when a wait runs long. Twins of one
    message (both readers) and history are not counted as replays or supersessions."""
    from rclpy.serialization import serialize_message
    rings = keyring.generate(2)
    paths = keyring.write_all(tmp_path, rings)
    signer = auth.Signer(keyring.load(paths['robot_1']).signing_key())
    keys = rings['bridge'].links

    def robot_1(iteration: int, final: bool) -> bytes:
        msg = PersonalBests(robot='robot_1', robot_index=1, iteration=iteration, round=0,
                            final=final)
        c = Candidate(particle=1, born=0, is_pbest=True, count=1, mean=0.5, m2=0.0)
        c.position = [0.0] * 24
        msg.candidates = [c]
        return sign_pbest(bytes(serialize_message(msg)), signer)

    bridge = FakeBridge(rclpy_context, keys['robot_0'])
    bridge.pbest_pub.publish(robot_1(0, False))          # before the learner exists
    node, thread = start_learner(rclpy_context, tmp_path, {
        'auth': True, 'keys_file': str(paths['robot_0']),
        'learning.barrier_timeout_s': 8.0})
    try:
        assert node.catch_up_sub is not None and node.intake.catch_ups == 1
        assert bridge.spin_until(lambda: bridge.node.count_subscribers('/robot_0/proximity') > 0)
        # Matching the new reader takes a moment (longer under load): the history comes then.
        assert bridge.spin_until(lambda: 1 in node.intake.pending, 30)
        k = 0
        while node.learner.phase != 'final_wait' and k < 40:
            bridge.step(k)
            k += 1
        # The first barrier was met by robot_1's early message (no timeout, not stale),
        # and with that wait over the catch-up reader was closed.
        assert node.learner.phase == 'final_wait' and not node.learner.stale
        assert 1 in node.learner.latest and node.catch_up_sub is None
        # robot_1 says nothing final: once the wait is CATCH_UP_STEPS past the exchange
        # time, the catch-up reader is open again.
        while node.catch_up_sub is None and k < 60:
            bridge.step(k)
            k += 1
        assert node.catch_up_sub is not None and node.intake.catch_ups == 2
        assert node.learner.phase == 'final_wait'
        bridge.pbest_pub.publish(robot_1(0, True))       # its final word, now to both readers
        while node.learner.phase == 'final_wait' and k < 120:
            bridge.step(k)
            k += 1
        assert node.learner.phase != 'final_wait' and not node.learner.stale
        assert node.learner.latest[1].final and node.catch_up_sub is None
        bridge.spin_until(lambda: False, 0.5)            # late twins, if any
        r = node.rejections()
        assert (r['messages_rejected'], r['pbest_replayed'], r['pbest_superseded']) == (0, 0, 0), r
    finally:
        node.done = True
        thread.join(timeout=5)
        node.close()
        node.destroy_node()


@pytest.mark.parametrize('args,text', [
    (['-p', 'learning.iterations:=0'], 'learning.iterations'),
    (['-p', 'optimiser.algorithm:=nope'], 'must be one of'),
    (['-p', 'robots:=2', '-p', 'robot_index:=5'], 'robot index 5'),
    (['-p', 'learning.eval_s:=abc'], 'expected float'),
    (['-p', 'arena.profile:=/nonexistent.yaml'], 'arena.profile'),
    (['-p', 'auth:=true'], 'no keys_file is given'),
    (['-p', 'keys_file:=/nonexistent/robot_0.keys'], 'key file /nonexistent/robot_0.keys'),
])
def test_bad_parameters_exit_2_with_a_clear_message(ros_process, args, text):
    proc = ros_process([str(LEARNER), '--ros-args', '-r', '__ns:=/robot_0', *args])
    assert proc.proc.wait(timeout=30) == 2
    out = proc.output()
    assert text in out and 'Traceback' not in out


def test_another_processs_key_file_is_refused(ros_process, tmp_path):
    """A learner takes only its own key file: robot_1's (or the bridge's) is refused."""
    paths = keyring.write_all(tmp_path, keyring.generate(2))
    for owner in ('robot_1', 'bridge'):
        proc = ros_process([str(LEARNER), '--ros-args', '-r', '__ns:=/robot_0', '-p', 'robots:=2',
                            '-p', f'keys_file:={paths[owner]}'])
        assert proc.proc.wait(timeout=30) == 2
        out = proc.output()
        assert f'holds the keys of {owner}, not of robot_0' in out and 'Traceback' not in out


def test_sigterm_and_sigint_exit_0(ros_process):
    for sig in (signal.SIGTERM, signal.SIGINT):
        proc = ros_process([str(LEARNER), '--ros-args', '-r', '__ns:=/robot_0',
                            '-p', 'auth:=false'])
        proc.wait_for_output(r'robot_0: pso_nr', timeout=30)
        proc.send_signal(sig)
        assert proc.proc.wait(timeout=20) == 0, proc.output()


def test_lost_bridge_stops_and_exits_3(ros_process, tmp_path):
    # No bridge at all: after bridge_timeout_s of wall time without readings or
    # /bridge/status the learner says so in one line and exits 3 (the deadline below is
    # a generous upper bound, not a timing check).
    proc = ros_process([str(LEARNER), '--ros-args', '-r', '__ns:=/robot_0',
                        '-p', 'bridge_timeout_s:=2.0', '-p', f'output_dir:={tmp_path}',
                        '-p', 'auth:=false'])
    assert proc.proc.wait(timeout=90) == 3, proc.output()
    out = proc.output()
    lines = [ln for ln in out.splitlines() if 'lost the bridge' in ln]
    assert len(lines) == 1 and 'no readings or /bridge/status for 2 s' in lines[0], out
    assert 'Traceback' not in out


def test_restarted_with_resume_never_refuses_to_record_twice(ros_process, tmp_path):
    (tmp_path / 'robot_0.jsonl').write_text('{"type": "iteration", "iteration": 0}\n')
    proc = ros_process([str(LEARNER), '--ros-args', '-r', '__ns:=/robot_0',
                        '-p', 'resume:=never', '-p', f'output_dir:={tmp_path}'])
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    assert 'would record them twice' in proc.output()


@pytest.fixture
def sim_time_learner(rclpy_context, tmp_path):
    overrides = [Parameter(k, value=v) for k, v in SHORT.items()]
    overrides += [Parameter('output_dir', value=str(tmp_path)),
                  Parameter('use_sim_time', value=True)]
    node = Learner(context=rclpy_context, namespace='/robot_0', parameter_overrides=overrides)
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    yield node
    node.done = True
    thread.join(timeout=5)
    node.close()
    node.destroy_node()


def _call(executor, client, request, timeout=60.0):
    assert client.wait_for_service(timeout_sec=timeout), client.srv_name
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert future.done(), f'{client.srv_name} did not answer'
    return future.result()


def test_param_set_on_a_learner_is_refused_with_a_reason(sim_time_learner, ros_env):
    """A learner reads its parameters once: ``scripts/ros2 param set`` must say so, not
    answer "successful" and change nothing (issue: a set seed that did nothing)."""
    import subprocess
    res = subprocess.run([str(ROOT / "scripts" / "ros2"), "param", "set",
                          '/robot_0/learner', 'learning.eval_s', '9.0'], env=ros_env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode != 0, res.stdout + res.stderr
    assert 'Setting parameter failed' in res.stderr and 'read-only' in res.stderr, res.stderr
    assert sim_time_learner.get_parameter('learning.eval_s').value == 0.256


def test_wait_loop_serves_parameters_type_descriptions_and_sim_time(sim_time_learner,
                                                                    rclpy_context):
    """The learner has no executor: its wait loop serves the parameter and
    type-description services and feeds /clock to its clock (use_sim_time)."""
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from type_description_interfaces.srv import GetTypeDescription

    node = Node('param_client', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    try:
        base = '/robot_0/learner'
        got = _call(executor, node.create_client(GetParameters, f'{base}/get_parameters'),
                    GetParameters.Request(names=['seed', 'robots', 'learning.eval_s']))
        assert [v.integer_value for v in got.values[:2]] == [3, 2]
        assert got.values[2].double_value == 0.256
        listed = _call(executor, node.create_client(ListParameters, f'{base}/list_parameters'),
                       ListParameters.Request())
        assert {'seed', 'optimiser.population', 'use_sim_time'} <= set(listed.result.names)
        same = ParameterMsg(name='seed', value=ParameterValue(
            type=ParameterType.PARAMETER_INTEGER, integer_value=3))
        answer = _call(executor, node.create_client(SetParameters, f'{base}/set_parameters'),
                       SetParameters.Request(parameters=[same]))
        # Read once at start: a change is refused with a reason, never "successful".
        assert len(answer.results) == 1 and not answer.results[0].successful
        assert 'read-only' in answer.results[0].reason, answer.results[0].reason

        infos = []
        assert helpers_spin(executor, lambda: bool(
            infos.extend(node.get_publishers_info_by_topic('/robot_0/cmd_vel')) or infos))
        described = _call(executor, node.create_client(
            GetTypeDescription, f'{base}/get_type_description'), GetTypeDescription.Request(
                type_name='geometry_msgs/msg/TwistStamped',
                type_hash=str(infos[0].topic_type_hash), include_type_sources=False))
        assert described.successful, described.failure_reason
        assert described.type_description.type_description.type_name == \
            'geometry_msgs/msg/TwistStamped'

        clock_pub = node.create_publisher(Clock, '/clock', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        target = Clock()
        target.clock.sec = 4242

        def follows() -> bool:
            clock_pub.publish(target)
            return sim_time_learner.get_clock().now().nanoseconds == 4242 * 10 ** 9
        assert helpers_spin(executor, follows, timeout=60)
    finally:
        executor.shutdown()
        node.destroy_node()


def helpers_spin(executor, predicate, timeout: float = 60.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        executor.spin_once(timeout_sec=0.05)
    return True


@pytest.mark.parametrize('learner', [{'auth': True, 'keys_file': 'write'}], indirect=True)
def test_authenticated_sharing_drops_and_counts_forgeries(learner, rclpy_context):
    """With keys: the learner signs what it sends (pbest seq + tag, cmd_vel frame tag) and
    accepts only authentic, new messages; unsigned, wrongly keyed and replayed ones are
    dropped at intake and counted on status."""
    from rclpy.serialization import serialize_message
    started_ns = time.time_ns()      # seq is wall-clock ns: what this learner signs is later
    node, thread, out = learner
    rings = {o: keyring.load(keyring.path_for(out, o), o) for o in ('robot_1', 'bridge')}
    link = rings['bridge'].links
    keys = link
    bridge = FakeBridge(rclpy_context, link['robot_0'])
    # Both directions matched (the learner's publisher too: what it signs is read below).
    assert bridge.spin_until(lambda: bridge.learner_hears_pbest()
                             and bridge.node.count_publishers('/swarm/pbest') > 1, 30)
    cmd = bridge.step(0)
    stamp = struct.pack('<iI', cmd.header.stamp.sec, cmd.header.stamp.nanosec)
    # Tagged in the session of the reading it answers, under robot_0's link key only.
    assert links.command_ok(keys['robot_0'], bridge.session, cmd.header.frame_id, stamp,
                            cmd.twist.linear.x, cmd.twist.angular.z)
    assert not links.command_ok(keys['robot_1'], bridge.session, cmd.header.frame_id, stamp,
                                cmd.twist.linear.x, cmd.twist.angular.z)
    assert not links.command_ok(keys['robot_0'], keyring.new_session(), cmd.header.frame_id,
                                stamp, cmd.twist.linear.x, cmd.twist.angular.z)

    msg = PersonalBests(robot='robot_1', robot_index=1, iteration=0, round=0)
    c = Candidate(particle=1, born=0, is_pbest=True, count=1, mean=0.5, m2=0.0)
    c.position = [0.0] * 24
    msg.candidates = [c]
    raw = bytes(serialize_message(msg))
    robot_1 = auth.Signer(rings['robot_1'].signing_key())
    good = sign_pbest(raw, robot_1)
    # Not robot_1's signing key (the bridge's: nobody but robot_1 holds robot_1's).
    wrong_key = sign_pbest(raw, auth.Signer(keyring.generate(1)['robot_0'].signing_key()))
    # robot_1 itself (an insider) with a seq near 2**63: dropped, the window stays.
    far = auth.Signer(rings['robot_1'].signing_key())
    far.last_seq = 2**63 - 100
    ahead = sign_pbest(raw, far)
    # Unsigned, wrong key, ok, replay, far ahead; then each forgery again (repeats of a
    # dropped message are dropped from memory, without a second check: counted all the same).
    for data in (raw, wrong_key, good, good, ahead, wrong_key, good, wrong_key):
        bridge.pbest_pub.publish(data)

    # (Unsigned messages of earlier tests' publishers in this domain may come on top.)
    def counted() -> bool:
        return (node.verifier.unauthenticated >= 1 and node.verifier.bad_tag == 3
                and node.verifier.replayed == 2 and node.verifier.ahead == 1)
    assert bridge.spin_until(counted, 10), node.verifier.counts()
    later = sign_pbest(raw, robot_1)            # robot_1's next message: still heard
    bridge.pbest_pub.publish(later)
    assert bridge.spin_until(
        lambda: node.verifier.window.last.get('robot_1') == parse_pbest_header(later)[6], 10)
    for k in range(1, 4):
        bridge.step(k)
    assert 1 in node.learner.latest                     # the authentic one was used
    assert bridge.spin_until(lambda: bridge.status and bridge.status[-1].pbest_replayed == 2, 5)
    st = bridge.status[-1]
    assert st.pbest_unauthenticated >= 1 and st.pbest_bad_tag == 3 and st.pbest_ahead == 1
    assert st.messages_rejected >= st.pbest_unauthenticated + 6
    # Its status is signed: it verifies under robot_0's public key (the bridge's file),
    # as received, and never as robot_1's.
    sv = auth.status_verifier(rings['bridge'], ['robot_0', 'robot_1'], auth.max_ahead_ns(30))
    mine = [raw for raw in bridge.status_raw if verified_status(sv, 'robot_0', raw) is not None]
    assert mine and all(verified_status(sv, 'robot_1', raw) is None for raw in mine)

    # What the learner itself sends arrives as it was signed and verifies under its key,
    # with growing seq. Other robot_0 publishers in this domain (learner processes of
    # earlier tests, with their own keys) are told apart by the learner's own record of
    # what it published. Compared as received: a re-serialised message can differ from
    # the sent bytes in its alignment padding (seen: 2 of 332 bytes, about 1 run in 25).
    def signed() -> list[bytes]:
        return [raw for raw in bridge.pbest_raw if node.intake.was_sent(raw)]
    k = 4
    while len(signed()) < 2 and k < 400 and not node.done:
        bridge.step(k)
        k += 1
    bridge.spin_until(lambda: len(signed()) >= 2, 10)     # late deliveries under load
    sent = signed()
    assert len(sent) >= 2, 'the learner shared nothing signed'
    v = auth.Verifier({'robot_0': rings['robot_1'].public_key('robot_0')}, auth.max_ahead_ns(30))
    for data in sent:
        robot, *_, seq, tag_at = parse_pbest_header(data)
        assert robot == 'robot_0' and seq >= started_ns
        assert v.check('robot_0', seq, data, tag_at) is None


@pytest.mark.parametrize('learner', [{'auth': True, 'keys_file': 'write'}], indirect=True)
def test_fake_readings_are_dropped_and_counted_and_the_learner_keeps_stepping(learner,
                                                                             rclpy_context):
    """Issue 21's attacks on readings: a well-formed reading with step 0 from an outsider
    (it once made the learner take it for a restarted bridge and exit) and fake readings
    one step ahead (every IR at 0, once accepted and learned from) are dropped and counted;
    they change neither the learner's step nor its answers. A replayed older step of the
    real session is dropped too; only a verified reading of a later session would be a
    restart."""
    node, thread, out = learner
    keys = keyring.load(keyring.path_for(out, 'bridge'), 'bridge').links
    bridge = FakeBridge(rclpy_context, keys['robot_0'])
    assert bridge.spin_until(lambda: bridge.node.count_subscribers('/robot_0/proximity') > 0)
    for k in range(5):
        bridge.step(k, values=(0.5,) * 9)
    assert node.last_step == 4
    n_cmds = len(bridge.cmds)
    outsider = keyring.new_session()                       # later than the real one
    fakes = [bridge.reading(0, key=b'\x00' * 32, session=outsider),   # "restart"
             bridge.reading(5, values=(0.0,) * 9, key=keys['robot_1']),  # one step ahead
             bridge.reading(5, values=(0.0,) * 9, key=b'\x00' * 32)]
    unsigned = bridge.reading(5, values=(0.0,) * 9)
    unsigned.auth = [0] * 32
    fakes.append(unsigned)
    replay = bridge.reading(2, values=(0.5,) * 9)          # authentic, an older step
    gate = node.gate
    # (Readings of earlier tests' publishers in this domain may come on top: deltas.)
    unauth0, replayed0 = gate.unauthenticated, gate.replayed
    for _ in range(5):       # one at a time: the reader's depth is small (SENSOR_QOS)
        for msg in fakes + [replay]:
            n = gate.unauthenticated + gate.replayed
            bridge.prox.publish(msg)
            assert bridge.spin_until(lambda: gate.unauthenticated + gate.replayed > n, 10)
    assert gate.unauthenticated - unauth0 >= 20 and gate.replayed - replayed0 >= 5
    assert thread.is_alive() and node.last_step == 4
    # No answer went out to any fake: only re-sent readings are answered twice.
    bridge.spin_until(lambda: False, 0.5)
    assert len(bridge.cmds) == n_cmds
    for k in range(5, 8):                                  # the real bridge goes on
        cmd = bridge.step(k, values=(0.5,) * 9)
        assert cmd.header.stamp.sec * 1_000_000_000 + cmd.header.stamp.nanosec == k * PERIOD_NS
    assert node.last_step == 7 and thread.is_alive()
    r = node.rejections()
    assert r['readings_unauthenticated'] >= 20 and r['readings_replayed'] >= 5
    assert r['readings_rejected'] >= 25
    assert bridge.spin_until(lambda: bridge.status and bridge.status[-1].readings_rejected >= 25)


@pytest.mark.parametrize('learner', [{'auth': True, 'keys_file': 'write',
                                      'optimiser.neighbourhood': 'closest_k'}], indirect=True)
def test_untagged_and_forged_poses_are_dropped_and_counted(learner, rclpy_context):
    """Issue 21: garbage /tracking/poses were used and not counted. Now only poses whose
    tag for this robot verifies under its track key are used; others are counted."""
    from swarm_msgs.msg import RobotPose2D, TrackedPoses

    from swarm_pso_node.ros.qos import TRACKING_QOS
    node, thread, out = learner
    ring = keyring.load(keyring.path_for(out, 'bridge'), 'bridge')
    keys = ring.tracks                                   # the poses' keys
    probe = FakeBridge(rclpy_context, ring.links['robot_0'])
    pub = probe.node.create_publisher(TrackedPoses, '/tracking/poses', TRACKING_QOS)
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0)
    session = keyring.new_session()

    def poses(key: bytes | None, x: float = 0.5) -> TrackedPoses:
        msg = TrackedPoses()
        msg.header.stamp.sec = 1
        msg.poses = [RobotPose2D(name='robot_0', x=x, y=0.5), RobotPose2D(name='robot_1', x=0.2)]
        msg.session = list(session)
        if key is not None:
            data = links.poses_bytes(struct.pack('<iI', 1, 0), ['robot_0', 'robot_1'],
                                     [(x, 0.5, 0.0), (0.2, 0.0, 0.0)])
            msg.tags = list(links.poses_tags([key, keys['robot_1']], session, data))
        return msg
    for msg in (poses(None), poses(keys['robot_1']), poses(b'\x00' * 32)):
        n = node.poses_rejected
        pub.publish(msg)
        assert probe.spin_until(lambda: node.poses_rejected > n, 10)
    assert node.pose_session is None                     # nothing was used
    pub.publish(poses(keys['robot_0']))
    assert probe.spin_until(lambda: node.pose_session == session, 10)
    assert node.rejections()['poses_rejected'] >= 3


@pytest.mark.parametrize('learner', [{'auth': True, 'keys_file': 'write'}], indirect=True)
def test_only_a_bridge_signed_status_counts_as_the_bridge_alive(learner, rclpy_context):
    """/bridge/status is signed by the bridge's Ed25519 key: unsigned ones, ones signed by
    another key and replays are dropped and counted (bridge_status_rejected), and do not
    count as liveness (an outsider could keep a learner waiting on a dead bridge); a
    status signed by the bridge does."""
    from rclpy.serialization import serialize_message
    from swarm_pso_node.ros.qos import STATUS_QOS as QOS
    node, thread, out = learner
    bridge_key = keyring.load(keyring.path_for(out, 'bridge'), 'bridge').signing_key()
    robot_key = keyring.load(keyring.path_for(out, 'robot_1'), 'robot_1').signing_key()
    fake = Node('fake_status', context=rclpy_context)
    pub = fake.create_publisher(BridgeStatus, '/bridge/status', QOS)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(fake)

    def spin_until(cond, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.02)
            if cond():
                return True
        return False
    assert spin_until(lambda: pub.get_subscription_count() > 0)
    m = BridgeStatus(mode='lockstep', step=3)
    raw = bytes(serialize_message(m))
    good = auth.Signer(bridge_key, auth.BRIDGE_STATUS)
    authentic = sign_status(raw, good)
    forged = [raw,                                                      # unsigned
              sign_status(raw, auth.Signer(robot_key, auth.BRIDGE_STATUS)),  # another key
              sign_status(raw, auth.Signer(bridge_key, auth.STATUS)),   # another kind
              authentic]                                                # replayed below
    v = node.bridge_status
    pub.publish(authentic)
    assert spin_until(lambda: node.last_input_wall > 0 and v.window.last.get('bridge'))
    for data in forged:
        n, before = v.rejected(), node.last_input_wall
        pub.publish(data)
        assert spin_until(lambda: v.rejected() > n), data[:8]
        assert node.last_input_wall == before          # not taken as a sign of life
    assert v.unauthenticated >= 1 and v.bad_tag >= 2 and v.replayed >= 1
    before = node.last_input_wall
    pub.publish(sign_status(raw, good))
    assert spin_until(lambda: node.last_input_wall > before)
    assert node.rejections()['bridge_status_rejected'] == v.rejected() >= 4
    assert thread.is_alive()
    fake.destroy_node()
