"""The sim bridge's params file is derived from the experiment (sim_bridge/bridge_params.py,
written by the launcher's ``prepare``): every experiment key under its own dotted name,
unset (null) keys left out, nothing renamed."""
from __future__ import annotations

import yaml

import helpers
from sim_bridge import bridge_params
from swarm_bringup import run
from swarm_pso_node.learning import experiment


def _flat(d: dict, prefix: str = '') -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def _prepare(tmp_path, *sets: str) -> tuple[dict, dict]:
    out = tmp_path / 'run'
    argv = ['prepare', '--out', str(out), '--config',
            str(helpers.REPO_ROOT / 'configs' / 'smoke.yaml'), '--engine', 'ros']
    for s in sets:
        argv += ['--set', s]
    assert run.main(argv) == 0
    doc = yaml.safe_load((out / 'params' / 'bridge.yaml').read_text())
    exp = yaml.safe_load((out / 'experiment.yaml').read_text())
    return _flat(doc['/sim_bridge']['ros__parameters']), exp


def test_params_file_holds_the_experiment_keys_under_their_own_names(tmp_path) -> None:
    params, exp = _prepare(tmp_path, 'arena.side=1.5', 'bridge.step_timeout=2.0')
    for key in bridge_params.EXPERIMENT_KEYS:
        value = bridge_params.experiment_value(exp, key)
        if value is None:
            assert key not in params, key               # unset: left out, no sentinel
        else:
            assert params[key] == value, key
    assert params['arena.side'] == 1.5 and params['bridge.step_timeout'] == 2.0
    assert 'arena.sensor_noise' not in params and 'arena_side' not in params
    own = set(params) - set(bridge_params.EXPERIMENT_KEYS)
    assert own <= set(bridge_params.OWN), own
    assert params['keys_file'].endswith('keys/bridge.keys') and params['publish_rab'] is False


def test_a_set_optional_key_is_written(tmp_path) -> None:
    params, _ = _prepare(tmp_path, 'arena.sensor_noise=0.05', 'arena.wheel_slip=0.0')
    assert params['arena.sensor_noise'] == 0.05 and params['arena.wheel_slip'] == 0.0


def test_the_bridge_keys_are_experiment_keys_and_its_own_are_not() -> None:
    for key in bridge_params.EXPERIMENT_KEYS:
        assert bridge_params.schema(key) is not None
    sections = {s: set(v) for s, v in experiment.PARAMETERS.items()}
    for name in bridge_params.OWN:
        assert name not in sections[''] and '.' not in name, name


def test_config_from_values_reads_every_key() -> None:
    values = {k: bridge_params.schema(k).default for k in bridge_params.EXPERIMENT_KEYS}
    values.update({k: (v if v is not None else []) for k, (v, _t, _r)
                   in bridge_params.OWN.items()})
    values['arena.scatter_s'] = 1.28
    cfg = bridge_params.BridgeConfig.from_values(values, ('robot_0',))
    assert cfg.arena_side == experiment.PARAMETERS['arena']['side'].default
    assert cfg.seed == experiment.PARAMETERS['']['seed'].default     # the schema's seed
    assert cfg.sensor_noise is None and cfg.scatter_every == 10
