"""Verdicts of a paper's claims on our runs: reproduced, contradicted or inconclusive.

Rules (docs/reproduction/README.md, "How verdicts are computed"):

* A difference claim (``compare`` with ``expect: greater`` / ``less``, ``bound``) is
  **reproduced** when the paper's own test (``test: welch`` default, ``student``, ``mwu``:
  Mann-Whitney U) is significant, two-sided, in the claimed direction, and
  **contradicted** when it is significant in the opposite direction.
* A "no difference" claim (``expect: equal``, ``not_less``, ``not_greater``, and
  ``value``: a published mean) needs a ``margin`` (in the metric's units) declared in the
  claim. ``equal`` / ``value`` are reproduced by an equivalence test (TOST, Welch's t,
  statsmodels): the difference lies within +-margin; ``not_less`` (a >= b - margin) and
  ``not_greater`` (a <= b + margin) by the one-sided non-inferiority test. They are
  contradicted when the difference is significantly outside the margin. A p-value above
  alpha alone never reproduces anything.
* A ranking (``ranking``: best first) is reproduced when every adjacent pair is
  significant in the claimed direction (the claim's p-value is the largest of theirs: an
  intersection-union test), contradicted when one adjacent pair is significant the other
  way; the right order without significance is "inconclusive (same order)".
* ``fan_ranking`` (a cell of Fan et al. 2017's Table 2, 3 or 4): the three configurations
  in the published order with the published symbols; a ">>" pair must be significant in
  that direction, a ">" or "=" pair (Fan: p >= 0.05, "performs the same" / "better" but
  not significantly) must be equivalent within the margin.
* Holm's correction runs over the claims of one paper (one spec): over the p-values that
  would reproduce a claim, and separately over those that would contradict one.
* Otherwise **inconclusive**, with the number of runs per configuration that would decide
  the claim at the observed effect (80 % power at alpha / m, m the paper's claim count,
  which bounds Holm's threshold; Cohen's d with the pooled standard deviation;
  Mann-Whitney's count is the t-test's divided by its asymptotic relative efficiency
  3 / pi).
* ``spread``: the standard deviation of a vs b (``expect: greater`` / ``less``), by the
  Brown-Forsythe test (Levene's around the median), e.g. "GWO is more stable";
* ``drop``: a published relative drop 1 - mean(a) / mean(b) (e.g. "24 %") equivalent to
  ours within ``margin`` (delta-method standard error, two one-sided t-tests with
  Welch-Satterthwaite degrees of freedom).
* Quick runs (``--quick``) are never conclusive: their verdict says so and keeps what the
  numbers would give in ``would_be``.
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
from scipy import stats

POWER = 0.8
TESTS = ('welch', 'student', 'mwu')
EXPECT = {'greater': '>', 'less': '<', 'equal': '=', 'not_greater': '<=', 'not_less': '>='}
REPRODUCED, CONTRADICTED, INCONCLUSIVE = 'reproduced', 'contradicted', 'inconclusive'
SAME_ORDER = 'inconclusive (same order)'
QUICK = 'not conclusive (quick run)'
MANY = 10000                     # beyond this a run count is no practical answer
MWU_ARE = 3.0 / math.pi          # Mann-Whitney's efficiency relative to the t-test (normal data)


class ClaimError(ValueError):
    pass


# ------------------------------------------------------------------ tests
def _p(p: float) -> float:
    """A p-value; undefined (e.g. two constant samples) counts as no evidence."""
    return float(p) if np.isfinite(p) else 1.0


def difference_p(a: np.ndarray, b: np.ndarray, test: str = 'welch') -> float:
    """Two-sided p-value of a difference between a and b by the named test."""
    if test == 'welch':
        return _p(stats.ttest_ind(a, b, equal_var=False).pvalue)
    if test == 'student':
        return _p(stats.ttest_ind(a, b, equal_var=True).pvalue)
    if test == 'mwu':
        return _p(stats.mannwhitneyu(a, b, alternative='two-sided').pvalue)
    raise ClaimError(f'unknown test {test!r} (one of {", ".join(TESTS)})')


def shifted_p(a: np.ndarray, b: np.ndarray, value: float, alternative: str) -> float:
    """One-sided Welch p-value of H0: mean(a) - mean(b) = value against ``alternative``
    ('larger': the difference is above value, 'smaller': below)."""
    from statsmodels.stats.weightstats import ttest_ind
    return _p(ttest_ind(a, b, alternative=alternative, usevar='unequal', value=value)[1])


def tost(a: np.ndarray, b: np.ndarray, margin: float) -> float:
    """Welch TOST p-value of |mean(a) - mean(b)| < margin (statsmodels' ttost_ind)."""
    from statsmodels.stats.weightstats import ttost_ind
    return _p(ttost_ind(a, b, -margin, margin, usevar='unequal')[0])


def tost_1samp(x: np.ndarray, value: float, margin: float) -> float:
    """TOST p-value of |mean(x) - value| < margin (one sample)."""
    from statsmodels.stats.weightstats import DescrStatsW
    return _p(DescrStatsW(x).ttost_mean(value - margin, value + margin)[0])


def one_sample_p(x: np.ndarray, value: float, alternative: str) -> float:
    from statsmodels.stats.weightstats import DescrStatsW
    return _p(DescrStatsW(x).ttest_mean(value, alternative=alternative)[1])


def pooled_sd(a: np.ndarray, b: np.ndarray) -> float:
    return float(math.sqrt((a.var(ddof=1) + b.var(ddof=1)) / 2))


def runs_needed(effect: float, alpha: float, *, two_sample: bool = True,
                one_sided: bool = False, test: str = 'welch') -> int | None:
    """Runs per configuration for 80 % power at standardised effect ``effect`` (> 0): the
    smallest n whose t-test power (statsmodels) reaches it; None when no finite number
    would do (no effect)."""
    from statsmodels.stats.power import TTestIndPower, TTestPower
    if effect == math.inf:                   # no spread at all: the smallest sample decides
        return 2
    if not np.isfinite(effect) or effect <= 1e-9:
        return None
    solver = TTestIndPower() if two_sample else TTestPower()
    alternative = 'larger' if one_sided else 'two-sided'

    size = 'nobs1' if two_sample else 'nobs'

    def power(n: int) -> float:
        return float(solver.power(effect_size=effect, alpha=alpha, alternative=alternative,
                                  **{size: n}))
    # (statsmodels' solve_power fails to converge for large effects at tiny n; the power
    # is increasing in n, so bisect it directly)
    low, high = 2, 2
    while power(high) < POWER:
        low, high = high, high * 2
        if high > 10 * MANY:
            return high
    if power(low) >= POWER:
        high = low
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if power(mid) < POWER else (low, mid)
    n = high
    if test == 'mwu':
        n = math.ceil(n / MWU_ARE)
    return max(2, n)


def holm(pvalues: list[float]) -> list[float]:
    """Holm's step-down adjustment: p_(i) * (m - i), kept monotone, capped at 1."""
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    adjusted = [1.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


# ------------------------------------------------------------------ claims
Select = Callable[[dict[str, Any], str], np.ndarray]


def _margin(claim: dict[str, Any]) -> float:
    if 'margin' not in claim:
        raise ClaimError(f"claim {claim.get('id')!r}: a {claim.get('expect') or claim.get('kind')} "
                         'claim needs a margin (the largest difference that counts as none)')
    m = float(claim['margin'])
    if not m > 0:
        raise ClaimError(f"claim {claim.get('id')!r}: margin must be > 0, got {m}")
    return m


def _test(claim: dict[str, Any]) -> str:
    test = claim.get('test', 'welch')
    if test not in TESTS:
        raise ClaimError(f"claim {claim.get('id')!r}: test must be one of {', '.join(TESTS)}")
    return test


def _pair(a: np.ndarray, b: np.ndarray, direction: int, test: str) -> dict[str, Any]:
    """A difference a - b claimed of sign ``direction`` (+1 / -1)."""
    p = difference_p(a, b, test)
    diff = float(a.mean() - b.mean())
    right = np.sign(diff) == direction
    sd = pooled_sd(a, b)
    return {'p': p, 'diff': diff, 'support': p if right else 1.0,
            'contra': p if np.sign(diff) == -direction else 1.0,
            'effect': abs(diff) / sd if sd > 0 else (math.inf if diff else 0.0),
            'right': bool(right)}


def _equality(a: np.ndarray, b: np.ndarray, expect: str, margin: float) -> dict[str, Any]:
    """p-values that reproduce / contradict an equality-type claim on a - b."""
    diff = float(a.mean() - b.mean())
    sd = pooled_sd(a, b)
    if expect == 'equal':
        support = tost(a, b, margin)
        contra = min(shifted_p(a, b, margin, 'larger'), shifted_p(a, b, -margin, 'smaller'))
        room = margin - abs(diff)            # > 0: inside the margin
    elif expect == 'not_less':               # a >= b - margin
        support = shifted_p(a, b, -margin, 'larger')
        contra = shifted_p(a, b, -margin, 'smaller')
        room = diff + margin
    else:                                     # not_greater: a <= b + margin
        support = shifted_p(a, b, margin, 'smaller')
        contra = shifted_p(a, b, margin, 'larger')
        room = margin - diff
    return {'diff': diff, 'support': support, 'contra': contra,
            'effect': abs(room) / sd if sd > 0 else math.inf, 'inside': room > 0}


def _ours(x: np.ndarray) -> str:
    from .report import describe
    d = describe(x)
    return f"{d['mean']:.3f} [{d['ci_low']:.3f}, {d['ci_high']:.3f}] (n={d['n']})"


def _name(where: dict[str, Any]) -> str:
    return ', '.join(f'{k}={v}' for k, v in where.items())


def _short(selections: list[dict[str, Any]]) -> list[str]:
    """Names of selections by what tells them apart (e.g. just the algorithm)."""
    every = list(dict.fromkeys(k for w in selections for k in w))
    keys = [k for k in every if len({str(w.get(k)) for w in selections}) > 1]
    return [', '.join(str(w[k]) for k in keys if k in w) or _name(w) for w in selections]


def fan_symbol(p: float) -> str:
    """Fan et al. 2017's rule: ">>" p < 0.05, ">" 0.05 <= p <= 0.90, "=" p > 0.90."""
    return '>>' if p < 0.05 else '>' if p <= 0.90 else '='


KINDS = {'compare': ('a', 'b', 'expect'), 'value': ('select', 'published'),
         'bound': ('select', 'than', 'expect'), 'ranking': ('order',),
         'fan_ranking': ('order', 'symbols'), 'spread': ('a', 'b', 'expect'),
         'drop': ('a', 'b', 'published')}


def check(claim: dict[str, Any]) -> None:
    """ClaimError (one line) for a claim that cannot be judged, before any run."""
    cid = claim.get('id')
    kind = claim.get('kind')
    if kind not in KINDS:
        raise ClaimError(f"claim {cid!r}: unknown kind {kind!r} ({', '.join(KINDS)})")
    missing = [k for k in KINDS[kind] if k not in claim]
    if missing:
        raise ClaimError(f"claim {cid!r}: a {kind} claim needs {', '.join(missing)}")
    _test(claim)
    expect = claim.get('expect')
    if kind == 'compare' and expect not in EXPECT:
        raise ClaimError(f"claim {cid!r}: expect must be one of {', '.join(EXPECT)}")
    if kind in ('bound', 'spread') and expect not in ('greater', 'less'):
        raise ClaimError(f"claim {cid!r}: a {kind} expects greater or less")
    if kind == 'fan_ranking' and (len(claim['order']) != 3 or len(claim['symbols']) != 3
                                  or not set(claim['symbols']) <= {'>>', '>', '='}):
        raise ClaimError(f"claim {cid!r}: a fan_ranking has 3 configurations and 3 symbols "
                         '(>>, >, =)')
    if kind == 'ranking' and len(claim['order']) < 2:
        raise ClaimError(f"claim {cid!r}: a ranking orders at least 2 configurations")
    if (kind in ('value', 'drop') or expect in ('equal', 'not_less', 'not_greater')
            or (kind == 'fan_ranking' and set(claim['symbols']) - {'>>'})):
        _margin(claim)


def measure(claim: dict[str, Any], select: Select, metric: str) -> dict[str, Any]:
    """One claim's evidence before the correction: what was published, what we measured,
    ``support`` / ``contra`` (raw p-values that would reproduce / contradict it) and
    ``need`` (alpha -> runs per configuration that would decide it)."""
    check(claim)
    kind = claim.get('kind')
    metric = claim.get('metric', metric)
    row: dict[str, Any] = {'id': claim.get('id', ''), 'claim': claim.get('text', ''),
                           'kind': kind, 'source': claim.get('source', ''),
                           'quote': claim.get('quote', ''), 'metric': metric}
    test = _test(claim)

    def few(*xs: np.ndarray) -> bool:
        row['runs'] = min(x.size for x in xs)       # the smallest sample of the claim
        small = [x.size for x in xs if x.size < 2]
        if small:
            row['why'] = ('no runs of a configuration it selects' if 0 in small
                          else 'a configuration it selects has 1 run')
        return bool(small)
    if kind == 'compare':
        expect = claim.get('expect')
        if expect not in EXPECT:
            raise ClaimError(f"claim {row['id']!r}: expect must be one of {', '.join(EXPECT)}")
        a, b = select(claim['a'], metric), select(claim['b'], metric)
        name_a, name_b = _short([claim['a'], claim['b']])
        row['published'] = f'{name_a} {EXPECT[expect]} {name_b}'
        if few(a, b):
            return {**row, 'ours': row['why']}
        if expect in ('greater', 'less'):
            e = _pair(a, b, 1 if expect == 'greater' else -1, test)
            row.update(ours=f"{_ours(a)} vs {_ours(b)}; {test} p = {e['p']:.3g}", p=e['p'],
                       test=test, need=lambda al, e=e: runs_needed(e['effect'], al, test=test))
        else:
            m = _margin(claim)
            e = _equality(a, b, expect, m)
            row['published'] += f' (margin {m:g})'
            row.update(ours=f"{_ours(a)} vs {_ours(b)}; diff {e['diff']:+.3f}, "
                       f"{'TOST' if expect == 'equal' else 'non-inferiority'} p = {e['support']:.3g}",
                       margin=m, test='welch TOST',
                       need=lambda al, e=e: runs_needed(e['effect'], al, one_sided=True))
        row.update(support=e['support'], contra=e['contra'], diff=e['diff'])
    elif kind == 'value':
        x = select(claim['select'], metric)
        published = float(claim['published'])
        m = _margin(claim)
        row['published'] = f"{published:g} +- {m:g} ({_name(claim['select'])})"
        if few(x):
            return {**row, 'ours': row['why']}
        sd = float(x.std(ddof=1))
        room = m - abs(float(x.mean()) - published)
        support = tost_1samp(x, published, m)
        contra = min(one_sample_p(x, published + m, 'larger'),
                     one_sample_p(x, published - m, 'smaller'))
        row.update(ours=f'{_ours(x)}; TOST p = {support:.3g}', support=support, contra=contra,
                   margin=m, test='one-sample TOST', mean=float(x.mean()),
                   need=lambda al: runs_needed(abs(room) / sd if sd > 0 else math.inf, al,
                                               two_sample=False, one_sided=True))
    elif kind == 'bound':
        x = select(claim['select'], metric)
        than, expect = float(claim['than']), claim.get('expect')
        if expect not in ('greater', 'less'):
            raise ClaimError(f"claim {row['id']!r}: a bound expects greater or less")
        row['published'] = f"{_name(claim['select'])}: {metric} {EXPECT[expect]} {than:g}"
        if few(x):
            return {**row, 'ours': row['why']}
        p = _p(stats.ttest_1samp(x, than).pvalue)
        diff = float(x.mean()) - than
        direction = 1 if expect == 'greater' else -1
        sd = float(x.std(ddof=1))
        row.update(ours=f'{_ours(x)}; t-test p = {p:.3g}', p=p, test='one-sample t',
                   support=p if np.sign(diff) == direction else 1.0,
                   contra=p if np.sign(diff) == -direction else 1.0,
                   need=lambda al: runs_needed(abs(diff) / sd if sd > 0 else math.inf, al,
                                               two_sample=False))
    elif kind == 'ranking':
        data = [select(where, metric) for where in claim['order']]
        names = _short(claim['order'])
        row['published'] = ' > '.join(names)
        if few(*data):
            return {**row, 'ours': row['why']}
        pairs = [_pair(x, y, 1, test) for x, y in zip(data, data[1:])]
        row.update(ours=', '.join(f'{n} {x.mean():.3f}' for n, x in zip(names, data))
                   + '; adjacent ' + test + ' p = ' + ', '.join(f"{e['p']:.3g}" for e in pairs),
                   test=test, same_order=all(e['right'] for e in pairs),
                   support=max(e['support'] for e in pairs),
                   contra=min(e['contra'] for e in pairs),
                   need=lambda al: _ranking_need(pairs, al, test))
    elif kind == 'fan_ranking':
        data = [select(where, metric) for where in claim['order']]
        names = _short(claim['order'])
        symbols = list(claim['symbols'])
        fmt = lambda order, sym: (f'#1 {order[0]} ({sym[0]}, {sym[1]}), #2 {order[1]} '  # noqa: E731
                                  f'({sym[2]}), #3 {order[2]}')
        row['published'] = fmt(names, symbols)
        if few(*data):
            return {**row, 'ours': row['why']}
        m = _margin(claim) if any(s != '>>' for s in symbols) else None
        parts = []
        for (i, j), sym in zip(((0, 1), (0, 2), (1, 2)), symbols):
            if sym == '>>':
                e = _pair(data[i], data[j], 1, test)
                parts.append({**e, 'decide': lambda al, e=e: runs_needed(e['effect'], al, test=test)})
            else:
                e = _equality(data[i], data[j], 'equal', m)
                parts.append({**e, 'right': e['inside'],
                              'decide': lambda al, e=e: runs_needed(e['effect'], al, one_sided=True)})
        ranked = sorted(range(3), key=lambda k: -data[k].mean())
        ours_sym = [fan_symbol(difference_p(data[ranked[a]], data[ranked[b]], test))
                    for a, b in ((0, 1), (0, 2), (1, 2))]
        row.update(ours=fmt([names[k] for k in ranked], ours_sym) + ' (means '
                   + ', '.join(f'{data[k].mean():.3f}' for k in ranked) + ')',
                   test=test, margin=m, same_order=ranked == [0, 1, 2],
                   support=max(e['support'] for e in parts),
                   contra=min(e['contra'] for e in parts),
                   need=lambda al: _worst(parts, al))
    elif kind == 'spread':
        a, b = select(claim['a'], metric), select(claim['b'], metric)
        name_a, name_b = _short([claim['a'], claim['b']])
        expect = claim['expect']
        row['published'] = f'SD {name_a} {EXPECT[expect]} SD {name_b}'
        if few(a, b):
            return {**row, 'ours': row['why']}
        sa, sb = float(a.std(ddof=1)), float(b.std(ddof=1))
        p = _p(stats.levene(a, b, center='median').pvalue)        # Brown-Forsythe
        direction = 1 if expect == 'greater' else -1
        log_ratio = (math.log(sa / sb) if sa > 0 and sb > 0 else 0.0 if sa == sb
                     else math.copysign(math.inf, sa - sb))
        row.update(ours=f'SD {sa:.3f} (n={a.size}) vs {sb:.3f} (n={b.size}); '
                   f'Brown-Forsythe p = {p:.3g}', p=p, test='brown-forsythe',
                   support=p if np.sign(log_ratio) == direction else 1.0,
                   contra=p if np.sign(log_ratio) == -direction else 1.0,
                   need=lambda al: _spread_need(log_ratio, al))
    elif kind == 'drop':
        # relative drop 1 - mean(a) / mean(b) (e.g. "24 %" from simulation b to reality a),
        # its standard error by the delta method, tested as a mean within the margin
        a, b = select(claim['a'], metric), select(claim['b'], metric)
        published, m = float(claim['published']), _margin(claim)
        name_a, name_b = _short([claim['a'], claim['b']])
        row['published'] = f'1 - {name_a} / {name_b} = {published:.0%} +- {m:.0%}'
        if few(a, b) or b.mean() == 0:
            return {**row, 'ours': row['why']}
        r = float(a.mean() / b.mean())
        parts = [r * r * x.var(ddof=1) / x.size / x.mean() ** 2 for x in (a, b)]
        se = math.sqrt(sum(parts))
        drop = 1.0 - r
        # Student's t with Welch-Satterthwaite degrees of freedom over the two parts of the
        # delta-method variance: a normal z would be anti-conservative with a few runs
        if se > 0:
            df = sum(parts) ** 2 / sum(v * v / (x.size - 1) for v, x in zip(parts, (a, b)))
            z = stats.t(df)
            support = max(z.sf((drop - (published - m)) / se), z.cdf((drop - (published + m)) / se))
            contra = min(z.sf((drop - (published + m)) / se), z.cdf((drop - (published - m)) / se))
        else:                       # no spread at all: the drop is exact
            inside = abs(drop - published) < m
            support, contra = (0.0, 1.0) if inside else (1.0, 0.0)
        room = m - abs(drop - published)
        n0 = min(a.size, b.size)
        row.update(ours=f'{drop:.1%} (SE {se:.1%}; {name_a} {a.mean():.3f}, {name_b} {b.mean():.3f}, '
                   f'n={a.size}, {b.size}); TOST p = {support:.3g}', support=support,
                   contra=contra, margin=m, test='delta-method TOST', drop=drop,
                   need=lambda al: _drop_need(room, se, n0, al))
    return row


def _spread_need(log_ratio: float, alpha: float) -> int | None:
    """Runs per configuration for 80 % power to tell the SDs apart: ln(s_a^2 / s_b^2) is about
    normal with variance 2 / (n - 1) per sample."""
    if abs(log_ratio) < 1e-9:
        return None
    if math.isinf(log_ratio):                # one sample has no spread at all
        return 2
    zsum = stats.norm.ppf(1 - alpha / 2) + stats.norm.ppf(POWER)
    return max(2, math.ceil(4 * zsum ** 2 / (2 * log_ratio) ** 2 + 1))


def _drop_need(room: float, se: float, n: int, alpha: float) -> int | None:
    """The standard error shrinks as 1 / sqrt(n): runs for a one-sided z-test of |room|."""
    if abs(room) < 1e-9 or se <= 0:
        return None
    zsum = stats.norm.ppf(1 - alpha) + stats.norm.ppf(POWER)
    return max(2, math.ceil(n * (zsum * se / abs(room)) ** 2))


def _ranking_need(pairs: list[dict[str, Any]], alpha: float, test: str) -> int | None:
    wrong = [e for e in pairs if not e['right']]
    if wrong:           # the order is off: runs to show one pair the other way
        ns = [runs_needed(e['effect'], alpha, test=test) for e in wrong]
        ns = [n for n in ns if n is not None]
        return min(ns) if ns else None
    ns = [runs_needed(e['effect'], alpha, test=test) for e in pairs]
    return None if None in ns else max(ns)


def _worst(parts: list[dict[str, Any]], alpha: float) -> int | None:
    wrong = [p for p in parts if not p['right']]
    if wrong:
        ns = [n for n in (p['decide'](alpha) for p in wrong) if n is not None]
        return min(ns) if ns else None
    ns = [p['decide'](alpha) for p in parts]
    return None if None in ns else max(ns)


def decide(rows: list[dict[str, Any]], alpha: float = 0.05, quick: bool = False) -> list[dict[str, Any]]:
    """Holm over the paper's claims, then each claim's verdict (rows are updated)."""
    tested = [r for r in rows if 'support' in r]
    for key in ('support', 'contra'):
        for r, adj in zip(tested, holm([r[key] for r in tested])):
            r[key + '_holm'] = adj
    m = max(1, len(tested))
    for r in rows:
        need = r.pop('need', None)
        if 'support' not in r:
            r['verdict'] = 'not evaluated'
            continue
        if r['support_holm'] < alpha:
            verdict = REPRODUCED
        elif r['contra_holm'] < alpha:
            verdict = CONTRADICTED
        else:
            verdict = SAME_ORDER if r.get('same_order') else INCONCLUSIVE
            n = need(alpha / m) if need else None
            if n is not None:         # at least one run more than it has (it was not enough)
                n = max(n, r.get('runs', 0) + 1)
            r['runs_needed'] = n
            verdict += (' (no effect: no number of runs decides it)' if n is None
                        else f' (over {MANY} runs per configuration would be needed)' if n > MANY
                        else f' (~{n} runs per configuration would decide it)')
        if quick:
            r['would_be'] = verdict
            verdict = QUICK
        r['verdict'] = verdict
    return rows


def counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    """Verdicts per class: reproduced / contradicted / inconclusive (/ not evaluated, quick)."""
    out = {REPRODUCED: 0, CONTRADICTED: 0, INCONCLUSIVE: 0}
    for r in rows:
        v = r['verdict']
        key = next((k for k in (REPRODUCED, CONTRADICTED, INCONCLUSIVE) if v.startswith(k)), v)
        out[key] = out.get(key, 0) + 1
    return out
