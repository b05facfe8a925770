"""Sweep specs and the report's statistics (no runs: the system tests run sweeps)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

import helpers
from swarm_bringup import report, report_cli, sweep

SMOKE_SPEC = helpers.TESTS_DIR / 'data' / 'sweep_smoke.yaml'


def write_spec(tmp_path: Path, **spec) -> Path:
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump({'base': 'configs/smoke.yaml', 'grid': {'robots': [3]}, **spec}))
    return path


def test_spec_expands_into_keyed_runs() -> None:
    spec = sweep.load_spec(SMOKE_SPEC)
    runs = sweep.expand(spec)
    assert len(runs) == 6 and spec['seeds'] == [1, 2, 3]
    assert len({r.key for r in runs}) == 6
    assert [r.config['optimiser.algorithm'] for r in runs] == ['pso'] * 3 + ['pso_nr'] * 3
    assert all(r.exp['learning']['iterations'] == 2 and r.exp['seed'] == r.seed for r in runs)
    again = sweep.expand(sweep.load_spec(SMOKE_SPEC))
    assert [r.key for r in again] == [r.key for r in runs]          # keys are stable
    assert len(sweep.expand(sweep.load_spec(SMOKE_SPEC, seeds=5))) == 10


@pytest.mark.parametrize('spec, message', [
    ({'grid': {}}, 'the grid is empty'),
    ({'grid': {'optimiser.algoritm': ['pso']}}, "unknown key 'optimiser.algoritm'"),
    ({'grid': {'robots': [0]}}, 'robots: must be >= 1'),
    ({'grid': {'robots': 3}}, 'must be a non-empty list'),
    ({'seeds': 0}, 'seeds must be'),
    ({'engine': 'warp'}, "unknown engine 'warp'"),
    ({'colour': 'red'}, "unknown key(s) ['colour']"),
    ({'also': ['colour']}, 'also must be a list of metrics'),
    ({'base': 'configs/nothing.yaml'}, 'not found'),
])
def test_bad_specs_are_one_line_errors(tmp_path: Path, spec: dict, message: str) -> None:
    with pytest.raises(sweep.SpecError) as err:
        sweep.load_spec(write_spec(tmp_path, **spec))
    assert message in str(err.value) and '\n' not in str(err.value)


def test_quick_settings_apply_only_with_quick(tmp_path: Path) -> None:
    path = write_spec(tmp_path, seeds=30, quick={'set': ['learning.iterations=1'], 'seeds': 2})
    assert len(sweep.load_spec(path)['seeds']) == 30
    quick = sweep.load_spec(path, quick=True)
    assert quick['seeds'] == [1, 2]
    assert sweep.expand(quick)[0].exp['learning']['iterations'] == 1


def test_holm_matches_its_definition() -> None:
    p = [0.01, 0.04, 0.03, 0.20]
    # sorted: 0.01*4, 0.03*3, 0.04*2, 0.20*1 -> 0.04, 0.09, 0.09 (monotone), 0.20
    assert report.holm(p) == pytest.approx([0.04, 0.09, 0.09, 0.20])
    assert report.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])


def fake_sweep(tmp_path: Path, values: dict[str, list[float]]) -> Path:
    """A sweep folder whose runs have these final_mean values per algorithm."""
    out = tmp_path / 'sweep'
    spec = {'name': 'fixed', 'engine': 'batch', 'grid': {'optimiser.algorithm': list(values)},
            'seeds': list(range(1, 1 + max(map(len, values.values()))))}
    (out / 'runs').mkdir(parents=True)
    (out / 'sweep.json').write_text(json.dumps({'spec': spec, 'git_commit': 'abc'}))
    for algorithm, xs in values.items():
        for seed, x in enumerate(xs, 1):
            key = f'{algorithm}-{seed}'
            (out / 'runs' / key).mkdir()
            (out / 'runs' / key / 'result.json').write_text(json.dumps({
                'status': 'ok', 'key': key, 'seed': seed, 'config': {'optimiser.algorithm': algorithm},
                'metrics': {'final_mean': x, 'best_estimate': x + 0.1},
                'curve': [{'iteration': 0, 'best': x / 2, 'mean': x / 3},
                          {'iteration': 1, 'best': x, 'mean': x / 2}]}))
    return out


def test_report_statistics_agree_with_scipy(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    values = {'pso': list(rng.normal(0.40, 0.05, 12)), 'ba': list(rng.normal(0.33, 0.06, 12)),
              'gwo': list(rng.normal(0.41, 0.04, 10))}
    out = fake_sweep(tmp_path, values)
    result = report.report(out)
    for name, xs in values.items():
        row = result['table'][f'optimiser.algorithm={name}']
        x = np.asarray(xs)
        ci = stats.t.interval(0.95, x.size - 1, loc=x.mean(), scale=stats.sem(x))
        assert (row['n'], row['mean'], row['std']) == pytest.approx((x.size, x.mean(), x.std(ddof=1)))
        assert (row['ci_low'], row['ci_high']) == pytest.approx(ci)
    pairs = {(p['a'], p['b']): p for p in result['pairs']}
    assert len(pairs) == 3
    a, b = np.asarray(values['pso']), np.asarray(values['ba'])
    p = pairs[('optimiser.algorithm=pso', 'optimiser.algorithm=ba')]
    assert p['welch_p'] == pytest.approx(stats.ttest_ind(a, b, equal_var=False).pvalue)
    u = stats.mannwhitneyu(a, b, alternative='two-sided')
    assert p['mwu_p'] == pytest.approx(u.pvalue)
    assert p['a12'] == pytest.approx(np.mean([(x > y) + 0.5 * (x == y) for x in a for y in b]))
    raw = [q['welch_p'] for q in result['pairs']]
    assert [q['welch_p_holm'] for q in result['pairs']] == pytest.approx(report.holm(raw))
    for name in ('report.md', 'results.csv', 'learning_curves.png', 'final_boxplot.png'):
        assert (out / name).is_file(), name
    lines = (out / 'results.csv').read_text().splitlines()
    assert len(lines) == 1 + 34 and lines[0].startswith('key,optimiser.algorithm,seed,status')
    text = (out / 'report.md').read_text()
    assert text.index('algorithm=pso |') < text.index('algorithm=ba |') < text.index('algorithm=gwo |')


def test_report_of_a_folder_that_is_no_sweep(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match='not a sweep folder'):
        report.report(tmp_path)


def test_claims_of_unknown_kind_or_without_runs() -> None:
    from swarm_bringup.reproduce import evaluate
    results = [{'status': 'ok', 'config': {'variant': 'b'}, 'seed': i, 'metrics': {'final_mean': x}}
               for i, x in enumerate((0.3, 0.31, 0.29))]
    b = {'variant': 'b'}
    assert evaluate({'kind': 'compare', 'a': {'variant': 'z'}, 'b': b, 'expect': 'greater'},
                    results)['verdict'] == 'not evaluated'
    assert evaluate({'kind': 'ranking', 'order': [b, {'variant': 'z'}]}, results)['verdict'] == 'not evaluated'
    with pytest.raises(ValueError, match='unknown kind'):
        evaluate({'kind': 'vibes'}, results)


def test_fan_symbols_follow_their_rule() -> None:
    from swarm_bringup.verdicts import fan_symbol
    assert [fan_symbol(p) for p in (0.01, 0.05, 0.5, 0.90, 0.95)] == ['>>', '>', '>', '>', '=']


def test_every_reproduction_spec_loads() -> None:
    specs = sorted((helpers.REPO_ROOT / 'experiments').glob('*.yaml'))
    assert specs
    for path in specs:
        for quick in (False, True):
            spec = sweep.load_spec(path, quick=quick)
            assert spec['claims'] and sweep.expand(spec)
            from swarm_bringup import verdicts
            for claim in spec['claims']:
                verdicts.check(claim)                  # kind, expect, test, margin
                assert claim.get('metric', spec['metric']) in report.ALL_METRICS
                assert claim.get('source') and claim.get('quote'), (path.name, claim.get('id'))


def test_exclude_leaves_configurations_out(tmp_path: Path) -> None:
    path = write_spec(tmp_path, grid={'robots': [2, 3], 'optimiser.algorithm': ['pso', 'pso_nr']},
                      exclude=[{'robots': 3, 'optimiser.algorithm': ['pso_nr', 'ga_nr']}], seeds=1)
    configs = {(r.config['robots'], r.config['optimiser.algorithm'])
               for r in sweep.expand(sweep.load_spec(path))}
    assert configs == {(2, 'pso'), (2, 'pso_nr'), (3, 'pso')}
    with pytest.raises(sweep.SpecError, match='leaves no configuration'):
        sweep.load_spec(write_spec(tmp_path, exclude=[{'robots': 3}]))
    with pytest.raises(sweep.SpecError, match='exclude must be'):
        sweep.load_spec(write_spec(tmp_path, exclude={'robots': 3}))


def test_the_metric_must_be_the_engines(tmp_path: Path) -> None:
    assert sweep.load_spec(write_spec(tmp_path))['metric'] == 'final_mean'
    assert sweep.load_spec(write_spec(tmp_path, engine='functions'))['metric'] == 'true_value'
    with pytest.raises(sweep.SpecError, match="metric 'true_value' is not one of the batch"):
        sweep.load_spec(write_spec(tmp_path, metric='true_value'))


def test_functions_engine_runs_are_deterministic_and_spend_the_budget(tmp_path: Path) -> None:
    path = write_spec(tmp_path, base='configs/lecture_noise.yaml', engine='functions',
                      set=['benchmark.dim=4', 'benchmark.budget=12', 'optimiser.population=4',
                           'robots=2'],
                      grid={'optimiser.algorithm': ['pso', 'pso_nr', 'pso_rep', 'pso_ocba']}, seeds=2)
    spec = sweep.load_spec(path)
    runs = sweep.expand(spec)
    items = [(r.key, r.config, r.exp, r.seed) for r in runs]
    first = sweep.run_chunk('functions', items, str(tmp_path / 'a'))
    again = sweep.run_chunk('functions', items[::-1], str(tmp_path / 'b'))[::-1]
    assert [r['metrics'] for r in first] == [r['metrics'] for r in again]
    iterations = {r['config']['optimiser.algorithm']: r['metrics']['iterations'] for r in first}
    assert iterations == {'pso': 12, 'pso_nr': 6, 'pso_rep': 1, 'pso_ocba': 1}   # 12 // 1, 2, 10, 10
    for r in first:
        m = r['metrics']
        assert 0.0 <= m['true_value'] <= 1.0
        assert m['overestimation'] == pytest.approx(m['true_value'] - m['estimate'])
        assert m['evaluations'] <= 12 * 4
        assert r['curve'][-1]['evaluations_per_particle'] == m['evaluations'] / 4
        assert (tmp_path / 'a' / 'runs' / r['key'] / 'benchmark.json').is_file()


def test_a_committed_folder_grows_with_resume_after_its_runs_repeat(tmp_path: Path) -> None:
    """A folder holding only sweep.json and runs.jsonl (a committed reproduction) grows
    with --resume: its runs count as done; when another code ran them, one run per
    configuration runs again first and must repeat them, else the sweep stops."""
    import shutil
    path = write_spec(tmp_path, base='configs/lecture_noise.yaml', engine='functions',
                      set=['benchmark.dim=4', 'benchmark.budget=12', 'optimiser.population=4',
                           'robots=2'], grid={'optimiser.algorithm': ['pso', 'pso_nr']}, seeds=2)
    first = tmp_path / 'first'
    sweep.sweep(sweep.load_spec(path), first, workers=1, progress=False)
    report.report(first)
    committed = tmp_path / 'committed'
    committed.mkdir()
    for name in ('sweep.json', report.RUNS_FILE):
        shutil.copy(first / name, committed / name)
    lines = (committed / report.RUNS_FILE).read_text().splitlines()
    grown = sweep.load_spec(path, seeds=4)
    with pytest.raises(sweep.SpecError, match='already holds a sweep'):
        sweep.sweep(grown, committed, workers=1, progress=False)

    def copy(name: str, source: str | None = None, tamper: bool = False) -> Path:
        folder = tmp_path / name
        shutil.copytree(committed, folder)
        meta = json.loads((folder / 'sweep.json').read_text())
        if source is not None:                     # as if other code had run them
            meta['source'] = source
            (folder / 'sweep.json').write_text(json.dumps(meta))
        if tamper:
            rows = [json.loads(ln) for ln in lines]
            rows[0]['metrics']['true_value'] += 0.01
            (folder / report.RUNS_FILE).write_text(''.join(json.dumps(r) + '\n' for r in rows))
        return folder

    same = copy('same')             # the same code ran them: no check
    counts = sweep.sweep(grown, same, workers=1, progress=False, resume=True)
    assert (counts['done'], counts['skipped'], counts['checked']) == (4, 4, 0)
    meta, results, source = report.load_results(same)
    assert source == 'runs' and len(results) == 8
    assert sorted(r['seed'] for r in results) == [1, 1, 2, 2, 3, 3, 4, 4]
    report.report(same)
    assert set(lines) <= set((same / report.RUNS_FILE).read_text().splitlines())

    other = copy('other', source='0123456789abcdef')
    counts = sweep.sweep(grown, other, workers=1, progress=False, resume=True)
    assert (counts['done'], counts['skipped'], counts['checked']) == (6, 2, 2)
    meta = json.loads((other / 'sweep.json').read_text())
    assert meta['earlier'][0]['source'] == '0123456789abcdef' and len(meta['checked_runs']) == 2
    assert len(report.load_results(other)[1]) == 8

    tampered = copy('tampered', source='0123456789abcdef', tamper=True)
    with pytest.raises(sweep.SpecError, match=r'does not repeat on this code: true_value'):
        sweep.sweep(grown, tampered, workers=1, progress=False, resume=True)
    assert len(list((tampered / 'runs').iterdir())) == 2       # only the checks ran


def test_the_report_tabulates_the_specs_other_metrics_too(tmp_path: Path) -> None:
    path = write_spec(tmp_path, base='configs/lecture_noise.yaml', engine='functions',
                      set=['benchmark.dim=4', 'benchmark.budget=12', 'optimiser.population=4',
                           'robots=2'], grid={'optimiser.algorithm': ['pso', 'pso_nr']}, seeds=3,
                      also=['estimate', 'overestimation'])
    out = tmp_path / 'out'
    sweep.sweep(sweep.load_spec(path), out, workers=1, progress=False)
    report.report(out)
    text = (out / 'report.md').read_text()
    for metric in ('true_value', 'estimate', 'overestimation'):
        assert f'## {metric} per configuration' in text
    assert text.count('## Pairwise comparisons') == 3 and '## Pairwise comparisons of estimate' in text


def test_run_keys_survive_a_key_added_to_the_schema(monkeypatch) -> None:
    from swarm_pso_node.learning import experiment
    exp = experiment.load(helpers.REPO_ROOT / 'configs' / 'smoke.yaml', ['robots=5'])
    before = sweep.run_key(exp)
    monkeypatch.setitem(experiment.PARAMETERS, 'later', {'knob': experiment.Param(1.5, 'new')})
    assert sweep.run_key(experiment.validate(exp)) == before
    assert sweep.run_key(experiment.validate({**exp, 'later': {'knob': 2.0}})) != before
    assert sweep.run_key(experiment.validate({**exp, 'robots': 6})) != before


def test_report_only_recomputes_claims_without_running(tmp_path: Path) -> None:
    from swarm_bringup import reproduce
    out = fake_sweep(tmp_path, {'pso': [0.4, 0.42, 0.41], 'ba': [0.30, 0.31, 0.29]})
    meta = json.loads((out / 'sweep.json').read_text())
    meta['spec'].update(claims=[], metric='final_mean', quick=False)
    meta.update(wall_time_s=90.0, workers=2, command='scripts/reproduce fixed')
    (out / 'sweep.json').write_text(json.dumps(meta))
    spec = tmp_path / 'fixed.yaml'
    spec.write_text(yaml.safe_dump({'base': 'configs/smoke.yaml', 'grid': {'optimiser.algorithm': ['pso', 'ba']},
                                    'seeds': 3, 'claims': [{'id': 'R', 'kind': 'ranking', 'text': 'pso > ba',
                                    'order': [{'optimiser.algorithm': 'pso'}, {'optimiser.algorithm': 'ba'}]}]}))
    reproduce.EXPERIMENTS, saved = tmp_path, reproduce.EXPERIMENTS
    try:
        rows = reproduce.reproduce('fixed', out, quick=False, engine=None, workers=1, use_ray=False,
                                   ray_address=None, resume=False, seeds=None, command='x',
                                   progress=False, report_only=True)
    finally:
        reproduce.EXPERIMENTS = saved
    assert [r['verdict'] for r in rows] == ['reproduced']
    text = (out / 'report.md').read_text()
    assert 'Command: `scripts/reproduce fixed`; sweep wall time 1.5 min on 2 worker(s).' in text
    assert len(list((out / 'runs').iterdir())) == 6                  # nothing ran


def test_diversity_figure_from_the_runs_summaries(tmp_path: Path) -> None:
    out = fake_sweep(tmp_path, {'pso': [0.4, 0.5], 'ga_nr': [0.3, 0.35]})
    for key in ('pso-1', 'pso-2', 'ga_nr-1'):
        rows = [{'iteration': i, 'euclidean': 2.0 + i, 'entropic': 4.0 - i} for i in range(3)]
        (out / 'runs' / key / 'summary.json').write_text(json.dumps({'diversity_per_iteration': rows}))
    _meta, results, source = report.load_results(out)
    assert source == 'runs'
    curves = report.diversity_curves(results, 'pbest_diversity')
    assert sorted(curves) == ['optimiser.algorithm=ga_nr', 'optimiser.algorithm=pso']
    np.testing.assert_allclose(curves['optimiser.algorithm=pso'][0][:, 0], [1.0, 1.5, 2.0])
    np.testing.assert_allclose(curves['optimiser.algorithm=pso'][0][:, 1], [1.0, 0.75, 0.5])
    report.report(out)
    assert (out / 'pbest_diversity.png').is_file()
    assert 'pbest_diversity.png' in (out / 'report.md').read_text()


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob('*')) if p.is_file()}


def test_report_only_on_a_copy_without_run_folders_gives_the_same_verdicts(tmp_path: Path,
                                                                           monkeypatch) -> None:
    import shutil
    from swarm_bringup import reproduce
    rng = np.random.default_rng(1)
    out = fake_sweep(tmp_path, {'pso': list(rng.normal(0.5, 0.05, 8)), 'ba': list(rng.normal(0.4, 0.05, 8))})
    spec = tmp_path / 'fixed.yaml'
    spec.write_text(yaml.safe_dump({'base': 'configs/smoke.yaml', 'grid': {'optimiser.algorithm': ['pso', 'ba']},
                                    'seeds': 8, 'claims': [
                                        {'id': 'R', 'kind': 'ranking', 'order': [{'optimiser.algorithm': 'pso'},
                                                                                 {'optimiser.algorithm': 'ba'}]},
                                        {'id': 'E', 'kind': 'compare', 'expect': 'equal', 'margin': 0.02,
                                         'a': {'optimiser.algorithm': 'pso'}, 'b': {'optimiser.algorithm': 'ba'}}]}))
    monkeypatch.setattr(reproduce, 'EXPERIMENTS', tmp_path)
    kw = dict(quick=False, engine=None, workers=1, use_ray=False, ray_address=None, resume=False,
              seeds=None, command='x', progress=False, report_only=True)
    rows = reproduce.reproduce('fixed', out, **kw)
    assert [r['verdict'] for r in rows] == ['reproduced', 'contradicted']
    assert (out / report.RUNS_FILE).is_file()                       # the complete per-run file
    copy = tmp_path / 'copy'
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns('runs'))
    inputs = {k: v for k, v in _snapshot(copy).items() if k in ('sweep.json', report.RUNS_FILE)}
    again = reproduce.reproduce('fixed', copy, **kw)
    assert (copy / 'claims.json').read_text() == (out / 'claims.json').read_text()
    assert [r['verdict'] for r in again] == [r['verdict'] for r in rows]
    assert {k: v for k, v in _snapshot(copy).items() if k in inputs} == inputs   # inputs untouched
    table = (out / 'report.md').read_text().split('## Published vs ours')[1].split('## ')[0]
    assert table in (copy / 'report.md').read_text()
    # scripts/report on a reproduction folder keeps its verdict table
    assert report_cli.main([str(copy)]) == 0
    assert '## Published vs ours' in (copy / 'report.md').read_text()
    assert (copy / 'claims.json').read_text() == (out / 'claims.json').read_text()
    # missing inputs: one line, nothing written
    (copy / report.RUNS_FILE).unlink()
    before = _snapshot(copy)
    with pytest.raises(ValueError, match='no runs') as err:
        reproduce.reproduce('fixed', copy, **kw)
    assert '\n' not in str(err.value)
    assert report_cli.main([str(copy)]) == 2
    assert _snapshot(copy) == before
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert report_cli.main([str(empty)]) == 2 and not list(empty.iterdir())


REPRODUCTIONS = sorted(p.parent.name for p in (helpers.REPO_ROOT / 'docs' / 'reproduction').glob('*/claims.json'))


def _same_rows(got: list[dict], committed: list[dict]) -> None:
    assert [r['id'] for r in got] == [r['id'] for r in committed]
    for g, c in zip(got, committed):
        assert set(g) == set(c), g['id']
        for k, v in c.items():
            if isinstance(v, float):
                assert g[k] == pytest.approx(v, rel=1e-9, abs=1e-12), (g['id'], k)
            else:
                assert g[k] == v, (g['id'], k)


@pytest.mark.parametrize('name', REPRODUCTIONS)
def test_committed_reproduction_verdicts_follow_from_its_files(name: str) -> None:
    """Its runs.jsonl and today's claim definitions give its committed claims.json, and it
    holds no path of the machine it ran on."""
    from swarm_bringup.reproduce import current_claims, evaluate_all
    folder = helpers.REPO_ROOT / 'docs' / 'reproduction' / name
    assert not (folder / 'runs').exists()
    meta, results, source = report.load_results(folder)
    assert source == report.RUNS_FILE
    claims, metric, _title = current_claims(meta)
    rows = evaluate_all(claims, results, metric, quick=bool(meta['spec'].get('quick')))
    _same_rows(json.loads(json.dumps(rows)), json.loads((folder / 'claims.json').read_text()))
    for f in ('sweep.json', 'report.md'):
        text = (folder / f).read_text()
        for root in ('/work/', '/tmp/', '/home/', '/root/', str(helpers.REPO_ROOT)):
            assert root not in text, (f, root)


CALIBRATIONS = sorted((helpers.REPO_ROOT / 'experiments' / 'calibration').glob('*.yaml'))


@pytest.mark.parametrize('path', CALIBRATIONS, ids=lambda p: p.stem)
def test_committed_calibration_folders_are_their_specs_runs(path: Path) -> None:
    """A calibration spec (no claims: what one modelling choice changes) and its committed
    folder: every run of the spec, finished, and no path of the machine it ran on."""
    spec = sweep.load_spec(path)
    assert not spec.get('claims')
    folder = helpers.REPO_ROOT / 'docs' / 'reproduction' / 'calibration' / path.stem
    meta, results, source = report.load_results(folder)
    assert source == report.RUNS_FILE and not (folder / 'runs').exists()
    assert sorted(r['key'] for r in results) == sorted(r.key for r in sweep.expand(spec))
    assert all(r['status'] == 'ok' for r in results)
    for f in ('sweep.json', 'report.md'):
        text = (folder / f).read_text()
        for root in ('/work/', '/tmp/', '/home/', '/root/', str(helpers.REPO_ROOT)):
            assert root not in text, (f, root)


@pytest.mark.slow
@pytest.mark.parametrize('name', REPRODUCTIONS)
def test_report_only_on_a_copy_of_a_committed_reproduction(tmp_path: Path, name: str) -> None:
    import shutil
    from swarm_bringup import reproduce
    folder = helpers.REPO_ROOT / 'docs' / 'reproduction' / name
    copy = tmp_path / name
    shutil.copytree(folder, copy)
    inputs = {k: v for k, v in _snapshot(copy).items() if k in ('sweep.json', report.RUNS_FILE)}
    reproduce.reproduce(name, copy, quick=False, engine=None, workers=1, use_ray=False,
                        ray_address=None, resume=False, seeds=None, command='x', progress=False,
                        report_only=True)
    _same_rows(json.loads((copy / 'claims.json').read_text()),
               json.loads((folder / 'claims.json').read_text()))
    assert (copy / 'report.md').read_text() == (folder / 'report.md').read_text()
    assert {k: v for k, v in _snapshot(copy).items() if k in inputs} == inputs
    (copy / report.RUNS_FILE).unlink()
    before = _snapshot(copy)
    with pytest.raises(ValueError, match='no runs'):
        reproduce.reproduce(name, copy, quick=False, engine=None, workers=1, use_ray=False,
                            ray_address=None, resume=False, seeds=None, command='x',
                            progress=False, report_only=True)
    assert _snapshot(copy) == before
