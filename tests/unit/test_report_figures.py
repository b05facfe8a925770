"""The report's figures read at a glance (texts of the axes on fixed records, not pixels):
small multiples, one panel per configuration with its own 95 % band; one y scale where
panels are compared; linear axes unless the values span decades, and then said; which
way is better on every metric axis, from the one table (report.BETTER); titles that say
what is shown and the n behind it."""
from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use('Agg')

from swarm_bringup import report  # noqa: E402


ALGOS = ('pso', 'ga', 'gwo')


def _results(functions: bool = False, seeds: int = 3, robot_counts=(2, 4, 8)) -> list[dict]:
    """Three algorithms x robot counts (9 configurations: panels of the algorithms, lines
    of the robot counts), ``seeds`` runs each, 5-iteration curves."""
    out = []
    for algo in ALGOS:
        for robots in robot_counts:
            for seed in range(seeds):
                rng = np.random.default_rng(seed + 10 * robots + ALGOS.index(algo))
                if functions:   # a minimisation over decades
                    best = list(10.0 ** -np.linspace(1, 4, 5) * (1 + 0.1 * rng.random(5)))
                    curve = [{'iteration': i, 'best': b, 'evaluations_per_particle': 10 * (i + 1)}
                             for i, b in enumerate(best)]
                    metrics = {'true_value': best[-1] * 10.0 ** (-1.5 * ALGOS.index(algo))}
                else:
                    best = list(np.linspace(0.2, 0.6, 5) / robots + 0.01 * rng.random(5))
                    curve = [{'iteration': i, 'best': b} for i, b in enumerate(best)]
                    metrics = {'final_mean': best[-1] - 0.01}
                div = [{'euclidean': 2.0 - 0.1 * i, 'entropic': 1.0 + 0.05 * i} for i in range(5)]
                out.append({'key': f'{algo}{robots}{seed}',
                            'config': {'optimiser.algorithm': algo, 'robots': robots},
                            'seed': seed, 'status': 'ok', 'metrics': metrics, 'curve': curve,
                            'population_diversity': div})
    return out


def _flat(text: str) -> str:
    """A label as read (the figures wrap long labels)."""
    return ' '.join(text.split())


def _panels(fig) -> list:
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_title()]


def _row_text(ax) -> str:
    return ' '.join(t.get_text() for t in ax.texts)


def test_every_metric_says_which_way_is_better() -> None:
    assert set(report.BETTER) == set(report.ALL_METRICS)
    for metric in report.ALL_METRICS:
        text = report.axis_label(metric)
        assert metric in text and 'better' in text, text
    assert report.axis_label('final_mean').endswith('(higher is better)')
    assert report.axis_label('true_value', log=True).endswith('(lower is better, log scale)')
    assert 'neither is better' in report.axis_label('mean_neighbours')
    with pytest.raises(KeyError):
        report.axis_label('no_such_metric')


def test_learning_curves_are_small_multiples_on_one_scale_per_row() -> None:
    import matplotlib.pyplot as plt
    fig = report.curves_figure(_results(), 'demo')
    try:
        axes = _panels(fig)
        assert len(axes) == 9                        # one panel per configuration
        for ax in axes:
            assert len(ax.collections) == 1          # its own band, no other's
            assert len(ax.lines) == 3                # its mean, the row's others in grey
            assert ax.get_yscale() == 'linear'
        assert sorted(ax.get_title() for ax in axes) == sorted(
            f'{r} (n=3)' for r in (2, 4, 8) for _ in ALGOS)
        # The rows are the algorithms (labelled once, beside the row); a row's panels
        # share one y scale: they are the ones compared.
        rows: dict[int, list] = {}
        for ax in axes:
            rows.setdefault(ax.get_subplotspec().rowspan.start, []).append(ax)
        assert len(rows) == 3
        for members in rows.values():
            assert len({ax.get_ylim() for ax in members}) == 1
        assert sorted(_row_text(ax) for ax in axes if ax.texts) == [
            f'algorithm={a}' for a in sorted(ALGOS)]
        title = fig._suptitle.get_text()
        assert title.startswith('demo\n') and 'best personal-best estimate' in title
        assert '95 % confidence band' in title and 'n = 3 runs each' in title
        assert _flat(fig._supylabel.get_text()).endswith('(higher is better)')
        assert fig._supxlabel.get_text() == 'iteration'
    finally:
        plt.close(fig)


def test_few_configurations_wrap_into_one_grid_on_one_scale() -> None:
    import matplotlib.pyplot as plt
    fig = report.curves_figure(_results(robot_counts=(2,), seeds=1)[:2], 'two')
    try:
        axes = _panels(fig)
        assert len(axes) == 2 and len({ax.get_ylim() for ax in axes}) == 1
        assert [ax.get_title() for ax in axes] == ['optimiser.algorithm=pso, robots=2 (n=1)',
                                                   'optimiser.algorithm=ga, robots=2 (n=1)']
        assert 'n = 1 runs each' in fig._suptitle.get_text()
    finally:
        plt.close(fig)


def test_a_log_axis_only_where_the_values_span_decades_and_then_labelled() -> None:
    import matplotlib.pyplot as plt
    fig = report.curves_figure(_results(functions=True), 'fn', functions=True)
    try:
        assert all(ax.get_yscale() == 'log' for ax in _panels(fig))
        assert _flat(fig._supylabel.get_text()).endswith('(lower is better, log scale)')
        assert fig._supxlabel.get_text() == 'evaluations per particle'
    finally:
        plt.close(fig)


def test_box_plot_shares_one_scale_says_better_and_the_n_of_each_box() -> None:
    import matplotlib.pyplot as plt
    results = _results(seeds=4)
    data = report.groups(results, 'final_mean')
    configs = {report.label(r['config']): r['config'] for r in results}
    fig = report.box_figure(data, configs, 'final_mean', 'demo')
    try:
        axes = [ax for ax in fig.axes if ax.get_visible()]
        assert len(axes) == 3 and len({ax.get_ylim() for ax in axes}) == 1
        assert all(ax.get_yscale() == 'linear' for ax in axes)
        ticks = [t.get_text() for ax in axes for t in ax.get_xticklabels()]
        assert sorted(ticks) == sorted(f'{r}\nn=4' for r in (2, 4, 8) for _ in ALGOS)
        assert _flat(fig._supylabel.get_text()) == 'final-test fitness F: final_mean (higher is better)'
        assert fig._supxlabel.get_text() == 'robots'
        title = fig._suptitle.get_text()
        assert title.startswith('demo\nfinal_mean per configuration') and 'n = 4 runs each' in title
    finally:
        plt.close(fig)


def test_box_plot_of_values_over_decades_is_log_and_says_so() -> None:
    import matplotlib.pyplot as plt
    results = _results(functions=True)
    data = report.groups(results, 'true_value')
    configs = {report.label(r['config']): r['config'] for r in results}
    fig = report.box_figure(data, configs, 'true_value', 'fn')
    try:
        assert all(ax.get_yscale() == 'log' for ax in fig.axes if ax.get_visible())
        assert _flat(fig._supylabel.get_text()).endswith('(lower is better, log scale)')
    finally:
        plt.close(fig)


def test_diversity_rows_per_kind_with_a_band_per_panel() -> None:
    import matplotlib.pyplot as plt
    results = _results()
    curves = report.diversity_curves(results)
    configs = {report.label(r['config']): r['config'] for r in results}
    fig = report.diversity_figure(curves, configs, 'demo: diversity')
    try:
        axes = _panels(fig)
        assert len(axes) == 18                       # 9 configurations x 2 kinds
        assert all(len(ax.collections) == 1 for ax in axes)
        rows = sorted(_row_text(ax) for ax in axes if ax.texts)
        assert [r.split(':')[0] for r in rows] == ['Euclidean'] * 3 + ['entropic'] * 3
        assert 'neither is better' in _flat(fig._supylabel.get_text())
        assert 'n = 3 runs each' in fig._suptitle.get_text()
    finally:
        plt.close(fig)


def test_the_figures_are_written(tmp_path) -> None:
    results = _results()
    report.plot_curves(results, tmp_path / 'c.png', 'demo')
    data = report.groups(results, 'final_mean')
    configs = {report.label(r['config']): r['config'] for r in results}
    report.plot_box(data, configs, tmp_path / 'b.png', 'final_mean', 'demo')
    assert (tmp_path / 'c.png').stat().st_size > 1000 and (tmp_path / 'b.png').stat().st_size > 1000
