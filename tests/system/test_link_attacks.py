"""Issue 21's flood of invalid commands against a lockstep smoke run (configs/smoke.yaml).

Which record files of a smoke run are deterministic was found by running it twice:
``best_controller.yaml``, ``fitness.png`` and ``diversity.png`` are byte-identical,
``robot_<k>.jsonl`` differ only in each record's ``wall_time``, and ``summary.json`` only
in its wall-clock fields (``wall_time_s``, ``real_time_factor``, ``bridge.rtf``,
``bridge.steps``: start-up length). A flood of 2,000 forged commands per second on the
robots' cmd_vel must leave all of that identical (and be counted by the bridge); one of
forged readings on their proximity too, but for the counts of what was dropped (the
records' and summary's ``rejections``, which must show it).
"""
from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from test_run_swarm import _Pause, _env, _finish, _kill_launchers, _launch  # noqa: F401

IDENTICAL = ('best_controller.yaml', 'fitness.png', 'diversity.png')
WALL = {'wall_time_s', 'real_time_factor'}
# What depends on wall-clock timing, not on the run: also the count of an honest learner's
# late second answers to a re-sent reading (replayed_commands; more under a flood's load).
BRIDGE_WALL = {'rtf', 'steps', 'wall_time', 'ms_per_step', 'cpu_ms_per_step', 'arena_ms',
               'publish_ms', 'wait_ms', 'physics_ms', 'rays_ms', 'startup_s',
               'unauthenticated_commands', 'replayed_commands'}


def _without_wall_time(path: Path, drop: tuple[str, ...] = ()) -> list[dict]:
    out = []
    for line in path.read_text().splitlines():
        record = json.loads(line)
        for key in ('wall_time',) + drop:
            record.pop(key, None)
        out.append(record)
    return out


def _comparable_summary(path: Path, drop: tuple[str, ...] = ()) -> dict:
    summary = {k: v for k, v in json.loads(path.read_text()).items()
               if k not in WALL and k not in drop}
    summary['bridge'] = {k: v for k, v in summary.get('bridge', {}).items()
                         if k not in BRIDGE_WALL}
    return summary


def _held_run(out: Path, ros_env: dict, context, ready=lambda: True) -> str:
    """A smoke run started paused and resumed (by the operator) once ``ready()``: both the
    plain and the flooded run go this way, so that on a loaded machine a short run cannot
    end before a late flood has reached it."""
    proc = _launch(out, ros_env, '--set', 'bridge.start_paused=true')
    _resume(context, out, ready)
    return _finish(proc, timeout=600)


@pytest.mark.parametrize('topic', ['cmd_vel', 'proximity'])
def test_a_flood_of_invalid_commands_or_readings_changes_no_record(tmp_path, ros_env, topic,
                                                                   rclpy_context):
    plain, flooded = tmp_path / 'plain', tmp_path / 'flooded'
    drop = ('rejections',) if topic == 'proximity' else ()
    out = _held_run(plain, ros_env, rclpy_context)
    assert 'results in' in out, out
    flood = subprocess.Popen(
        [sys.executable, '-m', 'swarm_bringup.flood', '--topic', topic, '--rate', '2000',
         '--duration', '600', '--senders', 'robot_0,robot_1,robot_2', '--dim', '9',
         '--wait-subscribers', '120'],
        env=_env(ros_env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    flood_lines = _Lines(flood)

    def flooding() -> None:
        assert flood_lines.wait('"flood_start"', 180), flood_lines.lines
        time.sleep(5.0)            # held under the flood for a while before it runs
    try:
        out = _held_run(flooded, ros_env, rclpy_context, flooding)
    finally:
        flood.terminate()
        flood.wait(timeout=30)
    flood_out = flood_lines.text()
    assert 'results in' in out, out
    assert '"flood_start"' in flood_out, flood_out
    for name in IDENTICAL:
        assert (plain / name).read_bytes() == (flooded / name).read_bytes(), name
    for k in range(3):
        assert (_without_wall_time(plain / f'robot_{k}.jsonl', drop)
                == _without_wall_time(flooded / f'robot_{k}.jsonl', drop)), f'robot_{k}.jsonl'
    assert _comparable_summary(plain / 'summary.json', drop) == \
        _comparable_summary(flooded / 'summary.json', drop)
    summary = json.loads((flooded / 'summary.json').read_text())
    bridge = summary['bridge']
    assert bridge['timeouts'] == 0, bridge
    # Held paused 5 s under the flood, then a few seconds of running: thousands of forged
    # messages reach the swarm (fewer under load).
    if topic == 'cmd_vel':
        assert bridge['unauthenticated_commands'] > 100, bridge
    else:
        dropped = sum(r['readings_unauthenticated'] for r in summary['rejections'].values())
        assert dropped > 100, summary['rejections']


class _Lines:
    """A tool's output lines, read by a thread, so that a test can wait for one."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc, self.lines, self.seen = proc, [], threading.Condition()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self.seen:
                self.lines.append(line)
                self.seen.notify_all()

    def wait(self, text: str, timeout: float) -> bool:
        with self.seen:
            return self.seen.wait_for(lambda: any(text in ln for ln in self.lines), timeout)

    def text(self) -> str:
        self.thread.join(timeout=30)
        return ''.join(self.lines)


def test_commands_captured_before_a_resume_do_not_verify_after_it(tmp_path, ros_env,
                                                                  rclpy_context):
    """Issue 21: after --resume the bridge started at stamp 0 again with the same keys, and
    commands captured in the first session verified again (a replay won ~80 of 307
    steps). Now the resumed bridge has a new session: every replayed command is refused
    (unauthenticated), no step times out, and the resumed run completes. Both sessions
    are held paused until the capture (the replay) is under way: on a loaded machine a
    short run could otherwise end before the tool reached it."""
    import os
    import signal

    from test_faults import _iterations, _pids
    from test_run_swarm import RUN, _STARTED, _wait_for
    out, capture = tmp_path / 'run', tmp_path / 'robot_1.cmd'
    flood = [sys.executable, '-m', 'swarm_bringup.flood', '--senders', 'robot_1',
             '--duration', '600', '--wait-subscribers', '180']
    proc = _launch(out, ros_env, '--set', 'learning.iterations=60',
                   '--set', 'bridge.start_paused=true')
    pids = _pids(out)
    rec = subprocess.Popen(flood + ['--capture', str(capture)], env=_env(ros_env),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rec_out = _Lines(rec)
    try:
        assert rec_out.wait('"capture_start"', 240), rec_out.lines
        _resume(rclpy_context, out)
        # About 40 of robot_1's commands an iteration: 5 give well over 100 to replay.
        _wait_for(lambda: len(_iterations(out, 0)) >= 5, 300, 'robot_0 to finish 5 iterations')
        os.kill(pids[1], signal.SIGKILL)                     # the bridge
        log = _finish(proc, timeout=120)
        assert proc.returncode == 3 and f'--resume {out}' in log, log
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=30)
    assert '"publishers": 1' in rec_out.text(), rec_out.text()
    captured = capture.read_text().split()
    assert len(captured) > 100, len(captured)
    replay = subprocess.Popen(flood + ['--replay', str(capture), '--rate', '500'],
                              env=_env(ros_env), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    replay_out = _Lines(replay)
    try:
        again = subprocess.Popen(
            ['bash', str(RUN), '--resume', str(out), '--domain-id', ros_env['ROS_DOMAIN_ID'],
             '--set', f'learning.iterations={max(_iterations(out, 0)) + 2}',
             '--set', 'bridge.start_paused=true'],
            env=_env(ros_env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True)
        _STARTED.append(again)
        assert replay_out.wait('"flood_start"', 240), replay_out.lines
        time.sleep(5.0)                    # the resumed bridge held under the replay
        _resume(rclpy_context, out)
        again_log = _finish(again, timeout=600)
    finally:
        replay.terminate()
        replay.wait(timeout=30)
    assert again.returncode == 0, again_log
    bridge = json.loads((out / 'summary.json').read_text())['bridge']
    assert bridge['unauthenticated_commands'] > 100 and bridge['timeouts'] == 0, bridge


def _resume(context, out: Path, ready=lambda: None) -> None:
    """The operator resumes the paused run in ``out`` once ``ready()`` has returned (the
    service is found first, so the resume itself takes one call)."""
    pause = _Pause(context, out)
    try:
        ready()
        pause(False, timeout=120)
    finally:
        pause.close()
