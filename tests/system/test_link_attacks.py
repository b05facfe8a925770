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
    pause = _Pause(context, out)
    try:
        ready()
        pause(False)
    finally:
        pause.close()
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
    lines: list[str] = []
    started = threading.Event()

    def read() -> None:
        for line in flood.stdout:
            lines.append(line)
            if '"flood_start"' in line:
                started.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()

    def flooding() -> None:
        assert started.wait(180), ''.join(lines)
        time.sleep(5.0)            # held under the flood for a while before it runs
    try:
        out = _held_run(flooded, ros_env, rclpy_context, flooding)
    finally:
        flood.terminate()
        flood.wait(timeout=30)
        reader.join(timeout=30)
    flood_out = ''.join(lines)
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


# Out of the default suite until it holds the swarm paused like the flood test: its
# capture/replay tool can miss a short run on a loaded machine (failed once so, 2026-12-17).
@pytest.mark.slow
def test_commands_captured_before_a_resume_do_not_verify_after_it(tmp_path, ros_env):
    """Issue 21: after --resume the bridge started at stamp 0 again with the same keys, and
    commands captured in the first session verified again (a replay won ~80 of 307
    steps). Now the resumed bridge has a new session: every replayed command is refused
    (unauthenticated), no step times out, and the resumed run completes."""
    import os
    import signal

    from test_faults import _iterations, _pids
    from test_run_swarm import RUN, _wait_for
    out, capture = tmp_path / 'run', tmp_path / 'robot_1.cmd'
    flood = [sys.executable, '-m', 'swarm_bringup.flood', '--senders', 'robot_1',
             '--duration', '600']
    rec = subprocess.Popen(flood + ['--capture', str(capture)], env=_env(ros_env),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        proc = _launch(out, ros_env, '--set', 'learning.iterations=60')
        pids = _pids(out)
        _wait_for(lambda: len(_iterations(out, 0)) >= 2, 300, 'robot_0 to finish 2 iterations')
        os.kill(pids[1], signal.SIGKILL)                     # the bridge
        log = _finish(proc, timeout=120)
        assert proc.returncode == 3 and f'--resume {out}' in log, log
    finally:
        rec.send_signal(signal.SIGINT)
        rec.communicate(timeout=30)
    captured = capture.read_text().split()
    assert len(captured) > 100, len(captured)
    replay = subprocess.Popen(flood + ['--replay', str(capture), '--rate', '500',
                                       '--wait-subscribers', '120'],
                              env=_env(ros_env), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        again = subprocess.run(['bash', str(RUN), '--resume', str(out), '--domain-id',
                                ros_env['ROS_DOMAIN_ID'], '--set', 'learning.iterations='
                                + str(max(_iterations(out, 0)) + 2)],
                               env=_env(ros_env), capture_output=True, text=True, timeout=600)
    finally:
        replay.terminate()
        replay_out, _ = replay.communicate(timeout=30)
    assert again.returncode == 0, again.stdout + again.stderr
    assert '"flood_start"' in replay_out, replay_out
    bridge = json.loads((out / 'summary.json').read_text())['bridge']
    assert bridge['unauthenticated_commands'] > 100 and bridge['timeouts'] == 0, bridge
