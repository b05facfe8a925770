"""System tests: scripts/run_swarm.sh with a real bridge and learner processes.

Short configurations only (configs/smoke.yaml); each test runs in the session's own
ROS domain with discovery on localhost, and the launcher kills what it starts.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'

EXPECTED_TOPICS = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/tracking/poses': 'swarm_msgs/msg/TrackedPoses',
    '/swarm/pbest': 'swarm_msgs/msg/PersonalBests',
}
for _k in range(3):
    EXPECTED_TOPICS.update({
        f'/robot_{_k}/proximity': 'swarm_msgs/msg/Proximity',
        f'/robot_{_k}/cmd_vel': 'geometry_msgs/msg/TwistStamped',
        f'/robot_{_k}/status': 'swarm_msgs/msg/LearnerStatus',
    })


def _env(ros_env: dict) -> dict:
    env = dict(ros_env)
    env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'   # SIGKILLed robots leave no /dev/shm segments
    return env


_STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _kill_launchers():
    """Whatever happens to a test, its launcher's process group goes (by PID)."""
    yield
    while _STARTED:
        proc = _STARTED.pop()
        if proc.poll() is None:
            for sig in (signal.SIGINT, signal.SIGKILL):
                try:
                    os.killpg(proc.pid, sig)
                    proc.wait(timeout=10)
                    break
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    continue


def _launch(out: Path, ros_env: dict, *extra: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        ['bash', str(RUN), '--config', str(SMOKE), '--out', str(out),
         '--domain-id', ros_env['ROS_DOMAIN_ID'], *extra],
        env=_env(ros_env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)
    _STARTED.append(proc)
    return proc


def _finish(proc: subprocess.Popen, timeout: float = 240) -> str:
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        pytest.fail(f'run_swarm.sh did not finish in {timeout} s:\n{out}')
    return out


def _records(out: Path, robot: int) -> list[dict]:
    path = out / f'robot_{robot}.jsonl'
    if not path.exists():
        return []
    text = path.read_text()
    lines = text.split('\n')
    # The last line is only complete once its newline is there: a test polling the file
    # can read a record while the learner is still writing it.
    return [json.loads(line) for line in lines[:-1] if line.strip()]


def _gone(pid: int) -> bool:
    """Dead (reaped, or a zombie): a SIGKILLed process acts on the signal only when its
    current system call returns, so a record write in flight can land after kill()."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] == 'Z'
    except FileNotFoundError:
        return True


def _wait_for(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(0.1)
    pytest.fail(f'timed out waiting for {what}')


def _learner_pids(out: Path) -> list[int]:
    _wait_for(lambda: (out / 'pids').exists(), 60, 'the launcher to record its PIDs')
    pids = [int(p) for p in (out / 'pids').read_text().split()]
    return pids[2:]          # launcher, bridge, then the learners in robot order


def test_smoke_run_topics_outputs_and_exit_code(tmp_path, ros_env, rclpy_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from swarm_pso_node.ros.control_client import ControlClients
    out = tmp_path / 'run'
    node = Node('topic_probe', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    clients: list[ControlClients] = []

    def call_pause(value: bool) -> None:
        # Signed with the run's operator key (the bridge serves no one else).
        future = clients[0].pause.call_async(clients[0].pause_request(value))
        executor.spin_until_future_complete(future, timeout_sec=30)
        assert future.done() and future.result().success, future.result()

    # The swarm starts paused and runs when the test resumes it (/bridge/pause), so
    # discovery can take as long as it takes: the run itself lasts only seconds.
    proc = _launch(out, ros_env, '--set', 'learning.iterations=6', '--set', 'bridge.start_paused=true')
    seen: dict[str, list[str]] = {}
    try:
        clients.append(ControlClients(node, _operator_key(out)))
        assert clients[0].pause.wait_for_service(timeout_sec=120), 'no /bridge/pause service'
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            seen.update(dict(node.get_topic_names_and_types()))
            if all(t in seen for t in EXPECTED_TOPICS):
                break
            time.sleep(0.05)
        call_pause(False)
    finally:
        executor.shutdown()
        node.destroy_node()
    log = _finish(proc)
    assert proc.returncode == 0, log
    for topic, type_name in EXPECTED_TOPICS.items():
        assert topic in seen, f'{topic} never appeared; saw {sorted(seen)}'
        assert type_name in seen[topic]

    summary = json.loads((out / 'summary.json').read_text())
    for key in ('robots', 'algorithm', 'seed', 'dimension', 'particles', 'iterations_completed',
                'evaluations', 'best_position', 'in_run_best', 'selected', 'final_evaluation',
                'sim_time_s', 'wall_time_s', 'real_time_factor', 'robots_failed', 'config'):
        assert key in summary, key
    assert summary['robots'] == 3 and summary['dimension'] == 24 and summary['particles'] == 6
    assert summary['iterations_completed'] == 6
    assert summary['robots_failed'] == []
    # Every final-test run was done. Should a robot's pool wait have timed out (a late
    # message on a loaded machine), the robots disagree and the other choice's runs are
    # reported apart (summary final_evaluation.choices).
    fe = summary['final_evaluation']
    assert fe['runs'] + sum(c['runs'] for c in fe.get('choices', [])[1:]) == 3, fe
    assert 0.0 <= fe['mean'] <= 1.0
    assert len(summary['best_position']) == 24
    # The final pool (6 personal bests) re-tested 5 times each over the robots, the best
    # re-test tested (all 5 runs, unless a robot came up late, e.g. on a loaded machine).
    assert summary['selected']['by'] == 'retest' and summary['selected']['retest_runs'] >= 1
    assert summary['best_position'] == summary['selected']['position']
    if not any(r['stale'] for k in range(3) for r in _records(out, k) if r['type'] == 'iteration'):
        assert summary['selected']['retest_runs'] == 5
    # pso_nr, 2 particles per robot: 2 evaluations in iteration 0, 2 + 2 re-evaluations after.
    assert summary['evaluations'] == 3 * (2 + 5 * 4)
    for k in range(3):
        recs = _records(out, k)
        its = [r for r in recs if r['type'] == 'iteration']
        assert [r['iteration'] for r in its] == list(range(6))
        assert [len(r['fitness_samples']) for r in its] == [2, 4, 4, 4, 4, 4]
        assert [r['type'] for r in recs].count('final') == 1
        assert (out / 'checkpoints' / f'robot_{k}.json').is_file()
    ctrl = yaml.safe_load((out / 'best_controller.yaml').read_text())
    assert len(ctrl['weights']) == 24 and ctrl['profile'] == 'khepera3'
    assert (out / 'fitness.png').stat().st_size > 1000
    # Diversity of the swarm's personal bests, from the bests on /swarm/pbest.
    assert [r['iteration'] for r in summary['diversity_per_iteration']] == list(range(6))
    assert all(r['pbests'] == 6 and r['euclidean'] > 0
               for r in summary['diversity_per_iteration']), summary['diversity_per_iteration']
    assert (out / 'diversity.png').stat().st_size > 1000
    assert 'iter    6/6' in log


def test_recorded_bag_of_a_run(tmp_path, ros_env):
    """run_swarm.sh --record: an MCAP bag in the run folder that scripts/ros2 bag info
    describes and that decodes from its own schemas (as Foxglove reads it), with the
    swarm's topics, their types and one reading and command per robot and step."""
    import re
    import subprocess

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = tmp_path / 'run'
    log = _finish(_launch(out, ros_env, '--set', 'learning.iterations=3', '--record'))
    bag = out / 'bag'
    assert f'bag: {bag} (Recorded ' in log, log
    info = subprocess.run([str(ROOT / 'scripts' / 'ros2'), 'bag', 'info', str(bag)],
                          env=_env(ros_env), capture_output=True, text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    listed = {m[0]: (m[1], int(m[2])) for m in re.findall(
        r'Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \|', info.stdout)}
    decoded: dict[str, list] = {}
    with open(bag / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages():
            decoded.setdefault(channel.topic, []).append((schema.name, msg))
    assert {t: len(m) for t, m in decoded.items()} == {t: c for t, (_, c) in listed.items()}
    for topic, type_name in EXPECTED_TOPICS.items():
        assert listed.get(topic, ('', 0))[0] == type_name, (topic, info.stdout)
        assert {name for name, _ in decoded[topic]} == {type_name}
    bridge = json.loads((out / 'summary.json').read_text())['bridge']
    steps = bridge['steps']
    assert steps > 100
    print(f'bridge steps {steps}, timeouts {bridge["timeouts"]};',
          {t: c for t, (_, c) in sorted(listed.items())})
    for k in range(3):
        # The recorder subscribed before the nodes existed: the bridge's readings of
        # every step are there (re-sends add duplicates, hence the set).
        readings = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m.step
                    for _, m in decoded[f'/robot_{k}/proximity']}
        seen = set(readings.values())
        assert len(seen) >= 0.9 * steps and max(seen) <= steps, (k, len(seen), steps)
        commands = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                    for _, m in decoded[f'/robot_{k}/cmd_vel']}
        # Every command answers a recorded reading. One per step only if the bridge never
        # stepped on without an answer: on a heavily loaded machine a robot can miss its
        # step deadline, go stale and be stepped without (bridge 'timeouts').
        # (stamp 0: a stop the learner sends before its first reading or when it ends.)
        assert commands - {0} and commands - {0} <= set(readings), k
        if bridge['timeouts'] == 0:
            assert len(commands) >= 0.9 * steps, (k, len(commands), steps)
    assert decoded['/swarm/pbest'] and all(m.candidates for _, m in decoded['/swarm/pbest'])


def _fitness_records(out: Path, robots: int) -> list:
    table = []
    for k in range(robots):
        for r in _records(out, k):
            if r['type'] == 'iteration':
                table.append((k, r['iteration'], r['fitness_samples']))
            else:
                table.append((k, 'final', r['samples']))
    return table


def test_in_process_run_equals_the_multi_process_run(tmp_path, ros_env):
    multi, single = tmp_path / 'multi', tmp_path / 'single'
    # "No faults": a generous step timeout, so a learner slowed down by a busy CI machine
    # is waited for instead of being stopped for a step.
    proc = _launch(multi, ros_env, '--set', 'bridge.step_timeout=10.0')
    log = _finish(proc)
    assert proc.returncode == 0, log
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(single),
                          '--in-process'], env=_env(ros_env), capture_output=True, text=True,
                         timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    a, b = _fitness_records(multi, 3), _fitness_records(single, 3)
    assert len(a) == len(b) == 3 * 3
    assert a == b


def test_claim_confirmation_over_ros_equals_in_process(tmp_path, ros_env):
    """optimiser.confirm_runs through the learner nodes' parameters: a lying robot's
    inflated claims are re-tested by the others before they can attract (claims.py), and
    the ROS run's records are the in-process run's."""
    multi, single = tmp_path / 'multi', tmp_path / 'single'
    sets = ['--set', 'optimiser.confirm_runs=1', '--set', 'faults.liars=[1]',
            '--set', 'faults.lie=inflate']
    proc = _launch(multi, ros_env, '--set', 'bridge.step_timeout=10.0', *sets)
    log = _finish(proc)
    assert proc.returncode == 0, log
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(single),
                          '--in-process', *sets], env=_env(ros_env), capture_output=True,
                         text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr

    def learning(out):
        return [(k, r['iteration'], r['fitness_samples'], r['evaluations'], r['confirm'],
                 [(p['nbest'], p['nbest_by']) for p in r['particles']])
                for k in range(3) for r in _records(out, k) if r['type'] == 'iteration']
    a, b = learning(multi), learning(single)
    assert len(a) == 2 * 3 and a == b
    assert _fitness_records(multi, 3) == _fitness_records(single, 3)
    # Iteration 0: robot_1's claims (1.0) are pending at robots 0 and 2, one is queued
    # for the re-test; iteration 1: re-tested.
    confirm = {(k, it): rec for k, it, _s, _e, rec, _p in a}
    for k in (0, 2):
        assert any(p // 2 == 1 for p, _born in confirm[k, 0]['pending']), confirm
        assert confirm[k, 1]['retested'] == confirm[k, 0]['queued'], confirm
        assert confirm[k, 0]['queued'][0][0] // 2 == 1, confirm
    for k, _it, _s, _e, _rec, parts in a:
        for (particle, _born), by in parts:
            owner = particle // 2
            assert owner == k or set(by) - {f'robot_{owner}'}, (k, particle, by)


def test_aggregation_over_ros_equals_in_process(tmp_path, ros_env):
    """The learners take /robot_<k>/range_bearing in step with their readings."""
    multi, single = tmp_path / 'multi', tmp_path / 'single'
    # Robots re-placed every 20 steps (0.5 s random speeds + 2 s evaluation), as Pugh 2006.
    agg = ['--set', 'controller.kind=aggregation', '--set', 'learning.task=aggregation',
           '--set', 'arena.scatter_s=2.56']
    proc = _launch(multi, ros_env, '--set', 'bridge.step_timeout=10.0', *agg)
    log = _finish(proc)
    assert proc.returncode == 0, log
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(single),
                          '--in-process', *agg], env=_env(ros_env), capture_output=True,
                         text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    a, b = _fitness_records(multi, 3), _fitness_records(single, 3)
    assert len(a) == len(b) == 3 * 3
    assert a == b
    # Aggregation fitness: robots in range / total, so multiples of 1/3 here.
    assert all(abs(f * 3 - round(f * 3)) < 1e-9 for _, _, fs in a for f in fs)
    assert json.loads((multi / 'summary.json').read_text())['dimension'] == 2 * (9 + 5)


def test_a_killed_learner_does_not_stop_the_run(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=4')
    pids = _learner_pids(out)
    _wait_for(lambda: len(_records(out, 1)) >= 1, 120, 'robot_1 to finish an iteration')
    os.kill(pids[1], signal.SIGKILL)
    log = _finish(proc)
    # The others finished the run; the exit code says that a robot failed.
    assert proc.returncode == 1, log
    assert 'robots failed: robot_1' in log
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['robots_failed'] == ['robot_1']
    for k in (0, 2):
        its = [r['iteration'] for r in _records(out, k) if r['type'] == 'iteration']
        assert its == [0, 1, 2, 3]
    assert summary['final_evaluation']['runs'] >= 2


def _operator_key(out: Path, timeout: float = 120.0) -> bytes:
    """The run's operator key (keys/operator.keys, written by the launcher before it
    starts any process)."""
    from swarm_pso_node import control, keyring
    path = keyring.path_for(out, 'operator')
    _wait_for(path.is_file, timeout, f'the launcher to write {path}')
    return control.load_operator_key(path)


class _Pause:
    """/bridge/pause from the test's own (private) rclpy context, signed with the run's
    operator key; the service is found once, up front, so that pausing later takes one
    call, not a discovery."""

    def __init__(self, context, out: Path, timeout: float = 120.0) -> None:
        import rclpy.executors
        from rclpy.node import Node
        from swarm_pso_node.ros.control_client import ControlClients
        self.node = Node(f'test_pause_{os.getpid()}', context=context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.control = ControlClients(self.node, _operator_key(out, timeout))
        self.client = self.control.pause
        assert self.client.wait_for_service(timeout_sec=timeout), '/bridge/pause not served'

    def __call__(self, paused: bool, timeout: float = 60.0, resend_s: float = 10.0) -> None:
        # Sent again (newly signed) every resend_s: a request that went only to a server
        # the graph still lists but that is gone (a SIGKILLed bridge, until its lease
        # ends) is never answered; pausing or resuming twice is harmless.
        deadline = time.monotonic() + timeout
        future = None
        while time.monotonic() < deadline and not (future is not None and future.done()):
            future = self.client.call_async(self.control.pause_request(paused))
            again = min(deadline, time.monotonic() + resend_s)
            while not future.done() and time.monotonic() < again:
                self.executor.spin_once(timeout_sec=0.1)
        assert future.done() and future.result().success, f'/bridge/pause {paused}: no answer'

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def test_a_restarted_learner_resumes_without_going_back(tmp_path, ros_env, ros_process,
                                                        rclpy_context):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=40', '--set', 'learning.eval_s=5.0')
    pids = _learner_pids(out)
    # The swarm is held while robot_2 is down and starts again: otherwise, on a loaded
    # machine, the others could finish the run (and the launcher stop the bridge) before
    # the restarted learner is up, and it would never record an iteration.
    pause = _Pause(rclpy_context, out)
    _wait_for(lambda: len(_records(out, 2)) >= 1, 120, 'robot_2 to finish an iteration')
    pause(True)
    os.kill(pids[2], signal.SIGKILL)
    _wait_for(lambda: _gone(pids[2]), 60, 'the killed robot_2 to be gone')
    before = [r['iteration'] for r in _records(out, 2) if r['type'] == 'iteration']
    learner = ROOT / 'ros2_ws' / 'install' / 'swarm_pso_node' / 'lib' / 'swarm_pso_node' / 'learner'
    again = ros_process([str(learner), '--ros-args', '-r', '__ns:=/robot_2',
                         '--params-file', str(out / 'params' / 'learner.yaml'),
                         '-p', f"keys_file:={out / 'keys' / 'robot_2.keys'}",   # its own
                         '-p', 'resume:=true'], name='robot_2_again')
    again.wait_for_output(r'resumed from', timeout=120)
    pause(False)
    pause.close()
    _wait_for(lambda: any(r.get('epoch') == 1 for r in _records(out, 2)), 180,
              'the resumed robot_2 to finish an iteration')
    log = _finish(proc)
    # The launcher's own robot_2 was killed. The others do not wait for the restarted
    # one while it is behind, so it may still be learning when they are done: exit 1.
    assert proc.returncode in (0, 1), log
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['robots_failed'] in ([], ['robot_2'])
    assert [r['robot'] for r in summary['restarts']] == ['robot_2']
    recs = [r for r in _records(out, 2) if r['type'] == 'iteration']
    its = [r['iteration'] for r in recs]
    assert its[:len(before)] == before
    # Killed between its checkpoint and the record (the checkpoint holds the record: the
    # learner writes it first), robot_2 writes that one record on resume, of epoch 0.
    old = [r['iteration'] for r in recs if r['epoch'] == 0]
    assert old in (before, before + [before[-1] + 1]), (before, old)
    resumed = recs[len(old):]
    assert resumed and all(r['epoch'] == 1 for r in resumed), recs
    assert resumed[0]['iteration'] == old[-1] + 1          # never goes backwards
    assert its == sorted(its) and len(set(its)) == len(its)
    mark = [r for r in _records(out, 2) if r['type'] == 'resume']
    assert [r['iteration'] for r in mark] == [resumed[0]['iteration']]


def test_in_process_run_resumes_in_place(tmp_path):
    out = tmp_path / 'run'
    first = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(out),
                            '--in-process'], capture_output=True, text=True, timeout=240)
    assert first.returncode == 0, first.stdout + first.stderr
    again = subprocess.run(['bash', str(RUN), '--resume', str(out), '--in-process',
                            '--set', 'learning.iterations=3'], capture_output=True, text=True,
                           timeout=240)
    assert again.returncode == 0, again.stdout + again.stderr
    for k in range(3):
        its = [(r['iteration'], r['epoch']) for r in _records(out, k) if r['type'] == 'iteration']
        assert its == [(0, 0), (1, 0), (2, 1)]
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['iterations_completed'] == 3
    assert summary['final_evaluation']['runs'] == 3      # the last final test only
