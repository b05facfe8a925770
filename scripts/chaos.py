"""Fault scenarios against scripts/run_swarm.sh (see scripts/chaos.sh --help).

Each scenario starts a real multi-process run of configs/smoke.yaml (more iterations),
injects one fault and judges the outcome from what an operator sees: the launcher's exit
code and output, summary.json, and the records in robot_<k>.jsonl. Processes are started
in their own session and killed by PID (process group) whatever happens.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parents[1]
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
    def __init__(self, base: Path, env: dict[str, str], iterations: int) -> None:
        self.base = base
        self.env = env
        self.iterations = iterations
        self.runs: list[Run] = []

    def launch(self, name: str, *extra: str, resume: Path | None = None) -> Run:
        out = self.base / name
        args = ['--config', str(SMOKE)]
        if resume is not None:
            args += ['--resume', str(resume)]
        else:
            args += ['--out', str(out), '--set', f'learning.iterations={self.iterations}']
        if self.env.get('ROS_DOMAIN_ID'):
            args += ['--domain-id', self.env['ROS_DOMAIN_ID']]
        log = self.base / f'{name}{"_resume" if resume else ""}.out'
        run = Run(resume or out, [*args, *extra], self.env, log)
        self.runs.append(run)
        return run

    def close(self) -> None:
        for r in self.runs:
            r.kill()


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
    run = ctx.launch('bridge_kill')
    pids = run.pids()
    if not wait_for(lambda: len(iterations(run.out, 0)) >= 3, 180):
        return _result('bridge_kill', 'no progress before the fault', False, '?', '?', '?', '?')
    before = {k: len(iterations(run.out, k)) for k in range(ROBOTS)}
    os.kill(pids[1], signal.SIGKILL)
    t_kill = time.monotonic()
    code = run.wait(120)
    detect = time.monotonic() - t_kill
    out_text = run.output()
    if code is None:
        run.kill()
        lost, dup = record_damage(run.out)
        return _result('bridge_kill', 'launcher still running 120 s after the kill (hang)',
                       False, '?', lost, dup, '> 120')
    summary = {}
    if (run.out / 'summary.json').exists():
        summary = json.loads((run.out / 'summary.json').read_text())
    hint = re.search(r'--resume \S+', out_text) is not None
    incomplete = summary.get('complete') is False
    # Continue the run as the launcher says, check nothing was lost or doubled.
    again = ctx.launch('bridge_kill', resume=run.out)
    code2 = again.wait(300)
    lost, dup = record_damage(run.out, ctx.iterations)
    after_kill = {k: len(iterations(run.out, k)) for k in range(ROBOTS)}
    its_lost = sum(1 for k in range(ROBOTS) if after_kill[k] >= before[k])  # in-progress its
    ok = code not in (0, None) and incomplete and hint and code2 == 0 and not lost and not dup
    return _result('bridge_kill', f'launcher exit {code} after {detect:.1f} s, incomplete='
                   f'{incomplete}, resume hint={hint}; resumed: exit {code2}', ok,
                   f'<= {its_lost} (in progress)', lost, dup, round(detect, 1))


def _cmdline(pid: int) -> list[str]:
    return [a.decode() for a in Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0') if a]


def sc_learner_restart(ctx: Ctx) -> dict[str, Any]:
    run = ctx.launch('learner_restart')
    pids = run.pids()
    if not wait_for(lambda: len(iterations(run.out, 1)) >= 3, 180):
        return _result('learner_restart', 'no progress before the fault', False, '?', '?', '?', '?')
    cmd = _cmdline(pids[3])
    env = dict(ctx.env)
    os.kill(pids[3], signal.SIGKILL)
    t_kill = time.monotonic()
    n_before = len(iterations(run.out, 1))
    log = open(run.out / 'logs' / 'robot_1.restarted.log', 'w')
    again = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                             start_new_session=True)
    try:
        got = wait_for(lambda: len(iterations(run.out, 1)) > n_before, 120)
        recover = time.monotonic() - t_kill if got else None
        code = run.wait(300)
        try:
            again.wait(timeout=60)
        except subprocess.TimeoutExpired:
            pass
    finally:
        if again.poll() is None:
            os.killpg(again.pid, signal.SIGKILL)
            again.wait()
        log.close()
    lost, dup = record_damage(run.out)
    its = iterations(run.out, 1)
    went_back = any(b <= a for a, b in zip(its, its[1:]))
    summary = json.loads((run.out / 'summary.json').read_text()) if (run.out / 'summary.json').exists() else {}
    restarts = summary.get('restarts')
    ok = code is not None and not dup and not went_back and bool(restarts)
    return _result('learner_restart', f'launcher exit {code}; robot_1 iterations go back: '
                   f'{went_back}; summary restarts: {restarts}', ok,
                   1 if recover else '?', lost, dup,
                   round(recover, 1) if recover else 'never')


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


SCENARIOS = {'baseline': sc_baseline, 'bridge_kill': sc_bridge_kill,
             'learner_restart': sc_learner_restart, 'corrupt_checkpoint': sc_corrupt_checkpoint,
             'freeze': sc_freeze, 'flood': sc_flood, 'disk_full': sc_disk_full}


def table(results: list[dict[str, Any]]) -> str:
    head = ('scenario', 'outcome', 'iterations lost', 'records lost/duplicated', 'time to recover')
    rows = [head] + [(r['scenario'], ('OK ' if r['ok'] else 'FAIL ') + r['outcome'],
                      str(r['iterations_lost']), f"{r['records_lost']}/{r['records_duplicated']}",
                      f"{r['time_to_recover_s']} s" if r['time_to_recover_s'] not in ('-', None)
                      else str(r['time_to_recover_s'])) for r in results]
    return '\n'.join(' | '.join(c) for c in rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/chaos.sh', description=__doc__)
    ap.add_argument('scenarios', nargs='*', help=f'default: all of {", ".join(SCENARIOS)}')
    ap.add_argument('--out', default=str(ROOT / 'runs' / f'chaos-{time.strftime("%Y%m%d-%H%M%S")}'))
    ap.add_argument('--iterations', type=int, default=60, help='iterations of each run')
    ap.add_argument('--json', action='store_true', help='print one JSON line per scenario too')
    args = ap.parse_args(argv)
    names = args.scenarios or list(SCENARIOS)
    bad = [n for n in names if n not in SCENARIOS]
    if bad:
        ap.error(f'unknown scenario(s) {bad}; known: {", ".join(SCENARIOS)}')
    base = Path(args.out)
    base.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    results = []
    for name in names:
        ctx = Ctx(base, env, args.iterations)
        try:
            res = SCENARIOS[name](ctx)
        finally:
            ctx.close()
        results.append(res)
        if args.json:
            print(json.dumps(res), flush=True)
        else:
            print(f'[chaos] {name}: {"OK" if res["ok"] else "FAIL"} {res["outcome"]}', flush=True)
    print(table(results))
    print(f'runs in {base}/')
    return 0 if all(r['ok'] for r in results) else 1


if __name__ == '__main__':
    sys.exit(main())
