"""The batch engine agrees with the PyBullet arena (issue 8 targets).

The full cross-check (python -m sim_bridge.crosscheck) is slow: it runs behind
``scripts/test.sh --full``. The default suite checks the statistics on fixed samples.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import helpers
from sim_bridge.crosscheck import TARGET_DIFF, TARGET_SPEARMAN, TARGET_TRANSFER, compare, crosscheck
from swarm_pso_node.learning import experiment


def test_compare_reports_the_welch_interval() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.3, 0.05, 100), rng.normal(0.28, 0.05, 120)
    row = compare(list(a), list(b))
    welch = stats.ttest_ind(a, b, equal_var=False)
    ci = welch.confidence_interval(0.95)
    assert row['diff'] == pytest.approx(a.mean() - b.mean())
    assert (row['ci_low'], row['ci_high']) == pytest.approx((ci.low, ci.high))
    assert row['welch_p'] == pytest.approx(welch.pvalue)


@pytest.mark.slow
def test_batch_engine_agrees_with_pybullet() -> None:
    exp = experiment.load(helpers.REPO_ROOT / 'configs' / 'dimario_table2.yaml')
    result = crosscheck(exp, runs=100, learned=None, transfer_seeds=4, log=lambda *a, **k: None)
    for name, row in result['classes'].items():
        assert abs(row['diff']) <= TARGET_DIFF, (name, row)
    assert result['spearman_random'] >= TARGET_SPEARMAN
    assert result['transfer']['kept_of_means'] >= TARGET_TRANSFER
