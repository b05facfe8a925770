"""The run's key files (swarm_bringup/run.py, bringup.py): one per process under
<run>/keys/, mode 0600, each holding only its owner's keys; every process is given only
its own file; --resume keeps them, added robots renew them all."""
from __future__ import annotations

import stat

import pytest
import yaml

import helpers
from swarm_bringup import bringup, run
from swarm_pso_node import keyring


def _prepare(out, *sets: str) -> int:
    argv = ['prepare', '--out', str(out), '--config',
            str(helpers.REPO_ROOT / 'configs' / 'smoke.yaml'), '--engine', 'ros']
    for s in sets:
        argv += ['--set', s]
    return run.main(argv)


def _rings(out, robots: int) -> dict[str, keyring.Keyring]:
    return {o: keyring.load(keyring.path_for(out, o), o) for o in keyring.owners(robots)}


def test_prepare_writes_one_file_per_process_with_only_its_keys(tmp_path):
    out = tmp_path / 'run'
    out.mkdir()
    (out / 'keys.txt').write_text('robot_0 ' + '0' * 64 + '\n')    # an older version's
    assert _prepare(out, 'robots=3') == 0
    assert not (out / 'keys.txt').exists()
    files = sorted(p.name for p in keyring.keys_dir(out).iterdir())
    assert files == sorted(f'{o}.keys' for o in keyring.owners(3))
    for p in keyring.keys_dir(out).iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o600, p
    rings = _rings(out, 3)
    for k in range(3):
        r = rings[f'robot_{k}']
        assert set(r.links) == {f'robot_{k}'} and r.operator is None and r.signing
        # Other robots' keys only as public keys, never their signing or link keys.
        others = [rings[f'robot_{j}'] for j in range(3) if j != k]
        assert all(o.signing != r.signing and o.links.keys().isdisjoint(r.links) for o in others)
    # learner.yaml (read by every learner) names no key file; the bridge's its own.
    learner = yaml.safe_load((out / 'params' / 'learner.yaml').read_text())
    assert 'keys_file' not in learner['/**']['ros__parameters']
    bridge = yaml.safe_load((out / 'params' / 'bridge.yaml').read_text())
    assert bridge['/sim_bridge']['ros__parameters']['keys_file'] == str(
        keyring.path_for(out, 'bridge').resolve())


def test_resume_keeps_the_keys_and_added_robots_renew_them_all(tmp_path, capsys):
    out = tmp_path / 'run'
    assert _prepare(out, 'robots=2') == 0
    before = _rings(out, 2)
    assert run.main(['prepare', '--out', str(out), '--resume', str(out), '--engine', 'ros']) == 0
    assert _rings(out, 2) == before                     # a resumed node keeps its keys
    assert _prepare(out, 'robots=3') == 0                # a robot added: all new
    after = _rings(out, 3)
    assert after['robot_0'].signing != before['robot_0'].signing
    assert set(after['robot_0'].public) == {'robot_0', 'robot_1', 'robot_2', 'bridge'}


def test_an_unusable_key_file_is_a_one_line_error(tmp_path, capsys):
    out = tmp_path / 'run'
    assert _prepare(out, 'robots=2') == 0
    keyring.path_for(out, 'robot_1').chmod(0o644)
    with pytest.raises(ValueError, match='robot_1.keys: readable by others'):
        run.write(run.resolve(None, resume=str(out)), out, 'ros', str(out))


def test_each_process_is_given_only_its_own_key_file(tmp_path):
    sim = bringup.sim_swarm('/r', 2)
    assert [dict(p.parameters).get('keys_file') for p in sim[1:]] == [
        '/r/keys/robot_0.keys', '/r/keys/robot_1.keys']
    robots = tmp_path / 'robots.yaml'
    robots.write_text(yaml.safe_dump({'robots': [{'name': 'robot_0', 'backend': 'epuck',
                                                  'port': '/dev/rfcomm0'}]}))
    hw = bringup.run_processes('/r', 1, 'hardware', str(robots))
    files = {p.name: dict(p.parameters).get('keys_file') for p in hw}
    assert files == {'hw_bridge_robot_0': '/r/keys/bridge_robot_0.keys',
                     'robot_0': '/r/keys/robot_0.keys'}
    host = bringup.robot_host('/r', 'robot_5', [('port', '/dev/x')])
    assert [dict(p.parameters)['keys_file'] for p in host] == [
        '/r/keys/bridge_robot_5.keys', '/r/keys/robot_5.keys']
    assert dict(bringup.tracker('4', '/t/{robot}', '/r').parameters)['keys_file'] == \
        '/r/keys/tracker.keys'
