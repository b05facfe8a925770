"""Issue 21's flood of invalid commands against a lockstep smoke run (configs/smoke.yaml).

Which record files of a smoke run are deterministic was found by running it twice:
``best_controller.yaml``, ``fitness.png`` and ``diversity.png`` are byte-identical,
``robot_<k>.jsonl`` differ only in each record's ``wall_time``, and ``summary.json`` only
in its wall-clock fields (``wall_time_s``, ``real_time_factor``, ``bridge.rtf``,
``bridge.steps``: start-up length). A flood of 2,000 forged commands per second on the
robots' cmd_vel must leave all of that identical (and be counted by the bridge).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from test_run_swarm import _env, _finish, _kill_launchers, _launch  # noqa: F401

IDENTICAL = ('best_controller.yaml', 'fitness.png', 'diversity.png')
WALL = {'wall_time_s', 'real_time_factor'}
BRIDGE_WALL = {'rtf', 'steps', 'wall_time', 'ms_per_step', 'cpu_ms_per_step', 'arena_ms',
               'publish_ms', 'wait_ms', 'physics_ms', 'rays_ms', 'startup_s',
               'unauthenticated_commands'}


def _without_wall_time(path: Path) -> list[dict]:
    out = []
    for line in path.read_text().splitlines():
        record = json.loads(line)
        record.pop('wall_time', None)
        out.append(record)
    return out


def _comparable_summary(path: Path) -> dict:
    summary = {k: v for k, v in json.loads(path.read_text()).items() if k not in WALL}
    summary['bridge'] = {k: v for k, v in summary.get('bridge', {}).items()
                         if k not in BRIDGE_WALL}
    return summary


def test_a_flood_of_invalid_commands_changes_no_record(tmp_path, ros_env):
    plain, flooded = tmp_path / 'plain', tmp_path / 'flooded'
    out = _finish(_launch(plain, ros_env), timeout=600)
    assert 'results in' in out, out
    flood = subprocess.Popen(
        [sys.executable, '-m', 'swarm_bringup.flood', '--topic', 'cmd_vel', '--rate', '2000',
         '--duration', '600', '--senders', 'robot_0,robot_1,robot_2',
         '--wait-subscribers', '120'],
        env=_env(ros_env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out = _finish(_launch(flooded, ros_env), timeout=600)
    finally:
        flood.terminate()
        flood_out, _ = flood.communicate(timeout=30)
    assert 'results in' in out, out
    assert '"flood_start"' in flood_out, flood_out
    for name in IDENTICAL:
        assert (plain / name).read_bytes() == (flooded / name).read_bytes(), name
    for k in range(3):
        assert (_without_wall_time(plain / f'robot_{k}.jsonl')
                == _without_wall_time(flooded / f'robot_{k}.jsonl')), f'robot_{k}.jsonl'
    assert _comparable_summary(plain / 'summary.json') == \
        _comparable_summary(flooded / 'summary.json')
    bridge = json.loads((flooded / 'summary.json').read_text())['bridge']
    assert bridge['unauthenticated_commands'] > 1000 and bridge['timeouts'] == 0, bridge
