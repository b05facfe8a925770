"""A learner killed mid-run and restarted with its own command line finishes its run.

robot_1 of a 3-robot smoke run is SIGKILLed, the others run on without it for a few
iterations, then it is restarted with the command line the process description
(swarm_bringup.bringup) gives it and resumes from its checkpoint, behind the others. The
sim bridge keeps stepping until it is done too, so it records every iteration once, the
run exits 0 and nobody is in ``robots_failed``. The swarm is held with /bridge/pause
around the kill and the restart, so what happens does not depend on how fast the restart
is on a loaded machine (without it, the others could finish before the restarted learner
is up). Lag and extra wall time are measured by ``swarm_bringup.bench_restart``, not here.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest

from test_run_swarm import (ROOT, _Pause, _finish, _gone, _kill_launchers,  # noqa: F401
                            _launch, _learner_pids, _records, _wait_for, _env)

from swarm_bringup import bringup

ITERATIONS = 14
AHEAD = 3                 # iterations the others run while robot_1 is down
# Held paused from the start until the test's service client is up (a quiet machine runs
# the whole smoke run in 2 s, before a client finds the service), with longer
# evaluations, so that the test's polls pause the swarm well before its end.
SETS = ('--set', f'learning.iterations={ITERATIONS}', '--set', 'learning.eval_s=5.0',
        '--set', 'bridge.start_paused=true')
# Wall-clock fields; everything else of a record is the same in two lockstep runs.
WALL = ('wall_time',)


def _iterations(out: Path, k: int) -> list[int]:
    return [r['iteration'] for r in _records(out, k) if r['type'] == 'iteration']


def _comparable(rec: dict) -> dict:
    return {k: v for k, v in rec.items() if k not in WALL}


def _command(out: Path, robot: str) -> list[str]:
    """The learner's command line as the launcher makes it from the process description."""
    [proc] = [p for p in bringup.sim_swarm(str(out), 3) if p.name == robot]
    exe = ROOT / 'ros2_ws' / 'install' / proc.package / 'lib' / proc.package / proc.executable
    return [str(exe), '--ros-args', *proc.ros_arguments()]


class _Status:
    """The bridge's latest /bridge/status, from the test's own rclpy context."""

    def __init__(self, context) -> None:
        import rclpy.executors
        from rclpy.node import Node
        from swarm_msgs.msg import BridgeStatus
        from swarm_pso_node.ros.qos import STATUS_QOS
        self.node = Node(f'test_status_{os.getpid()}', context=context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.latest = None
        self.node.create_subscription(BridgeStatus, '/bridge/status',
                                      lambda m: setattr(self, 'latest', m), STATUS_QOS)

    def live(self) -> list[str]:
        self.executor.spin_once(timeout_sec=0.05)
        return list(self.latest.live_robots) if self.latest is not None else []

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


# Its waits add up to more than pytest.ini's 300 s under heavy load (a reference run, then
# the faulted one with waits of 180 + 300 + 600 s): the timeout covers them.
@pytest.mark.timeout(1500)
def test_a_restarted_learner_finishes_its_run(tmp_path, ros_env, rclpy_context):
    # The reference: the same run without the fault.
    ref = tmp_path / 'ref'
    ref_proc = _launch(ref, ros_env, *SETS)
    pause = _Pause(rclpy_context, ref)
    pause(False)
    pause.close()
    log = _finish(ref_proc, timeout=600)
    ref_records = {k: _records(ref, k) for k in range(3)}
    assert all(_iterations(ref, k) == list(range(ITERATIONS)) for k in range(3)), log

    out = tmp_path / 'run'
    proc = _launch(out, ros_env, *SETS)
    pids = _learner_pids(out)
    pause = _Pause(rclpy_context, out)
    status = _Status(rclpy_context)
    again = None
    again_log = tmp_path / 'robot_1.restarted.log'
    try:
        pause(False)
        _wait_for(lambda: len(_iterations(out, 1)) >= 3, 180, 'robot_1 to record 3 iterations')
        pause(True)
        cmd = _command(out, 'robot_1')
        # The launcher ran exactly this (its learners come from the same description);
        # the kernel shows the script's interpreter first.
        own = [a.decode() for a in Path(f'/proc/{pids[1]}/cmdline').read_bytes().split(b'\0')
               if a]
        assert own[-len(cmd):] == cmd, (own, cmd)
        os.kill(pids[1], signal.SIGKILL)
        _wait_for(lambda: _gone(pids[1]), 60, 'the killed robot_1 to be gone')
        before = {k: _records(out, k) for k in range(3)}
        killed_at = len(_iterations(out, 1))
        # The others run on without robot_1 (their barriers time out on it).
        pause(False)
        _wait_for(lambda: len(_iterations(out, 0)) >= killed_at + AHEAD, 300,
                  f'robot_0 to get {AHEAD} iterations ahead')
        pause(True)
        with again_log.open('w') as f:
            again = subprocess.Popen(cmd, env=_env(ros_env), stdout=f, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        # While paused the bridge re-sends the current readings to robots that are not
        # live: the restarted learner answers and is waited for again before the others
        # go on (else they could finish before it is discovered, on a loaded machine).
        _wait_for(lambda: again.poll() is not None or 'robot_1' in status.live(), 120,
                  'the restarted robot_1 to be live on /bridge/status')
        assert again.poll() is None, again_log.read_text()
        pause(False)
        pause.close()
        status.close()
        log = _finish(proc, timeout=600)
        again.wait(timeout=120)
    finally:
        if again is not None and again.poll() is None:
            os.killpg(again.pid, signal.SIGKILL)
            again.wait()
    # The restarted learner was behind when the others were done, and finished anyway.
    assert again.returncode == 0, again_log.read_text()
    assert proc.returncode == 0, log
    assert _iterations(out, 1) == list(range(ITERATIONS)), _iterations(out, 1)
    recs = _records(out, 1)
    assert recs[-1]['type'] == 'final'
    assert [r['iteration'] for r in recs if r['type'] == 'resume'] == [killed_at]
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['robots_failed'] == [], summary['robots_failed']
    assert [r['robot'] for r in summary['restarts']] == ['robot_1']
    ref_summary = json.loads((ref / 'summary.json').read_text())
    # Every final-test run was done (should the robots disagree on the choice, the other
    # choices' runs are reported apart: summary final_evaluation.choices).
    fe = summary['final_evaluation']
    done = fe['runs'] + sum(c['runs'] for c in fe.get('choices', [])[1:])
    assert done == ref_summary['final_evaluation']['runs'], fe
    bridge = [ln for ln in (out / 'logs' / 'bridge.log').read_text().splitlines()
              if ln.startswith('{"event": "bridge_summary"')]
    assert json.loads(bridge[-1])['end'] == 'learners_done', bridge
    # Up to the kill, the records are those of the run without it (lockstep).
    for k in range(3):
        assert before[k], k
        assert [_comparable(r) for r in before[k]] == \
            [_comparable(r) for r in ref_records[k][:len(before[k])]], k
    # robot_1 was behind: the others had their final test before its last iteration.
    last = [r for r in recs if r['type'] == 'iteration'][-1]
    assert all(_records(out, k)[-1]['sim_time'] < last['sim_time'] for k in (0, 2))
