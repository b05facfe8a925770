"""The supervisor (swarm_bringup/launcher.py): bad input is one line, and nothing starts.

Every case runs twice: in this process with process creation made to fail the test (so
"no process started" is checked, not assumed), and through scripts/run_swarm.sh as a
user types it (one line on stderr, the exit code, no traceback).
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'


def _bad_inputs(tmp: Path) -> list[tuple[list[str], int, str]]:
    """(arguments, exit code, words the one line must hold)."""
    robots = tmp / 'robots.yaml'
    robots.write_text('robots: [{name: robot_0, backend: epuck, port: /dev/null}]\n')
    held = tmp / 'held'
    (held / 'checkpoints').mkdir(parents=True)
    (held / 'checkpoints' / 'robot_0.json').write_text('{}')
    out = str(tmp / 'out')
    return [
        (['--robots', '500', '--out', out], 2, 'cannot fit in a 1.0 m x 1.0 m arena'),
        (['--seed', 'abc', '--out', out], 2, "--seed: invalid int value: 'abc'"),
        (['--robots', '0', '--out', out], 2, 'at least 1 robot'),
        (['--robots', '40', '--set', 'arena.side=20', '--out', out], 2, '--engine batch'),
        (['--set', 'learning.iterations=abc', '--out', out], 2, 'learning.iterations'),
        (['--set', 'no.such_key=1', '--out', out], 2, 'no.such_key'),
        (['--engine', 'warp', '--out', out], 2, "unknown engine 'warp'"),
        (['--engine', 'batch', '--record', '--out', out], 2, 'needs --engine ros'),
        (['--config', str(tmp / 'missing.yaml'), '--out', out], 2, 'missing.yaml'),
        (['--world', 'hardware', '--out', out], 2, '--robots-file'),
        (['--world', 'hardware', '--robots-file', str(robots), '--config', str(SMOKE),
          '--out', out], 2, 'lists 1 robots, the experiment needs 3'),
        (['--resume', str(tmp / 'nothing')], 2, 'not a run folder'),
        (['--config', str(SMOKE), '--out', str(held)], 2, f'--resume {held}'),
        (['--deploy', str(tmp / 'none.yaml'), '--out', out], 2, 'no such file'),
        (['--domain-id', 'x', '--out', out], 2, 'ROS_DOMAIN_ID'),
        (['--in-process', '--live', '0', '--out', out], 2, '--live 0: expected a port 1-65535'),
    ]


def _no_processes(monkeypatch):
    """Any process creation fails the test."""
    from swarm_bringup import launcher

    def refuse(*args, **kwargs):
        raise AssertionError(f'a process was started: {args[0] if args else kwargs}')
    monkeypatch.setattr(launcher.subprocess, 'Popen', refuse)
    monkeypatch.setattr(subprocess, 'Popen', refuse)
    monkeypatch.setattr(launcher.free_domain, 'claim', refuse)


@pytest.fixture
def no_processes(monkeypatch):
    _no_processes(monkeypatch)


def test_bad_inputs_start_nothing(tmp_path, capsys, no_processes):
    from swarm_bringup import launcher
    for args, code, words in _bad_inputs(tmp_path):
        assert launcher.main(args) == code, args
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, (args, err)
        assert lines[0].startswith('run_swarm.sh: ') and words in lines[0], (args, lines)
        # What a resume cannot fix gets no --resume hint.
        assert 'continue' not in lines[0] or 'already holds a run' in lines[0], lines
        assert not (tmp_path / 'out').exists(), args     # nothing written either


def test_bad_inputs_through_the_wrapper(tmp_path):
    for args, code, words in _bad_inputs(tmp_path):
        res = subprocess.run(['bash', str(RUN), *args], capture_output=True, text=True,
                             timeout=120)
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert res.returncode == code, (args, res.stdout, res.stderr)
        assert len(lines) == 1 and words in lines[0], (args, res.stderr)
        assert 'Traceback' not in res.stdout + res.stderr
        assert res.stdout == '', (args, res.stdout)


@pytest.mark.parametrize('through', ['launcher', 'wrapper'])
def test_live_on_a_port_in_use_is_one_line(tmp_path, capsys, monkeypatch, through):
    import socket
    from swarm_bringup import launcher
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as held:
        held.bind(('127.0.0.1', 0))
        held.listen(1)
        port = held.getsockname()[1]
        args = ['--config', str(SMOKE), '--live', str(port), '--out', str(tmp_path / 'out')]
        if through == 'launcher':
            _no_processes(monkeypatch)
            assert launcher.main(args) == 2
            err = capsys.readouterr().err
        else:
            res = subprocess.run(['bash', str(RUN), *args], capture_output=True, text=True,
                                 timeout=120)
            assert res.returncode == 2, res.stderr
            err = res.stderr
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and f'cannot serve on 127.0.0.1:{port}' in lines[0], lines
    assert not (tmp_path / 'out').exists()


def test_an_unwritable_out_is_exit_4(tmp_path, capsys, monkeypatch):
    import helpers
    from swarm_bringup import launcher
    with helpers.ReadOnlyDir(tmp_path / 'ro') as ro:
        _no_processes(monkeypatch)
        assert launcher.main(['--config', str(SMOKE), '--out', str(ro / 'run')]) == 4
        monkeypatch.undo()
        lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(lines) == 1 and f'cannot write {ro}/run' in lines[0], lines


def test_force_lets_many_processes_past_the_load_check(tmp_path, no_processes):
    from swarm_bringup import launcher
    argv = ['--config', str(SMOKE), '--robots', '40', '--set', 'arena.side=20',
            '--out', str(tmp_path / 'run')]
    with pytest.raises(launcher.Refused, match='per core'):
        launcher.plan(argv)
    p = launcher.plan(argv + ['--force'])
    assert [pr.role for pr in p.processes] == ['bridge'] + ['learner'] * 40
    assert (tmp_path / 'run' / 'params' / 'learner.yaml').is_file()


def test_help_names_the_script():
    res = subprocess.run(['bash', str(RUN), '--help'], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0 and res.stdout.startswith('usage: scripts/run_swarm.sh')
    assert 'Exit codes' in res.stdout


def _summary(robots_failed=(), complete=True):
    return {'robots_failed': list(robots_failed), 'complete': complete}


def test_exit_code_comes_from_the_summary():
    from swarm_bringup import run
    assert run.exit_code(_summary()) == 0
    assert run.exit_code(_summary(['robot_1'])) == 1
    assert run.exit_code(_summary(complete=False)) == 3
    assert run.exit_code(_summary(['robot_1'], complete=False)) == 3


def _write_records(out: Path, robot: str, records: list[dict]) -> None:
    (out / f'{robot}.jsonl').write_text(''.join(json.dumps(r) + '\n' for r in records))


def test_a_deliberate_resume_is_not_a_restart(tmp_path):
    from swarm_bringup import run
    out = tmp_path
    _write_records(out, 'robot_0', [{'type': 'iteration', 'iteration': 0}])
    _write_records(out, 'robot_1', [{'type': 'iteration', 'iteration': 0}])
    run.mark_resume(out, 2)          # the operator's --resume: each next resume record
    for robot in ('robot_0', 'robot_1'):
        _write_records(out, robot, [{'type': 'iteration', 'iteration': 0},
                                    {'type': 'resume', 'robot': robot, 'iteration': 1}])
    # robot_1 then crashes and is restarted by hand: that one is a restart.
    with open(out / 'robot_1.jsonl', 'a') as f:
        f.write(json.dumps({'type': 'resume', 'robot': 'robot_1', 'iteration': 3}) + '\n')
    restarts, resumed = run._resumes(out, 2)
    assert [(r['robot'], r['iteration']) for r in resumed] == [('robot_0', 1), ('robot_1', 1)]
    assert [(r['robot'], r['iteration']) for r in restarts] == [('robot_1', 3)]


def test_run_swarm_sh_is_a_thin_wrapper():
    text = RUN.read_text()
    code = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith('#')]
    assert len(code) <= 12, code
    assert 'python -m swarm_bringup.launcher "$@"' in text


def test_the_chaos_suite_starts_the_description_through_the_supervisor(tmp_path):
    """The multi-host scenarios start the supervisor's processes, each in its namespace."""
    from swarm_bringup import chaos, launcher

    class Ns:
        def exec(self, k):
            return ['ip', 'netns', 'exec', 'bridge_ns' if k is None else f'robot_ns{k}']

    p = launcher.plan(['--config', str(SMOKE), '--out', str(tmp_path / 'run'), '--dry-run'])
    sup = chaos.NetnsSupervisor(p, Ns(), stdout=None, env={'ROS_DOMAIN_ID': '7'})
    starts = [sup.wrap(pr, ['exe']) for pr in p.processes]
    assert starts == [['ip', 'netns', 'exec', 'bridge_ns', 'exe']] + [
        ['ip', 'netns', 'exec', f'robot_ns{k}', 'exe'] for k in range(3)]
    assert 'python -m swarm_bringup.chaos "$@"' in (ROOT / 'scripts' / 'chaos.sh').read_text()
    # The supervisor side imports no rclpy (its attack scripts run in processes of their own).
    import ast
    tree = ast.parse((ROOT / 'swarm_bringup' / 'swarm_bringup' / 'chaos.py').read_text())
    imported = {a.name.split('.')[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                for a in n.names} | {(n.module or '').split('.')[0] for n in ast.walk(tree)
                                     if isinstance(n, ast.ImportFrom)}
    assert 'rclpy' not in imported


def test_a_restarted_learner_still_finishing_is_waited_for(tmp_path):
    import time as _time
    from swarm_bringup import run
    path = tmp_path / 'robot_2.jsonl'
    start = _time.time()
    its = [{'type': 'iteration', 'iteration': k} for k in range(3)]
    _write_records(tmp_path, 'robot_2', its)
    assert not run.restarted_and_working(path, 5, start - 1, 30)     # no restart: failed
    _write_records(tmp_path, 'robot_2', its + [{'type': 'resume', 'wall_time': start}])
    assert run.restarted_and_working(path, 5, start - 1, 30)         # restarted, writing
    assert not run.restarted_and_working(path, 5, start + 1, 30)     # restarted before us
    os_time = _time.time() - 60
    import os
    os.utime(path, (os_time, os_time))
    assert not run.restarted_and_working(path, 5, start - 1, 30)     # silent: given up
    done = its + [{'type': 'resume', 'wall_time': start}] + [
        {'type': 'iteration', 'iteration': k} for k in (3, 4)] + [{'type': 'final'}]
    _write_records(tmp_path, 'robot_2', done)
    assert not run.restarted_and_working(path, 5, start - 1, 30)     # finished


def test_records_decide_who_failed(tmp_path):
    from swarm_bringup import run
    from swarm_pso_node.learning.results import records_complete
    full = [{'type': 'iteration', 'iteration': k} for k in range(2)] + [{'type': 'final'}]
    assert records_complete(full, 2)
    assert not records_complete(full, 3)                                 # asked for more
    assert not records_complete(full[:1] + [{'type': 'final'}], 2)       # a gap
    assert not records_complete(full[:2], 2)                              # no final test
    (tmp_path / 'logs').mkdir()
    (tmp_path / 'logs' / 'bridge.log').write_text(
        'x\n{"event": "bridge_summary", "steps": 3, "end": "learners_done"}\n')
    assert run.bridge_ended_run(tmp_path)
