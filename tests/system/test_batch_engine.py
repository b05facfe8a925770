"""System test: scripts/run_swarm.sh --engine batch end to end (no DDS, one process)."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'


def _run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(['bash', str(RUN), *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def test_batch_engine_run_writes_the_usual_outputs(tmp_path: Path) -> None:
    out = tmp_path / 'run'
    res = _run('--engine', 'batch', '--config', str(SMOKE), '--out', str(out),
               '--set', 'learning.iterations=3')
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.count('iter ') == 3
    for name in ('summary.json', 'fitness.png', 'best_controller.yaml', 'experiment.yaml',
                 'robot_0.jsonl', 'robot_1.jsonl', 'robot_2.jsonl'):
        assert (out / name).is_file(), name
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['engine'] == 'batch'
    assert summary['iterations_completed'] == 3 and summary['robots_failed'] == []
    final, own = summary['final_evaluation'], summary['final_evaluation_batch']
    assert final['physics'] == 'pybullet' and final['runs'] == own['runs'] == 3
    assert 0.0 <= final['mean'] <= 1.0 and 0.0 <= own['mean'] <= 1.0
    controller = yaml.safe_load((out / 'best_controller.yaml').read_text())
    assert controller['weights'] == summary['best_position']
    # The same command again gives the same records (wall times aside).
    again = tmp_path / 'again'
    assert _run('--engine', 'batch', '--config', str(SMOKE), '--out', str(again),
                '--set', 'learning.iterations=3').returncode == 0

    def records(folder: Path) -> list[dict]:
        rows = [json.loads(line) for line in (folder / 'robot_1.jsonl').read_text().splitlines()]
        return [{k: v for k, v in r.items() if k != 'wall_time'} for r in rows]
    assert records(out) == records(again)


@pytest.mark.parametrize('args, message', [
    (['--engine', 'warp'], "unknown engine 'warp'"),
    (['--engine', 'batch', '--world', 'hardware'], 'needs --engine ros'),
    (['--engine', 'batch', '--resume', '/nonexistent'], '--resume and --deploy need'),
    (['--engine', 'batch', '--set', 'learning.sync=async'], 'synchronous rounds'),
])
def test_unsupported_engine_combinations_stop_with_one_line(tmp_path: Path, args, message) -> None:
    res = _run('--config', str(SMOKE), '--out', str(tmp_path / 'x'), *args, timeout=120)
    assert res.returncode == 2, res.stdout + res.stderr
    errors = [line for line in res.stderr.splitlines() if line.strip() and 'pybullet build' not in line]
    assert len(errors) == 1 and message in errors[0], res.stderr
