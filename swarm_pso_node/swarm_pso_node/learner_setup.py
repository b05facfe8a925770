"""What a learner process is made of before it touches ROS: its configuration and its files.

``configure`` turns the node's parameter values into a validated ``Setup`` (the robot,
its profile, its ``RobotLearner``), ``keys`` loads its keys; ``RobotFiles`` owns the robot's records
and checkpoint in the run folder: starting over or resuming without ever recording an
iteration twice, and checkpoint-then-record after every iteration so that a kill between
the two writes is repaired on resume. The node (``learner_node.py``) only wires these to
topics. ROS-free.
"""
from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

from . import auth
from .learning import experiment
from .learning.controller import controller_dimension
from .learning.learner import RobotLearner
from .learning.results import (CheckpointError, RecordWriter, load_checkpoint, load_controller,
                               read_records, save_checkpoint)
from .learning.robot_profile import RobotProfile, load_profile

# Sections of the experiment table a learner needs (the rest belongs to the bridge).
LEARNER_KEYS = {'': ('robots', 'seed', 'auth', 'max_clock_skew_s'), 'arena': ('profile', 'control_period', 'scatter_s'),
                'controller': None, 'learning': None, 'optimiser': None, 'faults': None}

NODE_PARAMS = {
    'robot_index': experiment.Param(-1, 'index k of robot_<k>; -1: from the namespace', -1, 199),
    'output_dir': experiment.Param('', "run folder for records and checkpoints ('' = none)"),
    'resume': experiment.Param('auto', 'auto: continue from output_dir/checkpoints/robot_<k>.json '
                               'when it exists; always: it must exist; never: start over '
                               '(refused when robot_<k>.jsonl already holds records); '
                               'true/false mean always/never',
                               choices=('auto', 'always', 'never')),
    'bridge_timeout_s': experiment.Param(30.0, 'wall s without readings or /bridge/status after '
                                         'which the learner stops its wheels and exits with '
                                         'code 3 (0: wait forever)', 0.0, 86400.0),
    'keys_file': experiment.Param('', "this robot's own key file (keys/robot_<k>.keys of the run "
                                  'folder, keyring.py format, mode 0600); needed unless auth '
                                  'is false'),
    'deploy_controller': experiment.Param('', "best_controller.yaml to run without learning ('' = learn)"),
    'exit_when_done': experiment.Param(True, 'exit 0 after the final test'),
}


class ConfigError(Exception):
    """A parameter problem reported as one line, exit code 2."""


class OutputError(Exception):
    """Records or checkpoint cannot be written: one line naming the path, exit code 4."""


def _output_error(robot: str, path: Path | str, exc: OSError) -> OutputError:
    where = exc.filename or path
    return OutputError(f'{robot}: cannot write {where}: {exc.strerror or exc}; '
                       'stopping (records written so far are intact)')


@dataclass
class Setup:
    exp: dict[str, Any]
    index: int
    robot: str
    profile: RobotProfile
    learner: RobotLearner
    deploy: Optional[Any]                     # the controller to run without learning

    @property
    def n_sensors(self) -> int:
        return len(self.profile.ir_bearings)


@dataclass
class Keys:
    key: Optional[bytes]                      # this robot's link key (its commands, readings)
    signer: Optional[auth.Signer]             # its /swarm/pbest signer (Ed25519)
    verifier: Optional[auth.Verifier]         # the other robots' /swarm/pbest (public keys)
    status_signer: Optional[auth.Signer] = None
    track: Optional[bytes] = None             # its track key (the poses' tag for it)
    bridge_status: Optional[auth.Verifier] = None   # the sim bridge's signed /bridge/status


def robot_index(index: int, robots: int, namespace: str) -> int:
    if index < 0:
        m = re.fullmatch(r'/robot_(\d+)', namespace)
        if m is None:
            raise ConfigError(f'cannot tell the robot index from namespace {namespace!r}: run '
                              'with -r __ns:=/robot_<k> or set robot_index')
        index = int(m.group(1))
    if index >= robots:
        raise ConfigError(f'robot index {index} but only {robots} robots')
    return index


def configure(exp_raw: dict[str, Any], own: dict[str, Any], namespace: str,
              on_iteration: Callable[[dict], None]) -> Setup:
    """The learner's validated configuration (ConfigError, one line, on a problem)."""
    try:
        exp = experiment.validate(exp_raw)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    index = robot_index(own['robot_index'], exp['robots'], namespace)
    try:
        profile = load_profile(exp['arena']['profile'])
    except (ValueError, OSError) as exc:
        raise ConfigError(f'arena.profile: {exc}') from None
    n_sensors = len(profile.ir_bearings)
    deploy = None
    if own['deploy_controller']:
        try:
            deploy, _ = load_controller(own['deploy_controller'],
                                        controller_dimension(n_sensors, exp['controller']['kind']))
        except ValueError as exc:
            raise ConfigError(f'deploy_controller: {exc}') from None
    try:
        change = experiment.wheel_change_per_step(profile.max_acceleration, profile.max_speed,
                                                  exp['arena']['control_period'])
        config = experiment.learner_config(exp, index, n_sensors, deploy, change)
        learner = RobotLearner(config, on_iteration=on_iteration)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    return Setup(exp, index, f'robot_{index}', profile, learner, deploy)


def keys(exp: dict[str, Any], keys_file: str, robot: str) -> Keys:
    """The robot's link key, signers and verifier from ITS key file (keyring.py); all None
    with auth off. ConfigError (one line) for another process's file or a missing key."""
    if not exp['auth']:
        return Keys(None, None, None)
    others = [f'robot_{k}' for k in range(exp['robots']) if f'robot_{k}' != robot]
    try:
        ring = auth.load_own(keys_file, robot)
        auth.need(ring, links=(robot,), public=others + [auth.BRIDGE], signing=True)
        track = ring.track(robot)
    except auth.KeysError as exc:
        raise ConfigError(str(exc)) from None
    ahead = auth.max_ahead_ns(exp['max_clock_skew_s'])
    return Keys(ring.link(robot), auth.Signer(ring.signing_key(), auth.PBEST),
                auth.Verifier({r: ring.public_key(r) for r in others}, ahead),
                auth.Signer(ring.signing_key(), auth.STATUS), track,
                auth.bridge_status_verifier(ring, ahead))


class RobotFiles:
    """One robot's records (``robot_<k>.jsonl``) and checkpoint in the run folder."""

    def __init__(self, out_dir: str, robot: str, learner: RobotLearner,
                 info: Callable[[str], None] = lambda _msg: None,
                 warn: Callable[[str], None] = lambda _msg: None) -> None:
        self.out = Path(out_dir) if out_dir else None
        self.robot = robot
        self.learner = learner
        self._info, self._warn = info, warn
        self.checkpoint_path = self.out / 'checkpoints' / f'{robot}.json' if self.out else None
        self.already_done = False
        self.last_written = -1
        try:
            self.records = RecordWriter(self.out / f'{robot}.jsonl') if self.out else None
        except OSError as exc:
            raise _output_error(robot, self.out / f'{robot}.jsonl', exc) from None

    def start_or_resume(self, mode: str) -> None:
        """resume auto/always/never (NODE_PARAMS): never append an iteration twice."""
        have_ck = self.checkpoint_path is not None and self.checkpoint_path.exists()
        written = list(read_records(self.records.path)) if self.records else []
        self.last_written = max([int(r['iteration']) for r in written
                                 if r.get('type') == 'iteration'], default=-1)
        if mode == 'always' or (mode == 'auto' and have_ck):
            self._resume(written)
        elif self.last_written >= 0:
            why = ('resume is never' if mode == 'never'
                   else f'there is no checkpoint {self.checkpoint_path}')
            raise ConfigError(f'{self.records.path} already holds iterations 0..'
                              f'{self.last_written} but {why}: starting over would record '
                              'them twice (use another output_dir)')

    def _resume(self, written: list[dict]) -> None:
        if self.checkpoint_path is None:
            raise ConfigError('resume needs output_dir')
        try:
            state = load_checkpoint(self.checkpoint_path)
            self.learner.restore(state)
        except (CheckpointError, ValueError, KeyError) as exc:
            raise ConfigError(f'cannot resume: {exc}') from None
        last = state.get('last_record')
        lr = self.learner
        try:
            if last is not None and self.records is not None:
                # A kill between checkpoint and record: the record is in the checkpoint.
                if int(last.get('iteration', -1)) > self.last_written:
                    self.records.write(last)
                    self.last_written = int(last['iteration'])
            kinds = [r.get('type') for r in written]
            last_it = max((i for i, t in enumerate(kinds) if t == 'iteration'), default=-1)
            if lr.agent.iteration >= lr.config.iterations and 'final' in kinds[last_it + 1:]:
                self.already_done = True    # learning and final test were done: do not repeat
                self._info(f'{self.robot}: already finished (its final test is in '
                           f'{self.records.path}); nothing to do')
                return
            if self.records is not None:
                self.records.write({'type': 'resume', 'robot': self.robot, 'epoch': lr.epoch,
                                    'iteration': lr.agent.iteration,
                                    'checkpoint': str(self.checkpoint_path),
                                    'wall_time': time.time()})
        except OSError as exc:
            raise _output_error(self.robot, self.records.path, exc) from None
        self._info(f'resumed from {self.checkpoint_path} at iteration {lr.agent.iteration}, '
                   f'epoch {lr.epoch}')

    def iteration(self, record: dict) -> None:
        """Record one iteration (or deploy window): checkpoint first, with the record
        inside, so that a kill between the two writes is repaired on resume."""
        path = self.records.path if self.records is not None else self.out
        try:
            if record['type'] == 'deploy':
                if self.records is not None:
                    self.records.write(record)
                return
            if int(record['iteration']) <= self.last_written:
                self._warn(f'{self.robot}: iteration {record["iteration"]} is already '
                           'recorded; not writing it twice')
                return
            if self.checkpoint_path is not None:
                path = self.checkpoint_path
                save_checkpoint(self.checkpoint_path,
                                {**self.learner.checkpoint(), 'last_record': record})
            if self.records is not None:
                path = self.records.path
                self.records.write(record)
                self.last_written = int(record['iteration'])
        except OSError as exc:
            raise _output_error(self.robot, path, exc) from None

    def final(self, record: dict) -> None:
        if self.records is not None:
            try:
                self.records.write(record)
            except OSError as exc:
                raise _output_error(self.robot, self.records.path, exc) from None

    def close(self) -> None:
        if self.records is not None:
            self.records.close()
