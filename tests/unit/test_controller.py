"""The ANN controller, the fitness and the evaluation cycle (docs/architecture.md section 6)."""
import math

import numpy as np
import pytest

from swarm_pso_node.learning.controller import (CONTROLLER_KINDS, NeuralController,
                                               controller_dimension, make_controller,
                                               straight_weights)
from swarm_pso_node.learning.evaluation import EvaluationCycle
from swarm_pso_node.learning.fitness import FitnessAccumulator, step_fitness


def test_dimensions_match_the_papers():
    assert controller_dimension(9) == 24      # Khepera III, Di Mario
    assert controller_dimension(8) == 22      # e-puck, Pugh 2009
    assert controller_dimension(9, 'fan2017') == 30        # Fan et al. 2017, Sec. 3
    assert controller_dimension(8, 'aggregation') == 26    # Pugh 2006, Sec. 6.1
    for kind in CONTROLLER_KINDS:
        assert make_controller(kind, 9).dim == controller_dimension(9, kind)


def test_unknown_kind_is_a_one_line_error():
    with pytest.raises(ValueError, match="unknown controller kind 'elman'"):
        make_controller('elman', 9)


def test_fan_network_is_13_inputs_2_hidden_2_outputs():
    rng = np.random.default_rng(4)
    s = 9
    w = rng.uniform(-2, 2, 30)
    ctrl = make_controller('fan2017', s, w)
    w_hidden, w_out = w[:26].reshape(2, 13), w[26:].reshape(2, 2)
    prev = np.zeros(2)
    for _ in range(5):
        ir = rng.uniform(0, 1, s)
        left, right = ctrl.step(ir)
        x = np.concatenate([ir, [1.0, 1.0], prev])      # 9 IR, 2 biases, previous speeds
        h = [_sigmoid_speed(a) for a in w_hidden @ x]
        expected = [_sigmoid_speed(a) for a in w_out @ h]
        assert (left, right) == pytest.approx(expected, abs=1e-12)
        prev = np.array([left, right])
    ctrl.reset()
    assert ctrl.step(np.zeros(s)) == pytest.approx(
        [_sigmoid_speed(a) for a in w_out @ [_sigmoid_speed(b) for b in w_hidden @ np.r_[np.zeros(9), 1, 1, 0, 0]]])


def test_aggregation_net_adds_the_centre_of_mass_inputs():
    rng = np.random.default_rng(5)
    s = 8
    w = rng.uniform(-2, 2, 26)
    ctrl = make_controller('aggregation', s, w)
    ir, com = rng.uniform(0, 1, s), np.array([0.3, -0.2])
    left, right = ctrl.step(ir, com)
    wl, wr = w[:13], w[13:]
    x = np.r_[ir, com]
    assert left == pytest.approx(_sigmoid_speed(wl[:10] @ x + wl[10]), abs=1e-12)
    assert right == pytest.approx(_sigmoid_speed(wr[:10] @ x + wr[10]), abs=1e-12)


@pytest.mark.parametrize('kind', CONTROLLER_KINDS)
def test_straight_weights_drive_straight_ahead(kind):
    ctrl = make_controller(kind, 9, straight_weights(9, kind))
    for _ in range(3):
        left, right = ctrl.step(np.zeros(9))
    assert left > 0.9 and right > 0.9


def _sigmoid_speed(a: float) -> float:
    return 2.0 / (1.0 + math.exp(-a)) - 1.0


def test_step_is_the_recurrent_two_neuron_network():
    rng = np.random.default_rng(0)
    s = 9
    w = rng.uniform(-2, 2, controller_dimension(s))
    ctrl = NeuralController(s, w)
    prev = np.zeros(2)
    for _ in range(5):
        ir = rng.uniform(0, 1, s)
        left, right = ctrl.step(ir)
        wl, wr = w[:s + 3], w[s + 3:]
        exp_l = _sigmoid_speed(wl[:s] @ ir + wl[s] + wl[s + 1] * prev[0] + wl[s + 2] * prev[1])
        exp_r = _sigmoid_speed(wr[:s] @ ir + wr[s] + wr[s + 1] * prev[1] + wr[s + 2] * prev[0])
        assert left == pytest.approx(exp_l, abs=1e-12)
        assert right == pytest.approx(exp_r, abs=1e-12)
        prev = np.array([left, right])


def test_outputs_stay_in_range_for_huge_weights():
    ctrl = NeuralController(9, np.full(24, 1e6))
    left, right = ctrl.step(np.ones(9))
    assert -1.0 <= left <= 1.0 and -1.0 <= right <= 1.0


def test_bad_weights_are_rejected():
    with pytest.raises(ValueError):
        NeuralController(9, np.zeros(23))
    with pytest.raises(ValueError):
        NeuralController(9, np.full(24, np.nan))


@pytest.mark.parametrize('left,right,ir,expected', [
    (1.0, 1.0, 0.0, 1.0),          # full speed straight, nothing near
    (-1.0, -1.0, 0.0, 1.0),        # backwards is not penalised
    (1.0, -1.0, 0.0, 0.0),         # spinning in place: dv = 1
    (0.0, 0.0, 0.0, 0.0),          # standing still
    (1.0, 1.0, 1.0, 0.0),          # touching an obstacle
    (0.5, 0.5, 0.5, 0.25),
])
def test_step_fitness(left, right, ir, expected):
    assert step_fitness(left, right, np.array([ir, 0.0])) == pytest.approx(expected)


def test_step_fitness_formula_on_random_inputs():
    rng = np.random.default_rng(1)
    for _ in range(100):
        l, r = rng.uniform(-1, 1, 2)
        ir = rng.uniform(0, 1, 9)
        v = (abs(l) + abs(r)) / 2
        dv = abs(l - r) / 2
        assert step_fitness(l, r, ir) == pytest.approx(v * (1 - math.sqrt(dv)) * (1 - ir.max()))
        assert 0.0 <= step_fitness(l, r, ir) <= 1.0


def test_accumulator_is_the_mean():
    acc = FitnessAccumulator()
    acc.add(1, 1, np.zeros(3))
    acc.add(0, 0, np.zeros(3))
    assert acc.value == pytest.approx(0.5)


def test_evaluation_cycle_randomises_then_scores_the_candidate():
    rng = np.random.default_rng(2)
    cycle = EvaluationCycle(9, 0.128, randomise_s=3.0, eval_s=2.0, rng=rng)
    # Weights that drive straight ahead at high speed: big bias on both neurons.
    w = np.zeros(24)
    w[9] = w[12 + 9] = 10.0
    cycle.start(w)
    n_rand, n_eval = round(3.0 / 0.128), round(2.0 / 0.128)
    commands, result = [], None
    for i in range(n_rand + n_eval):
        left, right, f = cycle.step(np.zeros(9), np.zeros(9))
        commands.append((left, right))
        if f is not None:
            assert i == n_rand + n_eval - 1
            result = f
    assert len(set(commands[:n_rand])) == 1          # one random speed pair, not scored
    assert commands[0] != commands[-1]
    assert result == pytest.approx(np.tanh(5.0), rel=1e-9)
    assert not cycle.active
    with pytest.raises(RuntimeError):
        cycle.step(np.zeros(9), np.zeros(9))


def test_fitness_uses_the_readings_it_is_given():
    cycle = EvaluationCycle(9, 0.128, 0.0, 0.128, np.random.default_rng(3))
    w = np.zeros(24)
    w[9] = w[21] = 10.0
    cycle.start(w)
    _, _, f = cycle.step(np.ones(9), np.zeros(9))      # controller sees contact, fitness free
    assert f > 0.9
