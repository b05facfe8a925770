"""The experiment schema: every key's type, default, range and meaning, and the rules
between keys (docs/configuration.md is generated from it).

A leaf: it imports nothing of the project, so every module can read it (the optimisers,
the learner, the arena, the ROS parameter layer, the launcher) without an import cycle.
The modules that implement a choice (the optimiser registry, the controller kinds, the
tasks, the lies, the benchmark functions) take its names from here. A config dataclass
declares the key of each of its fields with ``key(...)`` and ``check_fields`` applies
this table's rule to them; ``experiment`` is the door from a dict to those dataclasses.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

# The names of the choices (their implementations check that they match: tests/unit).
ALGORITHMS = ('ba', 'ga_nr', 'gwo', 'pso', 'pso_nr', 'pso_ocba', 'pso_ocba_central', 'pso_rep')
# Algorithms whose social attractors can wait for confirmation (optimisers/pso.py).
CONFIRM_ALGORITHMS = ('pso', 'pso_nr', 'pso_rep', 'pso_ocba', 'pso_ocba_central')
NEIGHBOURHOODS = ('ring', 'global', 'closest_k', 'radius')
VELOCITY_FORMS = ('standard', 'pugh')
BA_ATTRACTIONS = ('toward', 'printed')
CONTROLLER_KINDS = ('recurrent', 'fan2017', 'aggregation')
TASKS = ('obstacle_avoidance', 'aggregation')
LIES = ('inflate', 'poison')
BENCHMARKS = ('sphere', 'rosenbrock', 'rastrigin', 'griewank')
# Plug-ins (learning/plugins.py loads and checks them): a value of these keys that is not
# one of the built-in choices is an import path 'package.module:Class' or the name of an
# entry point of the key's group (Python packaging metadata).
PLUGIN_GROUPS = {'learning.task': 'swarm_learning.tasks',
                 'controller.kind': 'swarm_learning.controllers',
                 'optimiser.algorithm': 'swarm_learning.optimisers'}


def is_plugin_name(value: str) -> bool:
    """True for an import path ('pkg.mod:Class'); entry point names are told apart by
    ``registered_plugins``."""
    return ':' in value


def registered_plugins(group: str) -> tuple[str, ...]:
    """The entry point names installed under ``group`` (stdlib metadata: no project import)."""
    from importlib.metadata import entry_points
    return tuple(sorted(ep.name for ep in entry_points(group=group)))


@dataclass(frozen=True)
class Param:
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    nullable: bool = False
    plugin_group: str | None = None     # also takes a plug-in (PLUGIN_GROUPS) beside the choices

    def check(self, name: str, value: Any) -> Any:
        """Return the value coerced to the parameter's type, or raise ValueError."""
        if value is None:
            if self.nullable:
                return None
            raise ValueError(f'{name}: a value is required')
        kind = type(self.default) if self.default is not None else float
        try:
            if kind is list:
                # A list of non-negative integers (robot indices), e.g. faults.liars.
                if isinstance(value, (str, bytes, dict)) or not hasattr(value, '__iter__'):
                    raise TypeError
                items = list(value)
                if any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in items):
                    raise ValueError(f'{name}: expected a list of robot indices, got {value!r}')
                v = sorted(set(items))
                if len(v) != len(items):
                    raise ValueError(f'{name}: repeated index in {value!r}')
                return v
            if kind is bool:
                if not isinstance(value, bool):
                    raise TypeError
                v = value
            elif kind is int:
                if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                    raise TypeError
                v = int(value)
            elif kind is float:
                if isinstance(value, bool):
                    raise TypeError
                v = float(value)
                if not math.isfinite(v):
                    raise ValueError(f'{name}: must be finite, got {value!r}')
            else:
                if not isinstance(value, str):
                    raise TypeError
                v = value
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ValueError) and str(exc).startswith(name):
                raise
            what = 'a list of robot indices' if kind is list else kind.__name__
            raise ValueError(f'{name}: expected {what}, got {value!r}') from None
        if self.choices is not None and v not in self.choices:
            if self.plugin_group is not None:
                if is_plugin_name(v) or v in registered_plugins(self.plugin_group):
                    return v            # loaded and checked by learning/plugins.py
                raise ValueError(f'{name}: must be one of {list(self.choices)}, an import path '
                                 f"'package.module:Class' or an entry point of "
                                 f'{self.plugin_group}, got {v!r}')
            raise ValueError(f'{name}: must be one of {list(self.choices)}, got {v!r}')
        if self.low is not None and v < self.low:
            raise ValueError(f'{name}: must be >= {self.low}, got {v!r}')
        if self.high is not None and v > self.high:
            raise ValueError(f'{name}: must be <= {self.high}, got {v!r}')
        return v


PARAMETERS: dict[str, dict[str, Param]] = {
    '': {
        'robots': Param(4, 'number of robots in the swarm (ros and inprocess: up to a few tens)', 1, 1000),
        'seed': Param(1, 'run seed; every robot and the arena derive their generators from it', 0, 2**31 - 1),
        'world': Param('sim', 'sim: PyBullet bridge; hardware: one hw_bridge per robot',
                       choices=('sim', 'hardware')),
        'auth': Param(True, 'ros engine: authenticate /swarm/pbest, status and cmd_vel with '
                      'per-process keys (the launcher writes keys/<owner>.keys into the run '
                      'folder; swarm_pso_node/keyring.py, auth.py); false (auth: off) only when '
                      'asked for'),
        'max_clock_skew_s': Param(30.0, 'auth: the clock skew allowed between hosts (s); a signed '
                                  'seq (the sender\'s wall clock) further ahead of the '
                                  "receiver's clock is dropped and counted (*_ahead)", 0.001, 3600.0),
    },
    'arena': {
        'profile': Param('khepera3', 'robot profile name or YAML path'),
        'side': Param(1.0, 'square arena side (m)', 0.4, 20.0),
        'control_period': Param(0.128, 'control period (s)', 0.001, 1.0),
        'substeps': Param(8, 'physics substeps per control period', 1, 100),
        'sensor_noise': Param(None, 'IR noise std (null: profile default)', 0.0, 1.0, nullable=True),
        'wheel_slip': Param(None, 'relative wheel slip std (null: profile default)', 0.0, 1.0, nullable=True),
        'heterogeneity': Param('none', 'sensor heterogeneity (Pugh 2009)',
                               choices=('none', 'offset', 'scale')),
        'heterogeneity_sigma': Param(0.0, 'std of the per-sensor offset or scale', 0.0, 1.0),
        'scatter_s': Param(0.0, 're-place all robots at random every this many s, and start '
                           'every evaluation on such an instant (0: never; Pugh 2006 Sec. 6.1: '
                           'before every run)', 0.0, 3600.0),
    },
    'bridge': {
        'mode': Param('lockstep', 'lockstep or free_run', choices=('lockstep', 'free_run')),
        'real_time_factor': Param(1.0, 'free run: target x real time (0: as fast as possible)',
                                  0.0, 10000.0),
        'step_timeout': Param(0.5, 'wall seconds a robot may take to answer a step', 0.001, 60.0),
        'max_misses': Param(3, 'timeouts before a robot is no longer waited for', 1, 1000),
        'startup_timeout': Param(60.0, 'wall seconds to wait for every robot at start', 0.0, 3600.0),
        'start_paused': Param(False, 'start paused; resume with the /bridge/pause service'),
    },
    'controller': {
        'kind': Param('recurrent', 'controller architecture (recurrent: Di Mario / Pugh; '
                      'fan2017: Fan et al. 2017; aggregation: Pugh 2006 Sec. 6)',
                      choices=CONTROLLER_KINDS, plugin_group=PLUGIN_GROUPS['controller.kind']),
    },
    'learning': {
        'task': Param('obstacle_avoidance', 'what is learned: obstacle_avoidance (Floreano & '
                      'Mondada fitness) or aggregation (Pugh 2006 Sec. 6: robots in range / '
                      'total; needs controller.kind aggregation); or a plug-in (docs/extending.md)', choices=TASKS,
                      plugin_group=PLUGIN_GROUPS['learning.task']),
        'iterations': Param(30, 'optimiser iterations N_i', 1, 100000),
        'eval_s': Param(20.0, 'evaluation span t_e (robot seconds)', 0.01, 3600.0),
        'randomise_s': Param(3.0, 'random-speed pose randomisation before each evaluation (s)', 0.0, 60.0),
        'sync': Param('barrier', 'barrier: wait for neighbours each round; async: proceed at once',
                      choices=('barrier', 'async')),
        'exchange_s': Param(0.512, 'minimum wait after sharing (robot seconds)', 0.001, 60.0),
        'barrier_timeout_s': Param(60.0, 'give up on silent neighbours after (robot seconds)', 0.001, 36000.0),
        'final_runs': Param(40, 'runs of the best solution in the final test', 0, 100000),
        'final_eval_s': Param(20.0, 'duration of each final-test run (s)', 0.01, 3600.0),
        'pool_size': Param(0, 'personal bests re-tested before the final test, best estimates '
                           'first (0: the whole final pool; lecture W11)', 0, 100000),
        'pool_runs': Param(5, 'runs of final_eval_s per pool candidate; the best re-tested mean '
                           'goes to the final test (lecture W11: 5; 0: test the best estimate)',
                           0, 1000),
        'neighbourhood_k': Param(2, 'k of the closest_k neighbourhood (Model A)', 1, 1000),
        'neighbourhood_radius': Param(0.8, 'r of the radius neighbourhood (Model B, m)', 0.001, 100.0),
        'fitness_sensing': Param('measured', "proximity term i of the fitness: 'measured' (what the "
                                 "robot senses, noise and bias included) or 'original' (the true "
                                 "activations, Pugh 2009 Sec. 4.1; simulation only)",
                                 choices=('measured', 'original')),
    },
    'faults': {
        'liars': Param([], 'fault injection: robots (indices) that lie in every message they '
                       'share (learning/faults.py); the swarm must not be captured by them'),
        'lie': Param('poison', 'how liars lie: inflate (claim fitness 1.0 for their personal '
                     'bests) or poison (claim 1.0 for a standing-still controller)', choices=LIES),
    },
    'optimiser': {
        'algorithm': Param('pso_nr', 'optimiser (or a plug-in agent: docs/extending.md)',
                           choices=ALGORITHMS, plugin_group=PLUGIN_GROUPS['optimiser.algorithm']),
        'population': Param(0, 'N_p (0: max(D, robots), Di Mario Eq. 6)', 0, 100000),
        'w': Param(0.8, 'inertia', 0.0, 10.0),
        'pw': Param(2.0, 'personal weight', 0.0, 10.0),
        'nw': Param(2.0, 'neighbourhood weight', 0.0, 10.0),
        'vmax': Param(20.0, 'velocity clamp', 1e-9, 1e6),
        'init_low': Param(-20.0, 'lower bound of the initial positions and velocities', -1e6, 1e6),
        'init_high': Param(20.0, 'upper bound of the initial positions and velocities', -1e6, 1e6),
        'neighbourhood': Param('ring', 'neighbourhood model', choices=NEIGHBOURHOODS),
        'pugh_rule': Param(False, "Pugh's modified neighbourhood-best rule"),
        'own_particles_neighbours': Param(True, "pso family, neighbourhoods other than the ring: "
                                          "a robot's own particles are in each other's "
                                          "neighbourhood (false: a particle's neighbourhood is "
                                          "itself and the particles heard from other robots)"),
        'reevaluations': Param(1, 'pso_nr: re-evaluations of the personal best', 0, 100),
        'rep_k': Param(3, 'pso_rep: samples averaged per evaluation', 1, 1000),
        'ocba_n0': Param(2, 'pso_ocba: initial samples per new position', 2, 1000),
        'ocba_delta': Param(4, 'pso_ocba: samples per allocation step', 1, 1000),
        'ocba_budget': Param(10, 'pso_ocba: evaluations per particle per iteration', 2, 100000),
        'homogeneous': Param(False, 'all robots evaluate the same candidate (group fitness)'),
        'confirm_runs': Param(0, 'claim confirmation (pso family): a neighbour\'s '
                              'personal best becomes a social attractor only once robots other '
                              'than its claimant have evaluated it; a robot re-tests a would-be '
                              'attractor this many times (extra evaluations, recorded) and ranks '
                              'it by the median of the non-claimants\' means (learning/claims.py; '
                              '0: claims taken on their word, the papers\' algorithms)', 0, 1000),
        'velocity_form': Param('standard', "pso: 'standard' v = w v + pw r (x* - x) + nw r "
                               "(x*' - x) (Di Mario Eq. 2) or 'pugh' v = w (v + ...) (Pugh 2006)",
                               choices=VELOCITY_FORMS),
        'ga_crossover': Param(0.6, 'ga_nr: one-point crossover probability '
                              '(Pugh 2006: 0.6, 2009: 0.2)', 0.0, 1.0),
        'ga_mutation': Param(0.15, 'ga_nr: per-gene mutation probability (Pugh: 0.15)',
                             0.0, 1.0),
        'ga_mutation_range': Param(5.0, 'ga_nr: mutation adds U[-r, r] '
                                   '(Pugh 2006: 5, 2009: 20)', 0.0, 1e6),
        'ba_fmin': Param(0.0, 'ba: lowest frequency (Yang: 0)', -1e6, 1e6),
        'ba_fmax': Param(2.0, 'ba: highest frequency (Yang: 2)', -1e6, 1e6),
        'ba_alpha': Param(0.9, 'ba: loudness decay A <- alpha A (Yang: 0.9)', 0.0, 1.0),
        'ba_gamma': Param(0.9, 'ba: pulse-rate growth r = r0 (1 - e^(-gamma t)) (Yang: 0.9)',
                          0.0, 1.0),
        'ba_loudness': Param(1.0, 'ba: initial loudness A0 (Yang: 1)', 0.0, 1e6),
        'ba_pulse_rate': Param(0.5, 'ba: pulse rate r0 (Yang: 0.5)', 0.0, 1.0),
        'ba_attraction': Param('toward', "ba: 'toward' v += (x* - x) f; 'printed' v += "
                               "(x - x*) f, Fan Eq. 2 as printed, which repels", choices=BA_ATTRACTIONS),
        'gwo_a0': Param(2.0, 'gwo: a decreases linearly from a0 to 0 (Mirjalili, Fan: 2)',
                        0.0, 100.0),
        'gwo_iterations': Param(0, 'gwo: iterations over which a reaches 0 (0: learning.iterations)',
                                0, 100000),
    },
    'transfer': {        # the batch engine only; on ros: run_swarm.sh --resume RUN --set ...
        'iteration': Param(0, 'hybrid simulate-and-transfer in simulation (Di Mario Sec. 4.9): '
                           'after this many iterations the world takes the transfer.* settings '
                           'and learning goes on with the same pool; the final-pool re-test and '
                           'the final test run in the new world (0: never)', 0, 100000),
        'sensor_noise': Param(None, 'IR noise std after the transfer (null: unchanged)', 0.0, 1.0,
                              nullable=True),
        'wheel_slip': Param(None, 'wheel slip std after the transfer (null: unchanged)', 0.0, 1.0,
                            nullable=True),
        'heterogeneity': Param('same', 'sensor heterogeneity after the transfer (same: unchanged)',
                               choices=('same', 'none', 'offset', 'scale')),
        'heterogeneity_sigma': Param(None, 'its std (null: unchanged)', 0.0, 1.0, nullable=True),
    },
    'batch': {           # the batch engine only (--engine batch)
        'backend': Param('auto', 'how the batch engine steps: numba (compiled, parallel over '
                         'arenas), numpy (the readable reference) or auto (numba when '
                         'importable); both give the same runs to floating-point order',
                         choices=('auto', 'numba', 'numpy')),
    },
    'benchmark': {       # the functions engine only (scripts/sweep --engine functions)
        'function': Param('sphere', 'noisy benchmark function, normalised to [0, 1] and minimised '
                          '(lecture W11)', choices=BENCHMARKS),
        'dim': Param(24, 'dimension D', 1, 100000),
        'sigma': Param(0.0, 'std of the additive Gaussian noise N(0, sigma)', 0.0, 100.0),
        'bernoulli_amplitude': Param(0.0, 'Bernoulli noise: A added with probability p (A < 0: '
                                     'bad solutions look good)', -100.0, 100.0),
        'bernoulli_p': Param(0.0, 'Bernoulli noise: probability p', 0.0, 1.0),
        'budget': Param(500, 'evaluations per particle; iterations = budget // the algorithm\'s '
                        'evaluations per particle per iteration (equal-budget comparisons)',
                        1, 10**7),
    },
}


KEY = 'experiment_key'       # dataclass field metadata: the experiment key the field holds
_CHECK = 'experiment_key_checked'


def param(name: str) -> Param:
    """The entry of key ``name`` ('section.key', or 'key' at the top level)."""
    section, _, k = name.rpartition('.')
    return PARAMETERS[section][k]


def key(name: str, default: Any = dataclasses.MISSING, check: bool = True) -> Any:
    """A dataclass field that holds experiment key ``name``: its default is the schema's
    (unless ``default`` says otherwise, for a dataclass used outside experiments) and
    ``check_fields`` checks it by the schema's rule (unless ``check`` is False: a field
    that also takes other forms, e.g. a loaded robot profile for ``arena.profile``)."""
    value = param(name).default if default is dataclasses.MISSING else default
    meta = {KEY: name, _CHECK: check}
    if isinstance(value, list):
        return dataclasses.field(default_factory=lambda: list(value), metadata=meta)
    return dataclasses.field(default=value, metadata=meta)


def field_keys(cls_or_obj: Any) -> dict[str, str]:
    """{field name: experiment key} of a config dataclass."""
    return {f.name: f.metadata[KEY] for f in dataclasses.fields(cls_or_obj) if KEY in f.metadata}


def check_fields(obj: Any) -> None:
    """Check the fields of a config dataclass that are experiment keys by the schema's one
    rule for each (type, range, choices). The dataclasses themselves only check what no
    single key can: rules between fields and values derived from several keys."""
    for f in dataclasses.fields(obj):
        if f.metadata.get(_CHECK):
            k = f.metadata[KEY]
            param(k).check(f'{type(obj).__name__}.{f.name} ({k})', getattr(obj, f.name))


def steps_for(duration_s: float, control_period: float) -> int:
    """A duration in whole control steps (rounded): the one conversion every clock uses."""
    return max(0, int(round(duration_s / control_period)))


def scatter_steps(exp: dict[str, Any]) -> int:
    """``arena.scatter_s`` in control steps (0: never): the arena and the learners' clock."""
    s = exp['arena'].get('scatter_s', 0.0)
    return steps_for(s, exp['arena']['control_period']) if s else 0


# ------------------------------------------------------------ rules between keys
def optimiser_rule_broken(o: dict[str, Any]) -> str | None:
    """The first broken rule between optimiser keys, or None (for experiment.validate and
    OptimiserConfig)."""
    if o['init_low'] >= o['init_high']:
        return 'optimiser.init_low must be < optimiser.init_high'
    if o['ba_fmin'] > o['ba_fmax']:
        return 'optimiser.ba_fmin must be <= optimiser.ba_fmax'
    if o['ocba_budget'] < o['ocba_n0']:
        return 'optimiser.ocba_budget must be >= optimiser.ocba_n0'
    if o['confirm_runs'] and (o['homogeneous'] or o['algorithm'] not in CONFIRM_ALGORITHMS):
        what = 'homogeneous' if o['homogeneous'] else o['algorithm']
        return (f'optimiser.confirm_runs (claim confirmation) works with '
                f'{", ".join(CONFIRM_ALGORITHMS)}, not homogeneous; got {what}')
    return None


def learning_rule_broken(learn: dict[str, Any], control_period: float) -> str | None:
    """The first broken rule between learning keys and the control period, or None (for
    experiment.validate and LearnerConfig)."""
    for span in ('eval_s', 'final_eval_s', 'exchange_s'):
        if learn[span] < control_period:
            return f'learning.{span} must be at least one control period ({control_period} s)'
    if learn['barrier_timeout_s'] < learn['exchange_s']:
        return 'learning.barrier_timeout_s must be >= learning.exchange_s'
    return None


def experiment_rule_broken(exp: dict[str, Any]) -> str | None:
    """The first broken rule between the keys of a resolved experiment (every key present
    and checked), or None."""
    broken = optimiser_rule_broken(exp['optimiser'])
    if broken:
        return broken
    learn = exp['learning']
    builtin = learn['task'] in TASKS and exp['controller']['kind'] in CONTROLLER_KINDS
    # (plug-ins: learning/plugins.py checks the pairing and the world when it loads them)
    if builtin and (learn['task'] == 'aggregation') != (exp['controller']['kind'] == 'aggregation'):
        return ('learning.task aggregation and controller.kind aggregation go together '
                f"(got task {learn['task']!r}, kind {exp['controller']['kind']!r})")
    if learn['task'] == 'aggregation' and exp['world'] == 'hardware':
        return ('learning.task aggregation needs range and bearing, which only the '
                'simulator provides (world: sim)')
    scatter = scatter_steps(exp)
    if scatter:
        period = exp['arena']['control_period']
        for span in ('eval_s', 'final_eval_s'):
            if steps_for(learn['randomise_s'], period) + steps_for(learn[span], period) > scatter:
                return (f'arena.scatter_s must cover learning.randomise_s + '
                        f'learning.{span} (an evaluation between two re-placements)')
    if exp['transfer']['iteration'] > learn['iterations']:
        return ('transfer.iteration must be <= learning.iterations (equal: only the '
                'final-pool re-test and the final test run in the new world)')
    bad = [k for k in exp['faults']['liars'] if k >= exp['robots']]
    if bad:
        return f"faults.liars: no robot {bad[0]} among {exp['robots']} robots"
    return learning_rule_broken(learn, exp['arena']['control_period'])
