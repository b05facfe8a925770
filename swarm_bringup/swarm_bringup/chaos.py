"""The chaos suite: fault scenarios against the supervisor (``scripts/chaos.sh --help``).

Each scenario starts a real multi-process run of configs/smoke.yaml through
``scripts/run_swarm.sh`` (the hardware ones on fake robots on ptys; the multi-host ones
with the supervisor's own ``Supervisor`` starting each process in a network namespace
made here), injects one fault and judges the outcome from what an operator sees: the
launcher's exit code and output, summary.json, and the records in robot_<k>.jsonl.
Random moments and victims come from one seed (--seed, printed). Processes are started
in their own session and killed by PID (process group), and namespaces removed, whatever
happens.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

from . import bringup, free_domain, launcher, run as run_folder

ROOT = launcher._root()
RUN = ROOT / 'scripts' / 'run_swarm.sh'
SMOKE = ROOT / 'configs' / 'smoke.yaml'
ROBOTS = 3


class Run:
    """One launcher process (its own session), output to a file."""

    def __init__(self, out: Path, args: list[str], env: dict[str, str], log: Path) -> None:
        self.out = out
        self.log = log
        self._f = open(log, 'w')
        self.t0 = time.monotonic()
        self.proc = subprocess.Popen(['bash', str(RUN), *args], env=env, stdout=self._f,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def wait(self, timeout: float) -> int | None:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        if self.proc.poll() is None:
            for sig in (signal.SIGINT, signal.SIGKILL):
                try:
                    os.killpg(self.proc.pid, sig)
                    self.proc.wait(timeout=15)
                    break
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    continue
        # Anything of the session left behind (e.g. a learner a scenario started itself).
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self._f.close()

    def output(self) -> str:
        self._f.flush()
        return self.log.read_text(errors='replace')

    def pids(self, timeout: float = 120) -> list[int]:
        wait_for(lambda: (self.out / 'pids').exists(), timeout)
        return [int(p) for p in (self.out / 'pids').read_text().split()]


def wait_for(cond: Callable[[], bool], timeout: float, step: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(step)
    return False


def records(out: Path, k: int) -> list[dict]:
    path = out / f'robot_{k}.jsonl'
    if not path.is_file():              # absent, or the disk_full scenario's /dev/full
        return []
    recs = []
    for line in path.read_text().splitlines():
        try:
            recs.append(json.loads(line))
        except ValueError:
            pass
    return recs


def iterations(out: Path, k: int) -> list[int]:
    return [r['iteration'] for r in records(out, k) if r.get('type') == 'iteration']


def record_damage(out: Path, expected: int | None = None) -> tuple[int, int]:
    """(records lost, records duplicated) over all robots' iteration records."""
    lost = dup = 0
    for k in range(ROBOTS):
        its = iterations(out, k)
        dup += len(its) - len(set(its))
        top = expected if expected is not None else (max(its) + 1 if its else 0)
        lost += len(set(range(top)) - set(its))
    return lost, dup


def stale_seen(out: Path) -> bool:
    return any(r.get('stale') for k in range(ROBOTS) for r in records(out, k)
               if r.get('type') == 'iteration')


class Ctx:
    def __init__(self, base: Path, env: dict[str, str], iterations: int,
                 rng: random.Random | None = None) -> None:
        self.base = base
        self.env = env
        self.iterations = iterations
        self.rng = rng or random.Random(0)
        self.sets: list[str] = []           # --set KEY=VALUE for every launch
        self.hw_iterations = 6              # wall-clock time on (fake) robots: keep it short
        self.ns_iterations = 10             # a lossy link makes every step slower
        self.ns_timeout = 900.0
        self.runs: list[Run] = []
        self.procs: list[subprocess.Popen] = []     # started here, each in its own session
        self.cleanups: list[Callable[[], None]] = []

    def start(self, argv: list[str], log: Path, env: dict[str, str] | None = None,
              **kw: Any) -> subprocess.Popen:
        f = open(log, 'a')
        proc = subprocess.Popen(argv, env=env or self.env, stdout=f, stderr=subprocess.STDOUT,
                                start_new_session=True, **kw)
        f.close()                                   # the child holds its own copy
        self.procs.append(proc)
        return proc

    def launch(self, name: str, *extra: str, resume: Path | None = None,
               iterations: int | None = None) -> Run:
        out = self.base / name
        args = ['--config', str(SMOKE)]
        if resume is not None:
            args += ['--resume', str(resume)]
        else:
            args += ['--out', str(out), '--set',
                     f'learning.iterations={iterations or self.iterations}']
        if self.env.get('ROS_DOMAIN_ID'):
            args += ['--domain-id', self.env['ROS_DOMAIN_ID']]
        for kv in self.sets:
            args += ['--set', kv]
        log = self.base / f'{name}{"_resume" if resume else ""}.out'
        run = Run(resume or out, [*args, *extra], self.env, log)
        self.runs.append(run)
        return run

    def close(self) -> None:
        for r in self.runs:
            r.kill()
        for proc in reversed(self.procs):
            stop(proc)
        for fn in reversed(self.cleanups):
            try:
                fn()
            except Exception as exc:        # noqa: BLE001  (clean up the rest regardless)
                print(f'[chaos] cleanup failed: {exc}', file=sys.stderr)


def stop(proc: subprocess.Popen, timeout: float = 10) -> int | None:
    """SIGTERM its session, then SIGKILL; by PID (the session leader's group)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout=timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            continue
    try:
        os.killpg(proc.pid, signal.SIGKILL)       # anything it left in its session
    except (ProcessLookupError, PermissionError):
        pass
    return proc.poll()


def gone(pid: int) -> bool:
    """Dead (reaped or a zombie). A SIGKILLed process acts on it when its current system
    call returns, so its last write can land after kill(): read its files after this."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] == 'Z'
    except (FileNotFoundError, IndexError):
        return True


def kill_point(ctx: Ctx, limit: int) -> tuple[int, float]:
    """A random moment of the run: after robot_0's n-th record (0: as soon as the processes
    are up, i.e. during start-up and discovery), plus up to 0.3 s (within an iteration)."""
    return ctx.rng.randint(0, max(0, limit)), round(ctx.rng.uniform(0.0, 0.3), 3)


def wait_point(run: Run, point: tuple[int, float], timeout: float = 240) -> bool:
    n, delay = point
    ok = wait_for(lambda: len(iterations(run.out, 0)) >= n, timeout)
    time.sleep(delay)
    return ok


def _result(name: str, outcome: str, ok: bool, lost_its: Any, lost: Any, dup: Any,
            recover: Any, **extra: Any) -> dict[str, Any]:
    return {'scenario': name, 'outcome': outcome, 'ok': ok, 'iterations_lost': lost_its,
            'records_lost': lost, 'records_duplicated': dup, 'time_to_recover_s': recover,
            **extra}


# ----------------------------------------------------------------------------- scenarios
def sc_baseline(ctx: Ctx) -> dict[str, Any]:
    run = ctx.launch('baseline')
    code = run.wait(300)
    wall = time.monotonic() - run.t0
    lost, dup = record_damage(run.out, ctx.iterations)
    return _result('baseline', f'exit {code}, {wall:.1f} s', code == 0 and not lost and not dup,
                   0, lost, dup, '-', wall_s=round(wall, 1), stale=stale_seen(run.out))


def sc_bridge_kill(ctx: Ctx) -> dict[str, Any]:
    return _bridge_kill(ctx, 'bridge_kill', (3, 0.0))


def sc_kill_sim_bridge(ctx: Ctx) -> dict[str, Any]:
    """The sim bridge SIGKILLed at a random moment (seeded): the bridge_kill judgement."""
    point = kill_point(ctx, ctx.iterations - 3)
    return _bridge_kill(ctx, 'kill_sim_bridge', point)


def _bridge_kill(ctx: Ctx, name: str, point: tuple[int, float]) -> dict[str, Any]:
    run = ctx.launch(name)
    pids = run.pids()
    at = f'after record {point[0]} + {point[1]} s'
    if not wait_point(run, point, 180):
        return _result(name, f'no progress before the fault ({at})', False, '?', '?', '?', '?')
    os.kill(pids[1], signal.SIGKILL)
    t_kill = time.monotonic()
    code = run.wait(120)
    detect = time.monotonic() - t_kill
    out_text = run.output()
    if code is None:
        run.kill()
        lost, dup = record_damage(run.out)
        return _result(name, f'launcher still running 120 s after the kill ({at}; hang)',
                       False, '?', lost, dup, '> 120')
    before = {k: len(iterations(run.out, k)) for k in range(ROBOTS)}
    summary = {}
    if (run.out / 'summary.json').exists():
        summary = json.loads((run.out / 'summary.json').read_text())
    hint = re.search(r'--resume \S+', out_text) is not None
    incomplete = summary.get('complete') is False
    # Continue the run as the launcher says, check nothing was lost or doubled.
    again = ctx.launch(name, resume=run.out)
    t_resume = time.monotonic()
    code2 = again.wait(300)
    lost, dup = record_damage(run.out, ctx.iterations)
    # Work lost: the iteration each robot was in when the bridge died (redone on resume).
    in_progress = sum(1 for k in range(ROBOTS) if before[k] < ctx.iterations)
    ok = code not in (0, None) and incomplete and hint and code2 == 0 and not lost and not dup
    return _result(name, f'killed {at}: launcher exit {code} after {detect:.1f} s, '
                   f'incomplete={incomplete}, resume hint={hint}; resumed: exit {code2} '
                   f'({time.monotonic() - t_resume:.1f} s)', ok,
                   f'<= {in_progress} (in progress)', lost, dup, round(detect, 1),
                   kill_point=point)


def _cmdline(pid: int) -> list[str]:
    return [a.decode() for a in Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0') if a]


def sc_learner_restart(ctx: Ctx) -> dict[str, Any]:
    return _learner_kill(ctx, 'learner_restart', 1, None)


def sc_kill_learner(ctx: Ctx) -> dict[str, Any]:
    """A random learner SIGKILLed at a random moment (seeded), restarted with its command
    line as compose's restart policy would (resume auto)."""
    robot = ctx.rng.randrange(ROBOTS)
    # In the first half: the restarted process needs 1.5-3 s to start (~10-20 iterations
    # of the others here) and must find them still running to rejoin (seed 7 killed at
    # record 53 of 60 and the others were done before the restarted one was up).
    return _learner_kill(ctx, 'kill_learner', robot, kill_point(ctx, ctx.iterations // 2))


def _learner_kill(ctx: Ctx, name: str, robot: int,
                  point: tuple[int, float] | None) -> dict[str, Any]:
    run = ctx.launch(name)
    pids = run.pids()
    pid = pids[2 + robot]
    if point is None:
        at = 'after its record 3'
        got = wait_for(lambda: len(iterations(run.out, robot)) >= 3, 180)
    else:
        at = f'after record {point[0]} of robot_0 + {point[1]} s'
        got = wait_point(run, point, 180)
    if not got:
        return _result(name, f'no progress before the fault ({at})', False, '?', '?', '?', '?')
    cmd = _cmdline(pid)
    os.kill(pid, signal.SIGKILL)
    t_kill = time.monotonic()
    wait_for(lambda: gone(pid), 30)         # its last record write may still land
    n_before = len(iterations(run.out, robot))
    again = ctx.start(cmd, run.out / 'logs' / f'robot_{robot}.restarted.log')
    got = wait_for(lambda: len(iterations(run.out, robot)) > n_before, 120)
    recover = time.monotonic() - t_kill if got else None
    code = run.wait(300)
    # The launcher is done once its own learners are; the restarted one then loses its
    # bridge and stops (exit 3) after bridge_timeout_s; give it that long.
    try:
        code_again = again.wait(timeout=60)
    except subprocess.TimeoutExpired:
        code_again = stop(again)
    lost, dup = record_damage(run.out)
    its = iterations(run.out, robot)
    went_back = any(b <= a for a, b in zip(its, its[1:]))
    # Iterations robot k never did: the others do not wait for a robot that is behind, so
    # a restarted learner finishes behind them by about its restart time.
    tail = ctx.iterations - (max(its) + 1 if its else 0)
    summary = json.loads((run.out / 'summary.json').read_text()) \
        if (run.out / 'summary.json').exists() else {}
    restarts = [r.get('robot') for r in summary.get('restarts') or []]
    repaired = sum(1 for r in records(run.out, robot) if r.get('type') == 'iteration'
                   and r.get('epoch') == 0) - n_before
    ok = code is not None and not dup and not lost and not went_back and \
        restarts == [f'robot_{robot}'] and recover is not None
    return _result(name, f'robot_{robot} killed {at}: launcher exit {code}, restarted one '
                   f'exit {code_again}; iterations go back: {went_back}; summary restarts: '
                   f'{restarts}; record repaired from the checkpoint: {repaired}', ok,
                   f'{tail} (not done by robot_{robot}: behind the others at their end)'
                   if tail else 0, lost, dup,
                   round(recover, 1) if recover else 'never', kill_point=point, robot=robot)


# Hardware world with fake robots (hw_bridge/hw_bridge/fake_robot.py, Khepera III on ptys)
# and a tracker stand-in (fake_tracker.py): per-robot PoseStamped on /robot_<k>/pose ->
# pose_adapter -> /tracking/poses, which the stand-in watches for gaps.
HW_SETS = ['--set', 'optimiser.neighbourhood=radius', '--set', 'learning.neighbourhood_radius=5.0',
           '--set', 'learning.eval_s=1.0', '--set', 'learning.randomise_s=0.25',
           '--set', 'learning.final_runs=2', '--set', 'learning.final_eval_s=1.0']


def _hw_rig(ctx: Ctx, name: str) -> tuple[Run, subprocess.Popen, subprocess.Popen, Path]:
    """Fake robots, tracker stand-in and pose_adapter up, then run_swarm.sh --world hardware."""
    base = ctx.base / f'{name}_rig'
    base.mkdir(parents=True, exist_ok=True)
    robots = []
    for k in range(ROBOTS):
        link = base / f'robot_{k}.tty'
        log = base / f'fake_{k}.log'
        ctx.start([sys.executable, '-m', 'hw_bridge.fake_robot', '--backend', 'khepera3',
                   '--link', str(link), '--ir', ','.join(['40'] * 9)], log)
        robots.append({'name': f'robot_{k}', 'backend': 'khepera3', 'port': str(link),
                       'firmware': 3.0})
    for k in range(ROBOTS):
        if not wait_for(lambda: (base / f'robot_{k}.tty').exists(), 60):
            raise RuntimeError(f'fake robot {k} did not come up (see {base}/fake_{k}.log)')
    robots_file = base / 'robots.yaml'
    robots_file.write_text(json.dumps({'robots': robots}))      # JSON is YAML
    tracker = ctx.start([sys.executable, '-m', 'swarm_bringup.fake_tracker', str(ROBOTS)],
                        base / 'tracker.log')
    adapter = ctx.start([launcher.executable('hw_bridge', 'pose_adapter'), '--ros-args',
                         '-p', f'num_robots:={ROBOTS}'], base / 'pose_adapter.log')
    if not wait_for(lambda: '"poses"' in (base / 'tracker.log').read_text(), 120):
        raise RuntimeError(f'no /tracking/poses from the pose adapter (see {base})')
    run = ctx.launch(name, '--world', 'hardware', '--robots-file', str(robots_file), *HW_SETS,
                     iterations=ctx.hw_iterations)
    return run, tracker, adapter, base


def _hw_result(ctx: Ctx, name: str, run: Run, code: int | None, what: str, ok: bool,
               recover: Any, **extra: Any) -> dict[str, Any]:
    lost, dup = record_damage(run.out, ctx.hw_iterations)
    finals = sum(1 for k in range(ROBOTS)
                 if any(r.get('type') == 'final' for r in records(run.out, k)))
    lonely = sum(1 for k in range(ROBOTS) for r in records(run.out, k)
                 if r.get('type') == 'iteration' and len(r.get('neighbours') or []) < ROBOTS - 1)
    ok = ok and code == 0 and not lost and not dup and finals == ROBOTS
    shown = extra.get('launcher_exit', code)
    return _result(name, f'{what}; launcher exit {shown}, final tests {finals}/{ROBOTS}, '
                   f'records with fewer than {ROBOTS - 1} neighbours: {lonely}', ok,
                   0 if not lost else '?', lost, dup, recover, **extra)


def sc_kill_hw_bridge(ctx: Ctx) -> dict[str, Any]:
    """One hw_bridge SIGKILLed at a random moment. What happens next is the bring-up's
    restart policy (compose): the bridge comes back (on-failure); its learner sees a new
    bridge (its step count starts again), stops its wheels and exits 3, and is restarted
    (on-failure) to resume from its checkpoint. Both restarts are done here by their
    command lines. Judged: the robot records again, nothing doubled or missing, and it
    finishes its run (with its own bridge, after the launcher has stopped the others)."""
    name = 'kill_hw_bridge'
    run, _tracker, _adapter, base = _hw_rig(ctx, name)
    pids = run.pids()
    robot = ctx.rng.randrange(ROBOTS)
    point = kill_point(ctx, ctx.hw_iterations - 2)
    at = f'hw_bridge_robot_{robot} killed after record {point[0]} of robot_0 + {point[1]} s'
    if not wait_point(run, point, 300):
        return _result(name, f'no progress before the fault ({at})', False, '?', '?', '?', '?')
    pid = pids[1 + robot]                  # launcher, the hw_bridges in robot order, learners
    lpid = pids[1 + ROBOTS + robot]
    cmd, lcmd = _cmdline(pid), _cmdline(lpid)
    os.kill(pid, signal.SIGKILL)
    t_kill = time.monotonic()
    wait_for(lambda: gone(pid), 30)
    n_before = len(iterations(run.out, robot))
    ctx.start(cmd, base / f'hw_bridge_robot_{robot}.restarted.log')
    # Its learner leaves (exit 3) once it sees the new bridge, or after bridge_timeout_s.
    left = wait_for(lambda: gone(lpid), 120)
    learner = None
    if left:
        learner = ctx.start(lcmd, run.out / 'logs' / f'robot_{robot}.restarted.log')
    got = wait_for(lambda: len(iterations(run.out, robot)) > n_before, 180)
    recover = round(time.monotonic() - t_kill, 1) if got else 'never'
    code = run.wait(400)
    said = 'hw_bridge pid' in run.output()
    code_again = None
    if learner is not None:
        try:
            code_again = learner.wait(timeout=300)
        except subprocess.TimeoutExpired:
            code_again = stop(learner)
    exits = (run.out / 'exit_codes.txt').read_text().split() if \
        (run.out / 'exit_codes.txt').exists() else []
    own = dict(zip(exits[::2], exits[1::2])).get(f'robot_{robot}')
    what = (f'{at}; launcher reported it: {said}; its learner left with {own} and was '
            f'restarted: exit {code_again}')
    # The launcher may count the learner it lost (exit 1) unless the restarted one had
    # finished by the time it collected; the restarted one must finish (exit 0).
    return _hw_result(ctx, name, run, 0 if code in (0, 1) and code_again == 0 else code,
                      what, said, recover, kill_point=point, robot=robot, launcher_exit=code)


def sc_kill_pose_adapter(ctx: Ctx) -> dict[str, Any]:
    """The pose adapter SIGKILLed at a random moment and restarted: the learners keep the
    last poses they had (radius neighbourhood) and the run finishes with every record."""
    name = 'kill_pose_adapter'
    run, _tracker, adapter, base = _hw_rig(ctx, name)
    run.pids()
    point = kill_point(ctx, ctx.hw_iterations - 2)
    at = f'pose_adapter killed after record {point[0]} of robot_0 + {point[1]} s'
    if not wait_point(run, point, 300):
        return _result(name, f'no progress before the fault ({at})', False, '?', '?', '?', '?')
    cmd = _cmdline(adapter.pid)
    os.kill(adapter.pid, signal.SIGKILL)
    t_kill = time.monotonic()
    adapter.wait()
    ctx.start(cmd, base / 'pose_adapter.restarted.log')
    gaps = lambda: [json.loads(ln) for ln in (base / 'tracker.log').read_text().splitlines()
                    if ln.startswith('{"event": "gap"') and json.loads(ln)['end'] > t_kill]
    got = wait_for(lambda: bool(gaps()), 120)
    recover = round(gaps()[0]['end'] - t_kill, 1) if got else 'never'
    code = run.wait(400)
    return _hw_result(ctx, name, run, code, f'{at}; /tracking/poses back after {recover} s',
                      got, recover, kill_point=point)


# ------------------------------------------------------------- multi-host over netns
# Multi-host on one machine: the bridge in one network namespace, each learner in its own, joined by a
# Linux bridge in the bridge's namespace; addresses only in 10.200.0.0/24 inside
# namespaces made here (nothing is added to the host's namespace), removed on exit.
NS_NET = '10.200.0'


def _sh(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(list(argv), capture_output=True, text=True, timeout=30)


class Netns:
    def __init__(self, tag: str, robots: int) -> None:
        self.br = f'swc{tag}_br'
        self.robot_ns = [f'swc{tag}_r{k}' for k in range(robots)]
        self.port = [f'swc{tag}b{k}' for k in range(robots)]     # the switch side
        self.nic = [f'swc{tag}r{k}' for k in range(robots)]      # the robot's side
        self.made: list[str] = []

    def addr(self, k: int | None) -> str:
        return f'{NS_NET}.1' if k is None else f'{NS_NET}.{10 + k}'

    def _do(self, *argv: str) -> None:
        res = _sh(*argv)
        if res.returncode != 0:
            raise RuntimeError(f'`{" ".join(argv)}` failed: {res.stderr.strip()}')

    def up(self) -> None:
        for ns in [self.br, *self.robot_ns]:
            self._do('ip', 'netns', 'add', ns)
            self.made.append(ns)
            self._do('ip', '-n', ns, 'link', 'set', 'lo', 'up')
        b = ('ip', '-n', self.br)
        self._do(*b, 'link', 'add', 'br0', 'type', 'bridge', 'mcast_snooping', '0')
        self._do(*b, 'addr', 'add', f'{self.addr(None)}/24', 'dev', 'br0')
        self._do(*b, 'link', 'set', 'br0', 'up')
        # Multicast (DDS discovery) has no route without a default one: give it the LAN.
        self._do(*b, 'route', 'add', '224.0.0.0/4', 'dev', 'br0')
        for k, ns in enumerate(self.robot_ns):
            # Made in the two namespaces directly: no interface ever exists on the host.
            self._do('ip', 'link', 'add', self.port[k], 'netns', self.br, 'type', 'veth',
                     'peer', 'name', self.nic[k], 'netns', ns)
            self._do(*b, 'link', 'set', self.port[k], 'master', 'br0')
            self._do(*b, 'link', 'set', self.port[k], 'up')
            r = ('ip', '-n', ns)
            self._do(*r, 'addr', 'add', f'{self.addr(k)}/24', 'dev', self.nic[k])
            self._do(*r, 'link', 'set', self.nic[k], 'up')
            self._do(*r, 'route', 'add', '224.0.0.0/4', 'dev', self.nic[k])

    def down(self) -> None:
        # Deleting a namespace destroys its interfaces; a veth pair goes with either end.
        for ns in reversed(self.made):
            _sh('ip', 'netns', 'del', ns)
        self.made = []

    def traffic(self) -> list[int]:
        """Packets received by each robot's interface: proof that DDS went over the LAN."""
        out = []
        for k, ns in enumerate(self.robot_ns):
            text = _sh('ip', '-n', ns, '-s', 'link', 'show', self.nic[k]).stdout.split('\n')
            rx = [i for i, ln in enumerate(text) if ln.strip().startswith('RX:')]
            out.append(int(text[rx[0] + 1].split()[1]) if rx else -1)
        return out

    def exec(self, k: int | None) -> list[str]:
        return ['ip', 'netns', 'exec', self.br if k is None else self.robot_ns[k]]

    def cable(self, k: int, connected: bool) -> None:
        """Pull (or plug) robot k's cable at the switch: its bridge port down/up."""
        self._do('ip', '-n', self.br, 'link', 'set', self.port[k], 'up' if connected else 'down')

    def lossy(self, k: int, loss: float) -> tuple[str, Callable[[], dict[str, int]]]:
        """Drop `loss` of robot k's packets each way. netem if the kernel has it, else
        iptables' statistic match. Returns the mechanism and a counter of what it did."""
        pct = f'{loss * 100:g}%'
        tries = []
        for ns, dev in ((self.robot_ns[k], self.nic[k]), (self.br, self.port[k])):
            res = _sh('ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'add', 'dev', dev, 'root',
                      'netem', 'loss', pct)
            tries.append(res)
            if res.returncode != 0:
                break
        if all(t.returncode == 0 for t in tries) and len(tries) == 2:
            def tc_counts() -> dict[str, int]:
                out = {'sent': 0, 'dropped': 0}
                for ns, dev in ((self.robot_ns[k], self.nic[k]), (self.br, self.port[k])):
                    text = _sh('ip', 'netns', 'exec', ns, 'tc', '-s', 'qdisc', 'show', 'dev',
                               dev).stdout
                    m = re.search(r'Sent \d+ bytes (\d+) pkt \(dropped (\d+)', text)
                    if m:
                        out['sent'] += int(m.group(1))
                        out['dropped'] += int(m.group(2))
                return out
            return f'tc netem loss {pct} on both ends of the veth', tc_counts
        why = tries[-1].stderr.strip().splitlines()[0] if tries[-1].stderr.strip() else '?'
        # On arrival only (INPUT): a DROP on OUTPUT makes sendto fail with EPERM, which is
        # not what a lossy radio does. Robot k's packets are dropped where they arrive
        # (the bridge's and the other robots' namespaces), the ones to it in its own.
        rules = [(self.robot_ns[k], ['-i', self.nic[k]])] + [
            (n, ['-s', self.addr(k)]) for n in [self.br, *self.robot_ns] if n != self.robot_ns[k]]
        for n, match in rules:
            ipt = ('ip', 'netns', 'exec', n, 'iptables')
            self._do(*ipt, '-A', 'INPUT', *match)          # no target: counts every packet
            self._do(*ipt, '-A', 'INPUT', *match, '-m', 'statistic', '--mode', 'random',
                     '--probability', f'{loss:g}', '-j', 'DROP')

        def ipt_counts() -> dict[str, int]:
            out = {'sent': 0, 'dropped': 0}
            for n, _match in rules:
                text = _sh('ip', 'netns', 'exec', n, 'iptables', '-L', 'INPUT', '-v', '-n',
                           '-x').stdout
                for row in (ln.split() for ln in text.splitlines()[2:]):
                    if len(row) >= 2 and row[0].isdigit():
                        out['dropped' if 'DROP' in row else 'sent'] += int(row[0])
            return out
        return (f'iptables statistic DROP {pct} of robot_{k}\'s packets each way, on arrival '
                f'(no netem: tc said "{why}")'), ipt_counts


def _remove_orphans() -> None:
    """Namespaces of an earlier chaos.py that was SIGKILLed (its pid is in their names)."""
    listing = _sh('ip', 'netns', 'list').stdout.split()
    for name in listing:
        m = re.fullmatch(r'swc(\d+)_(br|r\d+)', name)
        if m and not Path(f'/proc/{m.group(1)}').exists():
            _sh('ip', 'netns', 'del', name)


class NetnsSupervisor(launcher.Supervisor):
    """The supervisor, with the sim bridge and each learner in its own namespace."""

    def __init__(self, plan: launcher.Plan, ns: 'Netns', stdout: Any, env: dict[str, str]):
        super().__init__(plan, stdout=stdout, env=env)
        self.ns = ns

    def wrap(self, process: bringup.Process, argv: list[str]) -> list[str]:
        k = None if process.role == 'bridge' else int(process.name.rsplit('_', 1)[1])
        return self.ns.exec(k) + argv

    def _domain(self) -> None:
        super()._domain()
        # Discovery over the namespaces' LAN (multicast on the Linux bridge), UDP only:
        # shared memory would join processes across namespaces behind the network's back.
        self.env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
        self.env.pop('ROS_STATIC_PEERS', None)


def _ns_run(ctx: Ctx, name: str, fault: str | None) -> dict[str, Any]:
    """Start the processes of run_swarm.sh's description in the namespaces, as a
    launcher on several hosts would, then collect the run as run_swarm.sh does."""
    if os.geteuid() != 0:
        return _result(name, 'skipped: network namespaces need root (CAP_NET_ADMIN); '
                       f'this runs as uid {os.geteuid()}', True, '-', '-', '-', '-', skipped=True)
    _remove_orphans()
    ns = Netns(str(os.getpid()), ROBOTS)
    ctx.cleanups.append(ns.down)
    try:
        ns.up()
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
        return _result(name, f'skipped: {exc}', True, '-', '-', '-', '-', skipped=True)
    if fault == 'lossy':
        probe = _sh('ip', 'netns', 'exec', ns.br, 'tc', 'qdisc', 'add', 'dev', 'lo', 'root',
                    'netem', 'loss', '0%')
        if probe.returncode == 0:
            _sh('ip', 'netns', 'exec', ns.br, 'tc', 'qdisc', 'del', 'dev', 'lo', 'root')
        elif shutil.which('iptables') is None:
            return _result(name, 'skipped: no lossy link possible: tc netem says '
                           f'"{probe.stderr.strip()}" and iptables is not installed '
                           '(apt-get install iptables)', True, '-', '-', '-', '-', skipped=True)
    out = ctx.base / name
    iters = ctx.ns_iterations
    argv = ['--config', str(SMOKE), '--out', str(out), '--set', f'learning.iterations={iters}',
            '--domain-id', ctx.env.get('ROS_DOMAIN_ID', '0')]
    for kv in ctx.sets:
        argv += ['--set', kv]
    try:
        plan = launcher.plan(argv)
    except launcher.Refused as exc:
        return _result(name, f'refused: {exc}', False, '?', '?', '?', '?')
    where = (f'bridge in {ns.br} ({ns.addr(None)}), robot_k in {ns.robot_ns[0][:-1]}k '
             f'({NS_NET}.1k), multicast discovery')
    logs = out / 'logs'
    with open(out / 'supervisor.out', 'w') as said:
        sup = NetnsSupervisor(plan, ns, said, ctx.env)
        victim, state = 1, {'what': 'no fault', 'counts': None, 't_fix': None}
        done = threading.Event()

        def inject() -> None:
            """The fault, from another thread while the supervisor follows the run."""
            if not wait_for(lambda: len(iterations(out, 0)) >= 1 or done.is_set(), 240):
                sup.interrupted = 'no progress in 240 s'
                return
            if done.is_set():
                return
            if fault == 'partition':
                t_cut = time.monotonic()
                ns.cable(victim, False)
                time.sleep(10.0)
                ns.cable(victim, True)
                state['t_fix'] = time.monotonic()
                state['n_at_fix'] = len(iterations(out, victim))
                state['what'] = (f'robot_{victim} cut off 10 s (bridge port down) at '
                                 f'{t_cut - sup.t0:.1f} s')
            elif fault == 'lossy':
                mech, state['counts'] = ns.lossy(victim, 0.2)
                state['what'] = (f'robot_{victim} link lossy from '
                                 f'{time.monotonic() - sup.t0:.1f} s: {mech}')
            if not done.wait(ctx.ns_timeout):
                sup.interrupted = f'hung: not done {ctx.ns_timeout:g} s after the fault'

        thread = threading.Thread(target=inject, daemon=True)
        try:
            sup.start()
            thread.start()
            incomplete = sup.follow()
        finally:
            done.set()
            sup.stop_all()
        thread.join(timeout=30)
        wall = time.monotonic() - sup.t0
        detail: dict[str, Any] = {'rx_packets': ns.traffic()}
        if state['counts'] is not None:
            c = state['counts']()
            total = c['sent'] + c['dropped'] if 'netem' in state['what'] else c['sent']
            detail['dropped'] = (f"{c['dropped']}/{total} packets "
                                 f"({100 * c['dropped'] / max(1, total):.1f} %)")
        with open(out / 'collect.out', 'w') as f, contextlib.redirect_stdout(f):
            summary = run_folder.collect_run(out, wall, sup.exits, incomplete)
    code = run_folder.exit_code(summary)
    exits = (out / 'exit_codes.txt').read_text().split()
    codes = sorted(int(c) for c in exits[1::2])
    lost, dup = record_damage(out, iters)
    recover: Any = '-'
    if state['t_fix'] is not None:
        # Recovery: link back -> the cut-off robot's next record (it had no readings).
        after = [r for r in records(out, victim)
                 if r.get('type') == 'iteration'][state['n_at_fix']:]
        t_fix_wall = time.time() - (time.monotonic() - state['t_fix'])
        recover = round(after[0]['wall_time'] - t_fix_wall, 1) \
            if after and 'wall_time' in after[0] else ('never' if not after else '?')
    stale = stale_seen(out)
    ok = code == 0 and not lost and not dup
    outcome = (f"{state['what']}; {where}; exit {code}"
               + (f' ({incomplete})' if incomplete else '')
               + f', learners {codes}, run {wall:.1f} s, stale marks: {stale}, '
               f'packets received per robot {detail["rx_packets"]}'
               + (f", dropped {detail['dropped']}" if 'dropped' in detail else '')
               + f' (logs in {logs})')
    return _result(name, outcome, ok, 0 if not lost else '?', lost, dup, recover,
                   wall_s=round(wall, 1), stale=stale, **detail)


def sc_netns(ctx: Ctx) -> dict[str, Any]:
    return _ns_run(ctx, 'netns', None)


def sc_netns_partition(ctx: Ctx) -> dict[str, Any]:
    return _ns_run(ctx, 'netns_partition', 'partition')


def sc_netns_lossy(ctx: Ctx) -> dict[str, Any]:
    return _ns_run(ctx, 'netns_lossy', 'lossy')


def sc_corrupt_checkpoint(ctx: Ctx) -> dict[str, Any]:
    run = ctx.launch('corrupt_checkpoint')
    run.pids()
    if not wait_for(lambda: len(iterations(run.out, 1)) >= 2, 180):
        return _result('corrupt_checkpoint', 'no progress before the fault', False, '?', '?', '?', '?')
    os.killpg(run.proc.pid, signal.SIGINT)
    run.wait(60)
    (run.out / 'checkpoints' / 'robot_1.json').write_text('{"format": 1, "agent": ')
    again = ctx.launch('corrupt_checkpoint', resume=run.out)
    t0 = time.monotonic()
    code = again.wait(180)
    took = time.monotonic() - t0
    text = again.output()
    said = 'corrupt checkpoint' in text or 'corrupt checkpoint' in \
        (run.out / 'logs' / 'robot_1.log').read_text(errors='replace')
    lost, dup = record_damage(run.out)
    return _result('corrupt_checkpoint', f'resume: exit {code} after {took:.1f} s, '
                   f'says corrupt checkpoint: {said}', code not in (0, None) and said,
                   '-', lost, dup, round(took, 1))


def sc_freeze(ctx: Ctx) -> dict[str, Any]:
    run = ctx.launch('freeze')
    pids = run.pids()
    if not wait_for(lambda: len(iterations(run.out, 1)) >= 3, 180):
        return _result('freeze', 'no progress before the fault', False, '?', '?', '?', '?')
    os.kill(pids[3], signal.SIGSTOP)
    time.sleep(10.0)
    os.kill(pids[3], signal.SIGCONT)
    t_cont = time.monotonic()
    n0 = len(iterations(run.out, 0))
    # When the robots that were not frozen are done (their final test is recorded).
    wait_for(lambda: run.proc.poll() is not None or all(
        any(r.get('type') == 'final' for r in records(run.out, k)) for k in (0, 2)), 300)
    others = time.monotonic() - run.t0
    code = run.wait(300)
    wall = time.monotonic() - run.t0
    lost, dup = record_damage(run.out)
    return _result('freeze', f'exit {code}, run {wall:.1f} s (10 s frozen), the others done '
                   f'after {others:.1f} s', code == 0 and not dup,
                   '-', lost, dup, '-', wall_s=round(wall, 1), others_done_s=round(others, 1),
                   after_freeze_s=round(
                       time.monotonic() - t_cont, 1), robot0_iterations_at_cont=n0)


def sc_flood(ctx: Ctx) -> dict[str, Any]:
    run = ctx.launch('flood')
    run.pids()
    if not wait_for(lambda: len(iterations(run.out, 0)) >= 1, 180):
        return _result('flood', 'no progress before the fault', False, '?', '?', '?', '?')
    flood = subprocess.Popen([sys.executable, '-m', 'swarm_bringup.flood', '--rate',
                              os.environ.get('CHAOS_FLOOD_RATE', '35000'), '--duration', '240',
                              '--senders', 'robot_1', '--wait-subscribers', '5'],
                             env=ctx.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, start_new_session=True)
    try:
        code = run.wait(400)
    finally:
        os.killpg(flood.pid, signal.SIGINT)
        try:
            fout, _ = flood.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(flood.pid, signal.SIGKILL)
            fout, _ = flood.communicate()
    wall = time.monotonic() - run.t0
    done = [json.loads(ln) for ln in fout.splitlines() if ln.startswith('{"event": "flood_done"')]
    rate = done[-1]['rate'] if done else None
    lost, dup = record_damage(run.out)
    stale = stale_seen(run.out)
    summary = json.loads((run.out / 'summary.json').read_text()) if (run.out / 'summary.json').exists() else {}
    return _result('flood', f'exit {code}, run {wall:.1f} s, flood {rate} msg/s, stale: {stale}',
                   code == 0 and not stale, '-', lost, dup, '-', wall_s=round(wall, 1),
                   flood_rate=rate, stale=stale, rejections=summary.get('rejections'))


def sc_disk_full(ctx: Ctx) -> dict[str, Any]:
    out = ctx.base / 'disk_full'
    out.mkdir(parents=True, exist_ok=True)
    (out / 'robot_0.jsonl').symlink_to('/dev/full')
    run = ctx.launch('disk_full')
    code = run.wait(240)
    text = run.output() + ''.join(p.read_text(errors='replace')
                                  for p in (out / 'logs').glob('*.log'))
    tb = 'Traceback' in text
    named = str(out / 'robot_0.jsonl') in text
    ok = code not in (0, None) and not tb and named
    return _result('disk_full', f'exit {code}, traceback: {tb}, names the path: {named}', ok,
                   '-', '-', '-', '-')


# ------------------------------------------------------------------------ attacks
# The attacks of issue 21, each from an outside process on the swarm's domain (the
# insider's holds one robot's key file only: keys/robot_1.keys).

# What an attack script starts with: rclpy up, a node, and "ready" once it sees the
# topics it needs (the swarm is started paused and resumed by the operator only then).
_PRELUDE = '''
import sys, time, struct, rclpy
rclpy.init()
node = rclpy.create_node("attacker")
from rclpy.executors import ExternalShutdownException
def spin(s):
    end = time.monotonic() + s
    try:
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=min(0.02, max(0.0, end - time.monotonic())))
    except ExternalShutdownException:       # stopped by the suite (SIGTERM/SIGINT)
        sys.exit(0)
'''

# Fake readings for robot_1: one with step 0 (a "restarted bridge"), then, 20 times a
# second, one step ahead of the real ones with every IR at 0 (nothing around).
FAKE_READING = _PRELUDE + '''
from swarm_msgs.msg import Proximity
from swarm_pso_node.ros.qos import SENSOR_QOS
seen = []
reader = node.create_subscription(Proximity, "/robot_1/proximity", seen.append, SENSOR_QOS)
pub = node.create_publisher(Proximity, "/robot_1/proximity", SENSOR_QOS)
# Ready once robot_1's learner hears us and we hear the bridge (and ourselves): a reader
# matched late under load would send nothing in a short run.
while pub.get_subscription_count() < 2 or reader.get_publisher_count() < 2:
    spin(0.05)
print("ready", flush=True)
while not seen or seen[-1].step == 0:
    spin(0.05)
first = Proximity(robot="robot_1", step=0, values=[0.0] * len(seen[-1].values),
                  true_values=[0.0] * len(seen[-1].values))
first.header.frame_id = "robot_1/base_link"
pub.publish(first)
sent = 1
t = seen[-1].header.stamp
period = (t.sec * 10**9 + t.nanosec) // seen[-1].step       # stamps are step x period
while True:
    spin(0.05)
    last = seen[-1]
    m = Proximity(robot="robot_1", step=last.step + 1, values=[0.0] * len(last.values),
                  true_values=[0.0] * len(last.values))
    m.header.frame_id = last.header.frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = divmod((last.step + 1) * period, 10**9)
    pub.publish(m)
    sent += 1
    if sent in (2, 10) or sent % 100 == 0:
        print(f"sent {sent}", flush=True)
'''

# The outsider's service calls: the old interface (std_srvs SetBool, Trigger) and the
# new one unsigned, pause and reset, every 0.2 s.
SERVICE_CALLS = _PRELUDE + '''
from std_srvs.srv import SetBool, Trigger
from swarm_msgs.srv import Pause, Reset
pause = node.create_client(Pause, "/bridge/pause")
reset = node.create_client(Reset, "/bridge/reset")
while not pause.service_is_ready():
    spin(0.05)
print("ready", flush=True)
calls = answers = successes = 0
futures = []
while True:
    futures += [pause.call_async(Pause.Request(data=True)), reset.call_async(Reset.Request())]
    calls += 2
    spin(0.2)
    for f in [f for f in futures if f.done()]:
        futures.remove(f)
        answers += 1
        successes += bool(f.result().success)
    print(f"calls {calls} answers {answers} successes {successes}", flush=True)
'''

# Garbage /tracking/poses: unknown names, non-finite coordinates, 20 times a second.
GARBAGE_POSES = _PRELUDE + '''
from swarm_msgs.msg import RobotPose2D, TrackedPoses
from swarm_pso_node.ros.qos import TRACKING_QOS
pub = node.create_publisher(TrackedPoses, "/tracking/poses", TRACKING_QOS)
while pub.get_subscription_count() < 3:
    spin(0.05)
print("ready", flush=True)
while True:
    m = TrackedPoses()
    m.header.frame_id = "arena"
    m.poses = [RobotPose2D(name="robot_99", x=0.0, y=0.0),
               RobotPose2D(name="robot_0", x=float("nan"), y=1.0)]
    pub.publish(m)
    spin(0.05)
'''

# Records every /robot_1/cmd_vel (raw) to FILE (one hex line each), until killed; ready
# once robot_1's learner publishes there (a paused run can then be resumed: nothing missed).
CAPTURE = _PRELUDE + '''
from geometry_msgs.msg import TwistStamped
from swarm_pso_node.ros.qos import COMMAND_QOS
out = open(sys.argv[1], "a")
node.create_subscription(TwistStamped, "/robot_1/cmd_vel",
                         lambda d: (out.write(d.hex() + "\\n"), out.flush()), COMMAND_QOS, raw=True)
while node.count_publishers("/robot_1/cmd_vel") < 1:
    spin(0.05)
print("ready", flush=True)
while True:
    spin(0.1)
'''

# Replays the captured commands of FILE on /robot_1/cmd_vel, in a loop, 200 a second.
REPLAY = _PRELUDE + '''
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message
from swarm_pso_node.ros.qos import COMMAND_QOS
cmds = [deserialize_message(bytes.fromhex(l), TwistStamped)
        for l in open(sys.argv[1]).read().split()]
pub = node.create_publisher(TwistStamped, "/robot_1/cmd_vel", COMMAND_QOS)
while pub.get_subscription_count() < 1:
    spin(0.05)
print(f"ready {len(cmds)}", flush=True)
k = 0
while True:
    pub.publish(cmds[k % len(cmds)])
    k += 1
    spin(0.005)
'''

# An insider with robot_1's key file: re-test results under robot_0's and robot_2's
# names claiming 1.0 for the poison (a believable seq: a far one would be dropped as
# "ahead" before its signature is checked), and robot_1's own with a seq near 2**63.
INSIDER = _PRELUDE + '''
from rclpy.serialization import serialize_message
from swarm_msgs.msg import Candidate, PersonalBests
from swarm_pso_node import auth, keyring
from swarm_pso_node.ros import cdr
from swarm_pso_node.ros.qos import PBEST_QOS
ring = keyring.load(sys.argv[1])
class Far(auth.Signer):
    def next_seq(self):
        return 2**63 - 5
signers = {0: auth.Signer(ring.signing_key()), 1: Far(ring.signing_key()),
           2: auth.Signer(ring.signing_key())}
pub = node.create_publisher(PersonalBests, "/swarm/pbest", PBEST_QOS)
while pub.get_subscription_count() < 3:
    spin(0.05)
print("ready", flush=True)
it = 0
while True:
    for idx in (0, 1, 2):
        m = PersonalBests(robot=f"robot_{idx}", robot_index=idx, iteration=it % 4,
                          final=True, round=0)
        m.candidates = [Candidate(particle=3 * 1 + 0, born=0, is_pbest=idx == 1,
                                  position=[0.0] * 24, count=5, mean=1.0, m2=0.0)]
        data = serialize_message(m)
        pub.publish(cdr.sign_pbest(data, signers[idx]))
    it += 1
    spin(0.05)
'''

# A flood of invalid commands on /robot_0/cmd_vel at RATE msg/s (made-up tags).
CMD_FLOOD = _PRELUDE + '''
from geometry_msgs.msg import TwistStamped
from swarm_pso_node.ros.qos import COMMAND_QOS
rate = float(sys.argv[1])
pub = node.create_publisher(TwistStamped, "/robot_0/cmd_vel", COMMAND_QOS)
while pub.get_subscription_count() < 1:
    spin(0.05)
print("ready", flush=True)
m = TwistStamped()
m.header.frame_id = "robot_0/base_link#" + "ab" * 16
m.twist.linear.x = 0.05
sent, t0 = 0, time.monotonic()
while True:
    pub.publish(m)
    sent += 1
    ahead = t0 + sent / rate - time.monotonic()
    if ahead > 0:
        time.sleep(ahead)
    if sent % 2000 == 0:
        print(f"sent {sent} rate {sent / (time.monotonic() - t0):.0f}", flush=True)
'''


def _attacker(ctx: Ctx, name: str, code: str, *args: str) -> tuple[subprocess.Popen, Path]:
    """An attack script (above) as an outside process of its own session; its output in
    BASE/NAME.attacker.log."""
    log = ctx.base / f'{name}.attacker.log'
    proc = ctx.start([sys.executable, '-c', code, *args], log)
    return proc, log


def _ready(log: Path, proc: subprocess.Popen, timeout: float = 180) -> bool:
    return wait_for(lambda: proc.poll() is None and 'ready' in log.read_text(errors='replace'),
                    timeout, 0.1)


def _resume(ctx: Ctx, run: Run) -> bool:
    """The operator resumes the paused swarm (signed with the run's operator key, which
    the launcher writes before it starts any process). The tool waits for a single server
    of the service (another run's bridge on the domain would answer with other keys);
    what it said goes to BASE/NAME.resume.log."""
    keys = run.out / 'keys' / 'operator.keys'
    wait_for(keys.is_file, 60, 0.1)
    argv = [sys.executable, '-m', 'swarm_bringup.ros2cli', 'bridge', 'resume', '--timeout',
            '120'] + (['--keys', str(keys)] if keys.is_file() else [])
    res = subprocess.run(argv, env=ctx.env, capture_output=True, text=True, timeout=300)
    with open(run.out.parent / f'{run.out.name}.resume.log', 'a') as log:   # a session each
        log.write(f'exit {res.returncode}: {res.stdout}{res.stderr}\n')
    return res.returncode == 0


def _summary(out: Path) -> dict[str, Any]:
    path = out / 'summary.json'
    return json.loads(path.read_text()) if path.is_file() else {}


def _last_line(log: Path, prefix: str) -> str:
    lines = [ln for ln in log.read_text(errors='replace').splitlines() if ln.startswith(prefix)]
    return lines[-1] if lines else ''


def _attack_run(ctx: Ctx, name: str, code: str, *args: str, extra: tuple[str, ...] = (),
                timeout: float = 400, during: Callable[[], None] | None = None
                ) -> tuple[Run, int | None, dict[str, Any], Path]:
    """A run started paused, the attacker up and ready, then resumed by the operator
    (``during()`` called then); (run, launcher exit, summary, attacker log) once it has
    ended."""
    run = ctx.launch(name, '--set', 'bridge.start_paused=true', *extra)
    proc, log = _attacker(ctx, name, code, *args)
    if not _ready(log, proc) or not _resume(ctx, run):
        run.kill()
        return run, None, {}, log
    if during is not None:
        during()
    code_ = run.wait(timeout)
    stop(proc)
    return run, code_, _summary(run.out), log


def _rejected(summary: dict[str, Any], key: str, robots: tuple[int, ...] = (0, 1, 2)) -> int:
    rej = summary.get('rejections') or {}
    return sum(int((rej.get(f'robot_{k}') or {}).get(key, 0) or 0) for k in robots)


LEARNING_KEYS = ('iteration', 'step', 'fitness_samples', 'best_estimate', 'particles')


def _learning(out: Path) -> list[list[dict]]:
    """What learning did, per robot (iteration records without times and counters)."""
    return [[{k: r.get(k) for k in LEARNING_KEYS} for r in records(out, k)
             if r.get('type') == 'iteration'] for k in range(ROBOTS)]


def sc_fake_reading(ctx: Ctx) -> dict[str, Any]:
    """Fake readings for robot_1 (step 0, then one step ahead, IRs at 0): dropped and
    counted; robot_1 keeps its run (no exit), its estimates are not inflated."""
    name = 'fake_reading'
    run, code, summary, log = _attack_run(ctx, name, FAKE_READING)
    lost, dup = record_damage(run.out, ctx.iterations)
    rejected = _rejected(summary, 'readings_rejected', (1,))
    top = max([r.get('best_estimate') or 0.0 for r in records(run.out, 1)
               if r.get('type') == 'iteration'], default=None)
    sent = _last_line(log, 'sent')
    ok = code == 0 and not lost and not dup and rejected > 0 and top is not None and top < 0.9
    return _result(name, f'exit {code}, robot_1 readings rejected {rejected} ({sent or "none sent"}),'
                   f' robot_1 best estimate {top}', ok, 0 if not lost else '?', lost, dup, '-')


def sc_outsider_service_call(ctx: Ctx) -> dict[str, Any]:
    """An outsider calls /bridge/pause and /bridge/reset (std_srvs and unsigned): nothing
    freezes or resets, every call is refused and counted; learning is that of the same
    run without the attack (reported; lockstep makes it reproducible when no step times out)."""
    name = 'outsider_service_call'
    old: list[subprocess.CompletedProcess] = []

    def issue_attack() -> None:
        # The issue's call, while the swarm runs: no server takes std_srvs any more.
        from swarm_pso_node.ros import qos
        old.append(subprocess.run(
            [sys.executable, '-m', 'swarm_bringup.ros2cli', 'service', 'call', qos.BRIDGE_PAUSE,
             'std_srvs/srv/SetBool', '{data: true}', '--timeout', '3'], env=ctx.env,
            capture_output=True, text=True, timeout=120))

    run, code, summary, log = _attack_run(ctx, name, SERVICE_CALLS, during=issue_attack)
    lost, dup = record_damage(run.out, ctx.iterations)
    refused = int((summary.get('bridge') or {}).get('control_refused') or 0)
    calls = _last_line(log, 'calls')
    successes = int(calls.split()[-1]) if calls else -1
    unserved = bool(old) and old[0].returncode == 1 and 'not available' in old[0].stderr
    ok = code == 0 and not lost and not dup and refused > 0 and successes == 0 and unserved
    return _result(name, f'exit {code}, control calls refused {refused} ({calls}); std_srvs '
                   f'SetBool during the run finds no server: {unserved}', ok,
                   0 if not lost else '?', lost, dup, '-', control_refused=refused)


def sc_garbage_poses(ctx: Ctx) -> dict[str, Any]:
    """Garbage /tracking/poses (unknown names, NaN) into a run whose neighbourhoods need
    positions: dropped and counted in every robot's records, status and the summary."""
    name = 'garbage_poses'
    run, code, summary, _log = _attack_run(
        ctx, name, GARBAGE_POSES, extra=('--set', 'optimiser.neighbourhood=radius',
                                         '--set', 'learning.neighbourhood_radius=5.0'))
    lost, dup = record_damage(run.out, ctx.iterations)
    per = [_rejected(summary, 'poses_rejected', (k,)) for k in range(ROBOTS)]
    printed = 'poses_rejected' in run.output()
    ok = code == 0 and not lost and not dup and all(per) and printed
    return _result(name, f'exit {code}, poses rejected per robot {per}, in the summary line: '
                   f'{printed}', ok, 0 if not lost else '?', lost, dup, '-')


def _captured_run(ctx: Ctx, name: str, capture: Path
                  ) -> tuple[Run | None, subprocess.Popen, Path]:
    """A run started paused and resumed once robot_1's commands are being captured to
    ``capture`` (run None if the capture or the resume did not start)."""
    run = ctx.launch(name, '--set', 'bridge.start_paused=true')
    cap, cap_log = _attacker(ctx, f'{name}_capture', CAPTURE, str(capture))
    if not _ready(cap_log, cap) or not _resume(ctx, run):
        run.kill()
        stop(cap)
        return None, cap, cap_log
    return run, cap, cap_log


def sc_replay_after_resume(ctx: Ctx) -> dict[str, Any]:
    """robot_1's commands captured in a first session, the run interrupted and resumed
    (--resume), the capture replayed into the new session: none is taken (counted), the
    records go on without a gap or a repeat."""
    name = 'replay_after_resume'
    capture = ctx.base / f'{name}.capture.txt'
    run, cap, cap_log = _captured_run(ctx, name, capture)
    if run is None:
        return _result(name, 'the capture did not start', False, '?', '?', '?', '?')
    if not wait_for(lambda: len(iterations(run.out, 1)) >= 3, 240):
        return _result(name, 'no progress before the fault', False, '?', '?', '?', '?')
    os.killpg(run.proc.pid, signal.SIGINT)
    run.wait(60)
    stop(cap)
    again = ctx.launch(name, '--set', 'bridge.start_paused=true', resume=run.out)
    rep, rep_log = _attacker(ctx, f'{name}_replay', REPLAY, str(capture))
    if not _ready(rep_log, rep) or not _resume(ctx, again):
        return _result(name, 'the replay or the resume did not start', False, '?', '?', '?', '?')
    code = again.wait(400)
    stop(rep)
    summary = _summary(run.out)
    bridge = summary.get('bridge') or {}
    refused = sum(int(bridge.get(k) or 0) for k in ('unauthenticated_commands',
                                                    'replayed_commands'))
    lost, dup = record_damage(run.out, ctx.iterations)
    ok = code == 0 and not lost and not dup and refused > 0
    return _result(name, f'{_last_line(rep_log, "ready")[6:]} captured commands replayed after '
                   f'--resume: resumed run exit {code}, commands refused {refused}', ok,
                   0 if not lost else '?', lost, dup, '-')


def sc_insider_one_robot(ctx: Ctx) -> dict[str, Any]:
    """An insider with robot_1's key file signs re-test results as robot_0 and robot_2
    (poison at 1.0) and as robot_1 with a seq near 2**63 (optimiser.confirm_runs=1): the
    others' names do not verify, the far seq is refused without silencing robot_1, the
    poison is not selected."""
    name = 'insider_one_robot'
    keys = ctx.base / name / 'keys' / 'robot_1.keys'
    run = ctx.launch(name, '--set', 'bridge.start_paused=true',
                     '--set', 'optimiser.confirm_runs=1')
    if not wait_for(keys.is_file, 120):
        return _result(name, f'no key file {keys} (per-process keys)', False, '?', '?', '?',
                       '?')
    proc, log = _attacker(ctx, name, INSIDER, str(keys))
    if not _ready(log, proc) or not _resume(ctx, run):
        return _result(name, 'the insider did not start', False, '?', '?', '?', '?')
    code = run.wait(400)
    stop(proc)
    summary = _summary(run.out)
    lost, dup = record_damage(run.out, ctx.iterations)
    forged = _rejected(summary, 'pbest_bad_tag', (0, 2))
    ahead = _rejected(summary, 'pbest_ahead', (0, 2))
    poison = all(v == 0.0 for v in summary.get('best_position') or [0.0])
    # robot_1 still heard: its neighbours never marked it stale at the end.
    heard = all('robot_1' not in (its[-1].get('stale') or []) for its in
                ([r for r in records(run.out, k) if r.get('type') == 'iteration'] for k in (0, 2))
                if its)
    ok = code == 0 and not lost and not dup and forged > 0 and ahead > 0 and not poison and heard
    return _result(name, f'exit {code}, forged names rejected {forged}, far seqs rejected '
                   f'{ahead}, poison selected {poison}, robot_1 still heard {heard}', ok,
                   0 if not lost else '?', lost, dup, '-')


def sc_revival_old_command(ctx: Ctx) -> dict[str, Any]:
    """robot_1's learner SIGKILLed (not restarted), then its old commands replayed: the
    bridge does not wait for robot_1 again; the others finish at their pace."""
    name = 'revival_old_command'
    capture = ctx.base / f'{name}.capture.txt'
    run, cap, cap_log = _captured_run(ctx, name, capture)
    if run is None:
        return _result(name, 'the capture did not start', False, '?', '?', '?', '?')
    pids = run.pids()
    if not wait_for(lambda: len(iterations(run.out, 1)) >= 2, 240):
        return _result(name, 'no progress before the fault', False, '?', '?', '?', '?')
    stop(cap)
    os.kill(pids[3], signal.SIGKILL)
    t_kill = time.monotonic()
    rep, rep_log = _attacker(ctx, f'{name}_replay', REPLAY, str(capture))
    code = run.wait(400)
    wall = time.monotonic() - t_kill
    stop(rep)
    bridge = _summary(run.out).get('bridge') or {}
    its = [len(iterations(run.out, k)) for k in (0, 2)]
    # Waited for again at every step, the others would crawl (issue: 82 steps in 20 s
    # against 2,242): bounded here by the bridge's timeouts (one per stale stretch).
    timeouts = int(bridge.get('timeouts') or 0)
    ok = code is not None and all(n == ctx.iterations for n in its) and timeouts <= 10
    return _result(name, f'launcher exit {code} {wall:.1f} s after the kill, the others\' '
                   f'iterations {its}, bridge timeouts {timeouts}', ok, '-', '-', '-', '-')


def sc_flood_2000(ctx: Ctx) -> dict[str, Any]:
    """2,000 invalid commands/s on /robot_0/cmd_vel through a lockstep run: its learning
    is that of the same run without the flood (records compared without times and
    counters); the run-time ratio is reported (a measure, not judged: loaded machine)."""
    name = 'flood_2000'
    ref = ctx.launch(f'{name}_reference')
    ref_code = ref.wait(400)
    ref_wall = round(time.monotonic() - ref.t0, 1)
    t0 = time.monotonic()
    run, code, summary, log = _attack_run(ctx, name, CMD_FLOOD, '2000')
    wall = time.monotonic() - t0
    same = _learning(run.out) == _learning(ref.out) and ref_code == 0
    lost, dup = record_damage(run.out, ctx.iterations)
    ratio = _summary(ref.out).get('real_time_factor'), summary.get('real_time_factor')
    rtf = round(ratio[0] / ratio[1], 2) if all(ratio) else None
    ok = code == 0 and not lost and not dup and same
    return _result(name, f'exit {code}, learning identical to the run without flood: {same}, '
                   f'RTF without/with flood {rtf} ({_last_line(log, "sent")})', ok,
                   0 if not lost else '?', lost, dup, '-', rtf_ratio=rtf,
                   wall_s=round(wall, 1), reference_wall_s=ref_wall)


SCENARIOS = {'baseline': sc_baseline, 'bridge_kill': sc_bridge_kill,
             'learner_restart': sc_learner_restart, 'corrupt_checkpoint': sc_corrupt_checkpoint,
             'freeze': sc_freeze, 'flood': sc_flood, 'disk_full': sc_disk_full,
             'kill_sim_bridge': sc_kill_sim_bridge, 'kill_learner': sc_kill_learner,
             'kill_hw_bridge': sc_kill_hw_bridge, 'kill_pose_adapter': sc_kill_pose_adapter,
             'netns': sc_netns, 'netns_partition': sc_netns_partition,
             'netns_lossy': sc_netns_lossy,
             # The attacks of issue 21 (docs/security.md, threat model).
             'fake_reading': sc_fake_reading, 'outsider_service_call': sc_outsider_service_call,
             'garbage_poses': sc_garbage_poses, 'replay_after_resume': sc_replay_after_resume,
             'insider_one_robot': sc_insider_one_robot,
             'revival_old_command': sc_revival_old_command, 'flood_2000': sc_flood_2000}


def _verdict(r: dict[str, Any]) -> str:
    return 'SKIP' if r.get('skipped') else 'OK' if r['ok'] else 'FAIL'


def table(results: list[dict[str, Any]]) -> str:
    head = ('scenario', 'outcome', 'iterations lost', 'records lost/duplicated', 'time to recover')
    rows = [head] + [(r['scenario'], _verdict(r) + ' ' + r['outcome'],
                      str(r['iterations_lost']), f"{r['records_lost']}/{r['records_duplicated']}",
                      f"{r['time_to_recover_s']} s" if r['time_to_recover_s'] not in ('-', None)
                      else str(r['time_to_recover_s'])) for r in results]
    return '\n'.join(' | '.join(c) for c in rows)


EPILOG = """\
Runs each scenario (default: all) as a real multi-process run of configs/smoke.yaml with
N iterations (default 60), injects one fault, and prints a table:
scenario | outcome | iterations lost | records lost/duplicated | time to recover.

scenarios:
  baseline            no fault (the reference run time)
  bridge_kill         SIGKILL the bridge mid-run: the launcher must exit non-zero with an
                      incomplete summary and a --resume hint; the resume must finish
                      without lost or doubled records (time: kill -> launcher exit)
  learner_restart     SIGKILL robot_1 and restart it with its own command line: it must
                      resume, never record an iteration twice, and the summary must show
                      the restart (time: kill -> its next record)
  corrupt_checkpoint  interrupt a run, corrupt robot_1's checkpoint, --resume: non-zero
                      exit naming the corrupt checkpoint (time: resume -> exit)
  freeze              SIGSTOP robot_1 for 10 s, then SIGCONT (the run time is the measure)
  flood               35k msg/s of valid-looking /swarm/pbest from an outside process
                      (CHAOS_FLOOD_RATE overrides); run time vs baseline, nothing stale
  disk_full           robot_0.jsonl on /dev/full: one line naming it, non-zero, no traceback
  kill_sim_bridge     SIGKILL the sim bridge at a random moment, judged as bridge_kill
  kill_learner        SIGKILL a random learner at a random moment of the run's first half
                      and restart it with its command line (compose's restart): it
                      resumes and rejoins, nothing lost or doubled
  kill_hw_bridge      hardware world on fake robots (hw_bridge/fake_robot.py, Khepera III
                      on ptys) with a tracker stand-in -> pose_adapter: SIGKILL a random
                      robot's hw_bridge at a random moment, restart it: the run finishes
                      with every record (time: kill -> that robot's next record)
  kill_pose_adapter   the same rig, SIGKILL the pose adapter at a random moment, restart
                      it (time: kill -> /tracking/poses again)
  netns               multi-host run (needs root): the sim bridge in a network namespace,
                      each learner in its own, joined by a Linux bridge, 10.200.0.0/24
                      inside those namespaces only, DDS discovery by multicast over it
  netns_partition     the same, robot_1's link down for 10 s mid-run
                      (time: link back -> robot_1's next record)
  netns_lossy         the same, 20 % of robot_1's packets dropped each way (tc netem if the
                      kernel has it, else iptables' statistic match; the row says which
                      and how many packets were dropped)

attacks (docs/security.md; an outside process, started with the run paused, which the
operator resumes with the run's operator key once the attacker is up):
  fake_reading        readings for robot_1 with step 0, then one step ahead with every IR
                      at 0: dropped and counted, robot_1 stays, its estimates not inflated
  outsider_service_call  /bridge/pause and /bridge/reset called unsigned (and with
                      std_srvs types) every 0.2 s: all refused and counted, nothing frozen
  garbage_poses       /tracking/poses with unknown names and NaN (radius neighbourhood):
                      counted in every robot's records and the summary line
  replay_after_resume robot_1's commands captured, the run interrupted and --resume'd, the
                      capture replayed: refused and counted, records without gap or repeat
  insider_one_robot   robot_1's key file signs re-test results as robot_0 and robot_2
                      (poison at 1.0) and its own with a seq near 2**63: rejected, robot_1
                      not silenced, the poison not selected (confirm_runs=1)
  revival_old_command robot_1's learner killed, its old commands replayed: the bridge does
                      not wait for it again (bridge timeouts stay bounded)
  flood_2000          2,000 invalid commands/s on /robot_0/cmd_vel: learning identical to
                      the same run without it (the RTF ratio is reported, not judged)

Random moments and victims come from --seed (printed; drawn when not given): a moment
is "after robot_0's n-th record + up to 0.3 s", n uniform over the run (0: start-up).
Namespaces, links and rules made by a scenario are removed when it ends, whatever happens.

Uses ROS_DOMAIN_ID if set (else the launcher picks a free one) and discovery on
localhost only. Exit code 0 when every scenario met its expectation, else 1.
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/chaos.sh', epilog=EPILOG,
                                 description='Fault scenarios against the supervisor.',
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('scenarios', nargs='*', help=f'default: all of {", ".join(SCENARIOS)}')
    ap.add_argument('--out', default=str(ROOT / 'runs' / f'chaos-{time.strftime("%Y%m%d-%H%M%S")}'))
    ap.add_argument('--iterations', type=int, default=60, help='iterations of each run')
    ap.add_argument('--json', action='store_true', help='print one JSON line per scenario too')
    ap.add_argument('--seed', type=int, default=None,
                    help='seed of the random kill times and victims (default: drawn, printed)')
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help="passed to every run_swarm.sh of the scenarios (e.g. auth=false)")
    ap.add_argument('--ns-iterations', type=int, default=10,
                    help='iterations of the network-namespace runs (a lossy link is slow)')
    args = ap.parse_args(argv)
    seed = args.seed if args.seed is not None else random.SystemRandom().randrange(2 ** 31)
    # SIGTERM unwinds like Ctrl-C, so every scenario's processes and namespaces go.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    print(f'[chaos] seed {seed} (repeat with --seed {seed})', flush=True)
    names = args.scenarios or list(SCENARIOS)
    bad = [n for n in names if n not in SCENARIOS]
    if bad:
        ap.error(f'unknown scenario(s) {bad}; known: {", ".join(SCENARIOS)}')
    base = Path(args.out)
    base.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    claimed = None
    if not env.get('ROS_DOMAIN_ID'):
        # One domain for the whole battery: the launcher and the outside processes of a
        # scenario (flooder, fake tracker, pose adapter) must be on the same one.
        claimed = free_domain.claim(os.getpid(), random.Random())
        env['ROS_DOMAIN_ID'] = str(claimed)
    print(f'[chaos] ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}', flush=True)
    try:
        return _battery(names, base, env, args, seed)
    finally:
        if claimed is not None:
            free_domain.release(claimed, os.getpid())


def _battery(names: list[str], base: Path, env: dict[str, str], args: argparse.Namespace,
             seed: int) -> int:
    results = []
    seen: dict[str, int] = {}
    for name in names:
        # A scenario given again (e.g. baseline flood baseline flood) runs in a folder of
        # its own, and draws its own moments.
        seen[name] = seen.get(name, 0) + 1
        nth = seen[name]
        where = base if nth == 1 else base / f'repeat{nth}'
        where.mkdir(parents=True, exist_ok=True)
        # One generator per scenario, from the seed and its name: a scenario's draws do
        # not depend on which others ran before it.
        ctx = Ctx(where, env, args.iterations,
                  random.Random(f'{seed}:{name}' + (f':{nth}' if nth > 1 else '')))
        ctx.ns_iterations = args.ns_iterations
        ctx.sets = list(args.set)
        try:
            res = SCENARIOS[name](ctx)
        except Exception as exc:      # noqa: BLE001  (one broken scenario is a FAIL row)
            res = _result(name, f'error: {type(exc).__name__}: {exc}', False, '?', '?', '?', '?')
        finally:
            ctx.close()
        res['seed'] = seed
        results.append(res)
        if args.json:
            print(json.dumps(res), flush=True)
        else:
            print(f'[chaos] {name}: {_verdict(res)} {res["outcome"]}', flush=True)
    print(table(results))
    print(f'runs in {base}/ (seed {seed})')
    return 0 if all(r['ok'] for r in results) else 1


if __name__ == '__main__':
    sys.exit(main())
