"""System tests of scripts/sweep: local pool vs a real local Ray cluster, and resume."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SWEEP = ROOT / 'scripts' / 'sweep'
SPEC = ROOT / 'tests' / 'data' / 'sweep_smoke.yaml'


def _sweep(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(['bash', str(SWEEP), *args, '--no-progress'], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def _results(out: Path) -> dict[str, dict]:
    """Every run's result without its wall time (the only executor-dependent number)."""
    found = {}
    for path in (out / 'runs').glob('*/result.json'):
        r = json.loads(path.read_text())
        r['metrics'].pop('wall_time_s', None)
        found[r['key']] = r
    return found


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _wait_for_port(port: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(('127.0.0.1', port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f'no Ray head on 127.0.0.1:{port} after {timeout} s')


@pytest.fixture
def ray_head():
    """`ray start --head` on loopback with 2 CPUs, stopped by PID at the end."""
    port = _free_port()
    temp = tempfile.mkdtemp(prefix='ray', dir='/tmp')   # short: Ray's socket paths are limited
    proc = subprocess.Popen(
        [str(Path(os.environ.get('VIRTUAL_ENV', ROOT / '.venv')) / 'bin' / 'ray'), 'start', '--head',
         '--block', '--port', str(port), '--num-cpus', '2', '--node-ip-address', '127.0.0.1',
         '--include-dashboard=false', '--disable-usage-stats', '--temp-dir', temp],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        _wait_for_port(port, 120)
        yield f'127.0.0.1:{port}'
    finally:
        # SIGTERM to `ray start --block` stops every Ray process it started.
        for sig, wait in ((signal.SIGTERM, 60), (signal.SIGKILL, 10)):
            if proc.poll() is not None:
                break
            os.killpg(proc.pid, sig)
            try:
                proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.timeout(1300)     # two sweeps of up to 600 s each under heavy load
def test_pool_and_ray_cluster_give_identical_results(tmp_path: Path, ray_head: str) -> None:
    pool = _sweep(str(SPEC), '--out', str(tmp_path / 'pool'), '--workers', '2')
    assert pool.returncode == 0, pool.stderr
    ray = _sweep(str(SPEC), '--out', str(tmp_path / 'ray'), '--ray', ray_head)
    assert ray.returncode == 0, ray.stderr
    a, b = _results(tmp_path / 'pool'), _results(tmp_path / 'ray')
    assert len(a) == 6 and all(r['status'] == 'ok' for r in a.values())
    assert a == b
    meta = json.loads((tmp_path / 'ray' / 'sweep.json').read_text())
    assert meta['spec']['name'] == 'smoke_sweep' and meta['packages']['ray']
    assert 'git_commit' in meta


@pytest.mark.timeout(1300)     # three sweeps under heavy load
def test_a_committed_folder_grows_on_ray_in_one_session(tmp_path: Path, ray_head: str) -> None:
    """Spot checks and new runs on one Ray connection; the checked runs repeat the pool's."""
    pool = tmp_path / 'pool'
    assert _sweep(str(SPEC), '--out', str(pool), '--workers', '2', '--seeds', '1').returncode == 0
    made = subprocess.run(['bash', str(ROOT / 'scripts' / 'report'), str(pool)],
                          capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr
    committed = tmp_path / 'committed'
    committed.mkdir()
    shutil.copy(pool / 'runs.jsonl', committed / 'runs.jsonl')
    meta = json.loads((pool / 'sweep.json').read_text())
    meta['source'] = '0123456789abcdef'                  # as if other code had run them
    (committed / 'sweep.json').write_text(json.dumps(meta))
    grown = _sweep(str(SPEC), '--out', str(committed), '--ray', ray_head, '--resume', '--seeds', '2')
    assert grown.returncode == 0, grown.stderr
    assert 're-running 2 of them' in grown.stderr and '(of them 2 re-run as a check)' in grown.stdout
    meta = json.loads((committed / 'sweep.json').read_text())
    assert len(meta['checked_runs']) == 2 and meta['transfer']['runs'] == 4
    assert meta['earlier'][0]['source'] == '0123456789abcdef'
    ray_runs = _results(committed)
    assert len(ray_runs) == 4
    assert all(ray_runs[k] == r for k, r in _results(pool).items())


def test_killed_sweep_resumes_without_losing_or_repeating_runs(tmp_path: Path) -> None:
    spec = yaml.safe_load(SPEC.read_text())
    spec.update(base=str(ROOT / 'configs' / 'smoke.yaml'), chunk=1, seeds=4)
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / 'out'
    proc = subprocess.Popen(['bash', str(SWEEP), str(path), '--out', str(out), '--workers', '1',
                             '--no-progress'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    while len(list((out / 'runs').glob('*/result.json'))) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    before = {p.parent.name: p.stat().st_mtime_ns for p in (out / 'runs').glob('*/result.json')}
    assert 3 <= len(before) < 8
    again = _sweep(str(path), '--out', str(out))
    assert again.returncode == 2 and 'use --resume' in again.stderr     # never silently mixed
    resumed = _sweep(str(path), '--out', str(out), '--resume', '--workers', '1')
    assert resumed.returncode == 0, resumed.stderr
    assert f'{len(before)} already done' in resumed.stdout
    after = {p.parent.name: p.stat().st_mtime_ns for p in (out / 'runs').glob('*/result.json')}
    assert len(after) == 8 and all(after[k] == v for k, v in before.items())
    assert not list((out / 'runs').glob('.*.tmp'))
    for key in after:
        records = (out / 'runs' / key / 'robot_0.jsonl').read_text().splitlines()
        iterations = [json.loads(r)['iteration'] for r in records if '"iteration"' in r
                      and json.loads(r)['type'] == 'iteration']
        assert iterations == [0, 1]                                      # each once


REPRODUCTIONS = sorted(p.stem for p in (ROOT / 'experiments').glob('*.yaml'))


@pytest.mark.parametrize('name', REPRODUCTIONS)
def test_reproduce_quick_writes_the_claims_table(tmp_path: Path, name: str) -> None:
    out = tmp_path / name
    res = subprocess.run(['bash', str(ROOT / 'scripts' / 'reproduce'), name, '--quick',
                          '--out', str(out), '--workers', '2', '--no-progress'],
                         capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stderr
    text = (out / 'report.md').read_text()
    assert '## Published vs ours' in text and f'Command: `scripts/reproduce {name}' in text
    claims = json.loads((out / 'claims.json').read_text())
    spec = yaml.safe_load((ROOT / 'experiments' / f'{name}.yaml').read_text())
    assert [c['id'] for c in claims] == [c['id'] for c in spec['claims']]
    assert {c['verdict'] for c in claims} <= {'not conclusive (quick run)', 'not evaluated'}
    assert any(c['verdict'] != 'not evaluated' for c in claims)         # the quick runs count


def test_reproduce_of_an_unknown_name_is_a_one_line_error() -> None:
    bad = subprocess.run(['bash', str(ROOT / 'scripts' / 'reproduce'), 'nosuchpaper'],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and 'no reproduction' in bad.stderr
