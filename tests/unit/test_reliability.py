"""Reliability pieces without ROS: catch-up rule, records on a full disk, summary of
restarts and rejections, domain claims, /dev/shm clean-up."""
from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import yaml

import helpers

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.learner import RobotLearner
from swarm_pso_node.learning.results import RecordWriter, atomic_write_text, read_records
from swarm_pso_node.learning.run_folder import collect
from swarm_bringup import free_domain, shm

PERIOD = 0.128


def _exp(iterations=12):
    return experiment.load(None, ['robots=3', 'seed=5', 'optimiser.population=6',
                                  f'learning.iterations={iterations}', 'learning.eval_s=0.512',
                                  'learning.randomise_s=0.128', 'learning.final_runs=3',
                                  'learning.final_eval_s=0.256', 'learning.barrier_timeout_s=5.0'])


def _run(exp, frozen=None, steps=20000):
    """Lockstep world; ``frozen=(k, from_step, to_step)`` skips robot k (SIGSTOP).

    Returns {robot: step at which it finished}."""
    learners = [RobotLearner(experiment.learner_config(exp, k, 9)) for k in range(3)]
    return helpers.drive_learners(learners, steps, PERIOD, frozen=frozen), learners


def test_a_robot_behind_rejoins_only_when_caught_up():
    exp = _exp()
    normal, _ = _run(exp)
    # Robot 1 frozen for ~13 s of robot time early in the run.
    done, learners = _run(exp, frozen=(1, 40, 140))
    timeout = round(5.0 / PERIOD)
    # The others pay one barrier timeout for the silent robot, not one per iteration
    # while it lags behind (its older messages no longer clear its stale mark).
    for k in (0, 2):
        assert done[k] <= normal[k] + 2 * timeout, (done, normal)
    assert all(lr.finished for lr in learners)


def test_stale_mark_cleared_by_current_round_only():
    exp = _exp()
    lr = RobotLearner(experiment.learner_config(exp, 0, 9))
    lr.stale.add(1)
    lr.agent.iteration = 5
    from swarm_pso_node.learning.protocol import ShareMessage
    assert lr.on_message(ShareMessage('robot_1', 1, 0, 3, 0, False, []))
    assert 1 in lr.stale and lr.latest[1].iteration == 3        # known, still not waited for
    assert lr.on_message(ShareMessage('robot_1', 1, 0, 5, lr.agent.round, False, []))
    assert 1 not in lr.stale


def test_record_writer_full_disk_names_the_path_and_keeps_lines_whole(tmp_path):
    full = tmp_path / 'robot_0.jsonl'
    full.symlink_to('/dev/full')
    w = RecordWriter(full)
    with pytest.raises(OSError) as err:
        w.write({'type': 'iteration', 'iteration': 0})
    assert err.value.filename == str(full) and 'No space' in err.value.strerror
    w.close()                     # nothing buffered: closing does not fail again
    # A torn last line (killed mid-write) does not swallow the next record.
    path = tmp_path / 'robot_1.jsonl'
    path.write_text('{"type": "iteration", "iteration": 0}\n{"type": "itera')
    w = RecordWriter(path)
    w.write({'type': 'iteration', 'iteration': 1})
    w.close()
    assert [r['iteration'] for r in read_records(path)] == [0, 1]


def test_atomic_write_error_names_the_path(tmp_path):
    with helpers.ReadOnlyDir(tmp_path / 'ro') as ro:
        target = ro / 'summary.json'
        with pytest.raises(OSError) as err:
            atomic_write_text(target, 'new')
        assert err.value.filename == str(target)
        assert not target.exists() and list(ro.iterdir()) == []


def test_keys_file_write_error_names_the_keys_file(tmp_path):

    from swarm_pso_node import keyring
    with helpers.ReadOnlyDir(tmp_path / 'ro') as ro:
        with pytest.raises(OSError) as err:
            keyring.write(ro / 'robot_0.keys', keyring.generate(2)['robot_0'])
        assert err.value.filename == str(ro / 'robot_0.keys')


def test_summary_shows_restarts_rejections_and_completeness(tmp_path):
    exp = _exp(iterations=2)
    exp['dimension'], exp['particles'] = 24, 6
    (tmp_path / 'experiment.yaml').write_text(yaml.safe_dump(exp))
    rej = {'messages_rejected': 4, 'flood_senders': ['robot_1'], 'pbest_superseded': 900}
    for k in range(3):
        recs = [{'type': 'iteration', 'robot': f'robot_{k}', 'epoch': 0, 'iteration': 0,
                 'best_estimate': 0.1, 'sim_time': 1.0, 'evaluations': 2, 'rejections': rej}]
        if k == 1:
            recs.append({'type': 'resume', 'robot': 'robot_1', 'epoch': 1, 'iteration': 1,
                         'wall_time': 1.0})
        (tmp_path / f'robot_{k}.jsonl').write_text(''.join(json.dumps(r) + '\n' for r in recs))
    s = collect(tmp_path, extra={'complete': False, 'incomplete_reason': 'bridge died'})
    assert s['restarts'] == [{'robot': 'robot_1', 'epoch': 1, 'iteration': 1, 'wall_time': 1.0}]
    assert s['rejections']['robot_2']['flood_senders'] == ['robot_1']
    assert s['complete'] is False
    assert json.loads((tmp_path / 'summary.json').read_text())['incomplete_reason'] == 'bridge died'


def test_domain_ids_keep_dds_ports_out_of_the_ephemeral_range():
    lo, hi = free_domain.EPHEMERAL
    for d in range(free_domain.DOMAIN_MIN, free_domain.DOMAIN_MAX + 1):
        first, last = free_domain.ports(d, participants=200)
        assert first > hi and last <= 65535, d


def test_domain_claims_are_exclusive_and_released(tmp_path, monkeypatch):
    monkeypatch.setattr(free_domain, 'REGISTRY', tmp_path / 'reg')
    me = os.getpid()
    got = {free_domain.claim(me, random.Random(i)) for i in range(5)}
    assert len(got) == 5                                  # never the same id twice
    d = got.pop()
    assert (tmp_path / 'reg' / str(d)).read_text() == str(me)
    assert not free_domain.release(d, me + 1)             # not the owner: kept
    assert free_domain.release(d, me)
    assert not (tmp_path / 'reg' / str(d)).exists()
    # A dead holder's claim is free again.
    dead = subprocess.Popen([sys.executable, '-c', 'pass'])
    dead.wait()
    for i in range(free_domain.DOMAIN_MIN, free_domain.DOMAIN_MAX + 1):
        if not (tmp_path / 'reg' / str(i)).exists():
            (tmp_path / 'reg' / str(i)).write_text(str(dead.pid))
    assert free_domain.claim(me, random.Random(0)) in range(free_domain.DOMAIN_MIN,
                                                             free_domain.DOMAIN_MAX + 1)


@pytest.mark.skipif(not os.path.isdir('/dev/shm'), reason='no /dev/shm')
def test_shm_files_of_killed_processes_are_removed(tmp_path):
    seg = f'/dev/shm/fastrtps_test{uuid.uuid4().hex[:12]}'
    Path(seg).write_bytes(b'\0' * 4096)
    Path(seg + '_el').write_bytes(b'')
    holder = subprocess.Popen([sys.executable, '-c', (
        'import mmap, sys, time\n'
        f'f = open("{seg}", "r+b"); m = mmap.mmap(f.fileno(), 4096)\n'
        f'g = open("{seg}_el")\n'
        'print("ready", flush=True); time.sleep(60)\n')], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == 'ready'
        record = tmp_path / 'shm_files'
        shm.snapshot(record, [holder.pid])
        assert seg in record.read_text()
        assert shm.clean(record) == []                  # still in use: kept
        holder.kill()
        holder.wait()
        time.sleep(0.1)
        assert shm.clean(record) == [seg, seg + '_el']
        assert not os.path.exists(seg)
    finally:
        if holder.poll() is None:
            holder.kill()
        for p in (seg, seg + '_el'):
            if os.path.exists(p):
                os.unlink(p)
