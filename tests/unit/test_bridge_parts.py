"""The ROS-free parts of the sim bridge node's set-up: robot names, command keys
(sim_bridge/bridge_params.py), the scheduler choice and the run's wall-time accounting
(sim_bridge/lockstep.py). The node only wires them up (tests/node/test_bridge.py)."""
from __future__ import annotations

from dataclasses import replace

import pytest

from sim_bridge import bridge_params
from sim_bridge.lockstep import FreeRun, Lockstep, RunClock, make_scheduler
from swarm_pso_node import keyring


def _cfg(**over) -> bridge_params.BridgeConfig:
    values = {key: bridge_params.schema(key).default for key in bridge_params.EXPERIMENT_KEYS}
    values.update({name: default for name, (default, _, _) in bridge_params.OWN.items()})
    names = ('robot_0', 'robot_1')
    return replace(bridge_params.BridgeConfig.from_values(values, names), **over)


def test_robot_names_default_and_checked() -> None:
    assert bridge_params.robot_names([], 3, False) == ('robot_0', 'robot_1', 'robot_2')
    assert bridge_params.robot_names(['a', 'b_2'], 7, False) == ('a', 'b_2')
    for names, needle in ((['1a'], 'invalid name'), (['a', 'a'], 'unique'),
                          ([f'r{k}' for k in range(201)], '1 to 200')):
        with pytest.raises(ValueError, match=needle):
            bridge_params.robot_names(names, 1, False)
    with pytest.raises(ValueError, match=r'robots \(3\) and robot_names \(2 names\) disagree'):
        bridge_params.robot_names(['a', 'b'], 3, True)


def test_command_keys_in_robot_order_or_a_one_line_error(tmp_path) -> None:
    assert _cfg(auth=False).command_keys() is None
    assert _cfg(auth=False).status_verifier(None) is None
    with pytest.raises(ValueError, match='no keys_file'):
        _cfg(auth=True, keys_file='').command_keys()
    rings = keyring.generate(2)
    paths = keyring.write_all(tmp_path, rings)
    cfg = _cfg(auth=True, keys_file=str(paths['bridge']))
    assert cfg.command_keys() == [rings['robot_0'].link('robot_0'),
                                  rings['robot_1'].link('robot_1')]
    assert set(cfg.status_verifier(cfg.keyring()).public) == {'robot_0', 'robot_1'}
    with pytest.raises(ValueError, match='no link key for robot_9'):
        _cfg(auth=True, keys_file=str(paths['bridge']),
             robot_names=('robot_0', 'robot_9')).command_keys()
    # A learner's file (or any other process's) is refused: the bridge takes its own only.
    with pytest.raises(ValueError, match='holds the keys of robot_0, not of bridge'):
        _cfg(auth=True, keys_file=str(paths['robot_0'])).command_keys()
    paths['bridge'].chmod(0o644)
    with pytest.raises(ValueError, match='readable by others'):
        cfg.command_keys()


def test_make_scheduler_by_mode() -> None:
    lock = make_scheduler(_cfg(mode='lockstep'), 0.0)
    assert isinstance(lock, Lockstep) and lock.names == ['robot_0', 'robot_1']
    free = make_scheduler(_cfg(mode='free_run', real_time_factor=4.0, control_period=0.128), 0.0)
    assert isinstance(free, FreeRun) and free.period_wall == pytest.approx(0.032)
    assert make_scheduler(_cfg(mode='free_run', real_time_factor=0.0), 0.0).period_wall == 0.0


def test_run_clock_leaves_pauses_out_of_the_rtf_and_times_the_steps() -> None:
    period = 100_000_000                             # 0.1 s of sim time per step
    clock = RunClock(now=10.0, paused=False)
    assert clock.rtf(11.0, 0, period) == 0.0         # before start-up ended
    clock.started(12.0, step=0, cpu=1.0)
    clock.pause(13.0)
    clock.pause(13.5)                                # a second pause request: no change
    clock.resume(15.0)
    # 40 steps = 4 s of sim in 5 s of wall, 2 of them paused: RTF 4 / 3.
    assert clock.rtf(17.0, 40, period) == pytest.approx(4.0 / 3.0)
    for _ in range(4):
        clock.timed_step(0.001, 0.002)
    rep = clock.report(17.0, 40, period, cpu=1.2, arena_timing={'physics_s': 0.002})
    assert rep['steps'] == 40 and rep['wall_time'] == pytest.approx(3.0)
    assert rep['ms_per_step'] == pytest.approx(75.0)
    assert rep['arena_ms'] == pytest.approx(1.0) and rep['publish_ms'] == pytest.approx(2.0)
    assert rep['wait_ms'] == pytest.approx(72.0) and rep['physics_ms'] == pytest.approx(0.5)
    assert rep['cpu_ms_per_step'] == pytest.approx(5.0) and rep['startup_s'] == 2.0
    assert RunClock(0.0, False).report(1.0, 0, period, 0.0, {})['startup_s'] is None


def test_a_pause_before_stepping_began_is_not_taken_off_the_run() -> None:
    period = 100_000_000
    clock = RunClock(now=0.0, paused=True)           # bridge.start_paused
    clock.resume(30.0)                               # resumed after 30 s
    clock.started(30.0, step=0, cpu=0.0)
    assert clock.rtf(35.0, 100, period) == pytest.approx(2.0)    # 10 s sim in 5 s
    assert clock.report(35.0, 100, period, 0.0, {})['wall_time'] == pytest.approx(5.0)
    assert clock.report(35.0, 100, period, 0.0, {})['startup_s'] == pytest.approx(30.0)
