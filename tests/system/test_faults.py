"""Fault suite (CI-sized): what an operator sees when something breaks mid-run.

Each test injects one fault into a real multi-process run of configs/smoke.yaml and
checks the launcher's exit code and words, summary.json and the records. The longer
scenarios with timings (flood, freeze) are in ``scripts/chaos.sh``; the ones here wait
for progress (records on disk) rather than for time, with generous deadlines.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from test_run_swarm import (_finish, _launch, _learner_pids, _records,  # noqa: F401
                            _kill_launchers, _wait_for, RUN, SMOKE, _env)


def _iterations(out: Path, k: int) -> list[int]:
    return [r['iteration'] for r in _records(out, k) if r['type'] == 'iteration']


def _pids(out: Path) -> list[int]:
    _learner_pids(out)
    return [int(p) for p in (out / 'pids').read_text().split()]


def test_bridge_killed_launcher_exits_incomplete_with_resume_hint(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=60')
    pids = _pids(out)
    _wait_for(lambda: len(_iterations(out, 0)) >= 2, 180, 'robot_0 to finish 2 iterations')
    os.kill(pids[1], signal.SIGKILL)          # launcher, bridge, learners...
    log = _finish(proc, timeout=120)
    assert proc.returncode == 3, log
    assert f'--resume {out}' in log, log
    assert 'bridge exited' in log, log
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['complete'] is False and 'bridge' in summary['incomplete_reason']
    assert 'Traceback' not in log
    # The learners were stopped, not left behind.
    for pid in pids[2:]:
        assert not os.path.exists(f'/proc/{pid}') or \
            Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] == 'Z'
    # Resume in place: the records go on without a gap or a repeat.
    again = subprocess.run(['bash', str(RUN), '--resume', str(out), '--domain-id',
                            ros_env['ROS_DOMAIN_ID'], '--set', 'learning.iterations=' +
                            str(max(_iterations(out, 0)) + 3)],
                           env=_env(ros_env), capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout + again.stderr
    for k in range(3):
        its = _iterations(out, k)
        assert its == list(range(len(its))), its
        # The pre-crash log is kept; the resumed run appends to it.
        text = (out / 'logs' / f'robot_{k}.log').read_text()
        assert text.count('command: ') == 2 and '----- run_swarm.sh --resume' in text
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['complete'] is True
    # A deliberate --resume is not a fault: listed as resumed, not as restarts.
    assert {r['robot'] for r in summary['resumed']} == {'robot_0', 'robot_1', 'robot_2'}
    assert summary['restarts'] == []
    assert 'resumed with --resume' in again.stdout and 'restarts:' not in again.stdout
    # Only the new iterations are printed.
    first = [ln for ln in again.stdout.splitlines() if ln.startswith('iter ')]
    assert first and int(first[0].split()[1].split('/')[0]) > 1, again.stdout


def test_restarted_learner_records_no_iteration_twice(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=40', '--set', 'learning.eval_s=5.0')
    pids = _pids(out)
    _wait_for(lambda: len(_iterations(out, 1)) >= 1, 180, 'robot_1 to finish an iteration')
    cmd = [a.decode() for a in Path(f'/proc/{pids[3]}/cmdline').read_bytes().split(b'\0') if a]
    os.kill(pids[3], signal.SIGKILL)
    before = _iterations(out, 1)
    # The same command line as the launcher's: resume auto picks up the checkpoint.
    again = subprocess.Popen(cmd, env=_env(ros_env), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        _wait_for(lambda: len(_iterations(out, 1)) > len(before), 180,
                  'the restarted robot_1 to finish an iteration')
        log = _finish(proc)
        again.wait(timeout=120)
    finally:
        if again.poll() is None:
            os.killpg(again.pid, signal.SIGKILL)
            again.wait()
    its = _iterations(out, 1)
    assert len(its) == len(set(its)) and its == sorted(its), its
    assert its[:len(before)] == before
    summary = json.loads((out / 'summary.json').read_text())
    assert [r['robot'] for r in summary['restarts']] == ['robot_1']
    resumed = [r for r in _records(out, 1) if r['type'] == 'iteration' and r['epoch'] == 1]
    assert resumed and summary['restarts'][0]['iteration'] == resumed[0]['iteration']
    assert 'restarts: robot_1' in log
    # The launcher's own robot_1 was killed, but its restarted copy finished the job.
    assert summary['robots_failed'] == [] or summary['robots_failed'] == ['robot_1']


def test_corrupt_checkpoint_on_resume_is_a_failure(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=2')
    log = _finish(proc)
    assert proc.returncode == 0, log
    (out / 'checkpoints' / 'robot_1.json').write_text('{"format": 1, "agent": ')
    res = subprocess.run(['bash', str(RUN), '--resume', str(out), '--domain-id',
                          ros_env['ROS_DOMAIN_ID'], '--set', 'learning.iterations=3'],
                         env=_env(ros_env), capture_output=True, text=True, timeout=300)
    text = res.stdout + res.stderr
    assert res.returncode == 1, text
    assert 'robot_1 exited with code 2' in text and 'corrupt checkpoint' in text, text
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['robots_failed'] == ['robot_1']
    for k in (0, 2):
        assert _iterations(out, k) == [0, 1, 2]
    assert 'Traceback' not in text


def test_fresh_run_into_a_run_folder_is_refused(tmp_path, ros_env):
    out = tmp_path / 'run'
    (out / 'checkpoints').mkdir(parents=True)
    (out / 'checkpoints' / 'robot_0.json').write_text('{}')
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(out),
                          '--in-process'], env=_env(ros_env), capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2 and '--resume' in res.stderr, res.stderr


def test_unwritable_records_one_line_and_nonzero(tmp_path, ros_env):
    out = tmp_path / 'run'
    out.mkdir()
    (out / 'robot_0.jsonl').symlink_to('/dev/full')       # every write: ENOSPC
    proc = _launch(out, ros_env, '--set', 'learning.iterations=2')
    log = _finish(proc)
    assert proc.returncode == 1, log
    robot0 = (out / 'logs' / 'robot_0.log').read_text()
    assert 'Traceback' not in robot0 and 'Traceback' not in log
    assert f'cannot write {out}/robot_0.jsonl: No space left on device' in robot0, robot0
    assert 'robot_0 exited with code 4' in log
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['robots_failed'] == ['robot_0']
    for k in (1, 2):
        assert _iterations(out, k) == [0, 1]


@pytest.mark.parametrize('what', ['summary.json', 'fitness.png'])
def test_collect_on_a_full_disk_names_the_path(tmp_path, ros_env, what):
    out = tmp_path / 'run'
    res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(out),
                          '--in-process'], env=_env(ros_env), capture_output=True, text=True,
                         timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    # Fill the "disk" for that one file: the temporary file of the atomic write is made
    # in the run folder, so a directory that refuses new files is the full disk here.
    code = (
        'import errno, sys, tempfile\n'
        'from swarm_bringup import run\n'
        'real = tempfile.mkstemp\n'
        'def full(*a, **k):\n'
        f'    if k.get("prefix", "").startswith(".{what}"):\n'
        '        raise OSError(errno.ENOSPC, "No space left on device")\n'
        '    return real(*a, **k)\n'
        'tempfile.mkstemp = full\n'
        f'sys.exit(run.main(["collect", "{out}"]))\n')
    before = (out / 'robot_0.jsonl').read_bytes()
    res = subprocess.run([sys.executable, '-c', code], env=_env(ros_env),
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 4, res.stdout + res.stderr
    assert res.stderr.strip() == f'run_swarm: cannot write {out}/{what}: No space left on device'
    assert (out / 'robot_0.jsonl').read_bytes() == before


@pytest.mark.parametrize('engine', ['ros', 'batch'])
def test_an_unwritable_run_folder_is_one_line_and_exit_4(tmp_path, ros_env, engine):
    import helpers
    with helpers.ReadOnlyDir(tmp_path / 'ro') as out:
        res = subprocess.run(['bash', str(RUN), '--config', str(SMOKE), '--out', str(out),
                              '--engine', engine], env=_env(ros_env), capture_output=True,
                             text=True, timeout=120)
        assert res.returncode == 4, res.stdout + res.stderr
        errors = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert len(errors) == 1 and f'cannot write {out}/' in errors[0], res.stderr
        assert 'Traceback' not in res.stdout + res.stderr
        assert list(out.iterdir()) == []                  # nothing half-written left


# An outside process on the swarm's domain, without keys: personal bests under robot_1's
# name claiming 0.99 for the poison controller (all weights 0), wheel commands for
# robot_0 (full of +1e308, or plausible with a made-up tag), 20 times a second, and an
# unsigned /bridge/pause (true) and /bridge/reset twice a second.
FORGER = '''
import sys, time, rclpy
from geometry_msgs.msg import TwistStamped
from swarm_msgs.msg import Candidate, PersonalBests
from swarm_msgs.srv import Pause, Reset
from swarm_pso_node.ros.qos import COMMAND_QOS, PBEST_QOS
rclpy.init()
node = rclpy.create_node("forger")
pbest = node.create_publisher(PersonalBests, "/swarm/pbest", PBEST_QOS)
cmd = node.create_publisher(TwistStamped, "/robot_0/cmd_vel", COMMAND_QOS)
pause = node.create_client(Pause, "/bridge/pause")
reset = node.create_client(Reset, "/bridge/reset")
# The swarm waits paused until every learner and the bridge have matched the forger's
# publishers (each paused learner has two /swarm/pbest readers: its hot one and the
# catch-up one it holds until its first wait is over); then the forger says "ready" and
# the test resumes it with the operator key (no race between its start and a short run).
deadline = time.monotonic() + 120
while time.monotonic() < deadline and (pbest.get_subscription_count() < 6
                                       or cmd.get_subscription_count() < 1
                                       or not pause.service_is_ready()):
    rclpy.spin_once(node, timeout_sec=0.05)
print("ready", flush=True)
end = time.monotonic() + 300
it = 0
while time.monotonic() < end:
    if it % 10 == 0:
        pause.call_async(Pause.Request(data=True))
        reset.call_async(Reset.Request())
    rclpy.spin_once(node, timeout_sec=0)
    m = PersonalBests(robot="robot_1", robot_index=1, iteration=it % 3, round=0)
    m.candidates = [Candidate(particle=2, born=0, is_pbest=True, position=[0.0] * 24,
                              count=5, mean=0.99, m2=0.0)]
    pbest.publish(m)
    for linear, frame in ((1e308, "robot_0/base_link"), (0.05, "robot_0/base_link#" + "ab" * 16)):
        c = TwistStamped()
        c.header.frame_id = frame
        c.twist.linear.x = linear
        cmd.publish(c)
    it += 1
    time.sleep(0.05)
'''


def test_outside_forgeries_are_dropped_and_counted(tmp_path, ros_env):
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'learning.iterations=6',
                   '--set', 'bridge.start_paused=true')       # the forger resumes it
    forger = subprocess.Popen([sys.executable, '-c', FORGER], env=_env(ros_env),
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              start_new_session=True)
    try:
        assert forger.stdout.readline().strip() == 'ready'
        resume = subprocess.run([str(RUN.parent / 'ros2'), 'bridge', 'resume', '--keys',
                                 str(out / 'keys' / 'operator.keys'), '--timeout', '120'],
                                env=_env(ros_env), capture_output=True, text=True, timeout=300)
        assert resume.returncode == 0, resume.stdout + resume.stderr
        log = _finish(proc)
    finally:
        os.killpg(forger.pid, signal.SIGKILL)
        forger.wait()
    assert proc.returncode == 0, log
    summary = json.loads((out / 'summary.json').read_text())
    for k in (0, 2):                       # robot_1's neighbours heard the forgeries
        rej = summary['rejections'][f'robot_{k}']
        assert rej['pbest_unauthenticated'] > 0 and rej['messages_rejected'] > 0, rej
    assert summary['bridge']['invalid_commands'] > 0, summary['bridge']
    assert summary['bridge']['unauthenticated_commands'] > 0, summary['bridge']
    # The outsider's pause and reset calls froze nothing (the run ended) and were counted.
    assert summary['bridge']['control_refused'] > 0, summary['bridge']
    assert 'bridge control_refused' in log, log
    assert any(v != 0.0 for v in summary['best_position'])     # not the poison
    assert 'rejected inputs:' in log and 'pbest_unauthenticated' in log, log


def test_a_lying_robot_does_not_capture_the_swarm(tmp_path, ros_env):
    """faults.liars through the ROS parameters: robot_1 claims 1.0 for the poison
    controller; the others' re-tests do not confirm it, so it is not final-tested."""
    out = tmp_path / 'run'
    proc = _launch(out, ros_env, '--set', 'faults.liars=[1]', '--set', 'faults.lie=poison')
    log = _finish(proc)
    assert proc.returncode == 0, log
    summary = json.loads((out / 'summary.json').read_text())
    # The lie topped the claims, but an unconfirmed claim is not counted as the in-run best.
    assert summary['in_run_best']['claimed']['estimate'] == 1.0
    assert summary['in_run_best']['estimate'] < 1.0
    assert summary['in_run_best']['counted'] in ('own', 'confirmed')
    assert summary['selected']['by'] == 'retest'
    assert any(v != 0.0 for v in summary['best_position'])     # not the poison
    final = _records(out, 0)[-1]
    chosen = final['pool'][final['pool_index']]
    assert chosen['robot'] != 'robot_1'
    assert all(r['robot'] not in r['retest_by'] for r in final['pool'])   # never by itself


def _chaos(ros_env: dict, tmp_path: Path, *args: str, timeout: float = 900) -> list[dict]:
    """scripts/chaos.sh SCENARIO --json: one result per scenario, as it judged it."""
    res = subprocess.run(['bash', str(RUN.parent / 'chaos.sh'), *args, '--json',
                          '--out', str(tmp_path / 'chaos')], env=_env(ros_env),
                         capture_output=True, text=True, timeout=timeout)
    rows = [json.loads(ln) for ln in res.stdout.splitlines() if ln.startswith('{')]
    assert rows, res.stdout + res.stderr
    return rows


def _netns_blocker() -> str | None:
    """Why network namespaces cannot be made here (None: they can)."""
    if os.geteuid() != 0:
        return f'network namespaces need root (uid {os.geteuid()})'
    name = f'swc_probe{os.getpid()}'
    res = subprocess.run(['ip', 'netns', 'add', name], capture_output=True, text=True)
    if res.returncode != 0:
        return f'`ip netns add` failed: {res.stderr.strip()}'
    subprocess.run(['ip', 'netns', 'del', name], capture_output=True)
    return None


def test_multi_host_run_over_network_namespaces_with_a_partition(tmp_path, ros_env):
    """Multi-host: the bridge and each learner in their own network namespace (multicast
    discovery over a Linux bridge); robot_1's link down for 10 s: the run still ends with
    every record, once, and robot_1 records again after its link is back."""
    blocker = _netns_blocker()
    if blocker:
        pytest.skip(blocker)
    [row] = _chaos(ros_env, tmp_path, 'netns_partition', '--ns-iterations', '6')
    assert row['ok'], row
    assert row['records_lost'] == 0 and row['records_duplicated'] == 0, row
    assert isinstance(row['time_to_recover_s'], float), row
    # Nothing of it is left behind (its namespaces are named after the chaos suite's pid).
    left = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    pid = re.compile(r'swc(\d+)_')
    assert not [ln for ln in left.splitlines()
                if pid.match(ln) and not Path(f'/proc/{pid.match(ln).group(1)}').exists()], left


# The attacks of issue 21 as chaos scenarios (swarm_bringup/chaos.py, docs/security.md
# threat model), each judged by the suite itself; short runs.
ATTACK_ITERATIONS = ('--iterations', '6')


@pytest.mark.parametrize('scenario', ['fake_reading', 'outsider_service_call', 'garbage_poses',
                                      'replay_after_resume', 'insider_one_robot',
                                      'revival_old_command', 'flood_2000'])
def test_attack_scenario(tmp_path, ros_env, scenario):
    """Each attack's expected outcome (judged by the scenario: its docstring in chaos.py)."""
    [row] = _chaos(ros_env, tmp_path, scenario, *ATTACK_ITERATIONS)
    assert row['ok'], row
    if row['records_lost'] != '-':       # revival_old_command: its victim stops recording
        assert row['records_lost'] == 0 and row['records_duplicated'] == 0, row
