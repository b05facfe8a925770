"""A run folder's life around the processes: prepare it, follow it, collect it.

The supervisor (``launcher.py``) calls these in-process; the subcommands are for the
compose files (``prepare``), the chaos suite's multi-host runs and by hand (``collect``):

    python -m swarm_bringup.run prepare --out DIR [--config F] [--robots N] [--set k=v ...]
    python -m swarm_bringup.run collect DIR [--wall SECONDS] [--exit-codes FILE]
    python -m swarm_bringup.run inprocess|batch DIR

It only writes and reads files (it never imports rclpy). ``prepare`` writes the run's
key files for the ros engine with ``auth`` on: one per process, ``keys/<owner>.keys``
(swarm_pso_node/keyring.py: a learner's holds its own keys and the others' public keys
only), kept when present so that a resumed node keeps its keys, all made anew when robots
were added.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Callable

import yaml

from swarm_pso_node import keyring
from swarm_pso_node.learning import experiment, plugins
from swarm_pso_node.learning.results import (CheckpointError, atomic_write_text, read_records,
                                             records_complete)
from swarm_pso_node.learning.run_folder import collect, read_run, write_run
from swarm_pso_node.learning.robot_profile import load_profile

from sim_bridge import bridge_params

EXIT_OK, EXIT_ROBOTS_FAILED, EXIT_CONFIG, EXIT_INCOMPLETE, EXIT_OUTPUT = 0, 1, 2, 3, 4


def _profile_dict(profile) -> dict[str, Any]:
    from dataclasses import asdict
    d = asdict(profile)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def resolve(config: str | None, robots: int | None = None, seed: int | None = None,
            world: str | None = None, resume: str | None = None,
            sets: list[str] | None = None, engine: str = 'ros') -> dict[str, Any]:
    """The run's experiment, validated (ValueError, one line); writes nothing."""
    overrides = list(sets or [])
    if resume:
        exp = read_run(resume)
        for o in overrides:
            experiment.apply_override(exp, o)
        exp = experiment.validate(exp)
    else:
        if robots is not None:
            overrides.append(f'robots={robots}')
        if seed is not None:
            overrides.append(f'seed={seed}')
        exp = experiment.load(config, overrides)
    if world:
        exp['world'] = world
        exp = experiment.validate(exp)
    if engine != 'batch':
        experiment.require_no_transfer(exp, f'--engine {engine}')
    return exp


def write(exp: dict[str, Any], out: Path, engine: str = 'ros',
          resume: str | None = None) -> dict[str, Any]:
    """Write the run folder's experiment, parameter files (and keys); the run's facts."""
    cfg = write_run(exp, out)
    params = out / 'params'
    learner = {k: exp[k] for k in ('robots', 'seed')}
    learner['arena'] = {k: exp['arena'][k] for k in ('profile', 'control_period', 'scatter_s')}
    learner['controller'] = exp['controller']
    learner['learning'] = exp['learning']
    learner['optimiser'] = exp['optimiser']
    learner['faults'] = exp['faults']
    learner['output_dir'] = str(out.resolve())
    keys = _keys(out, exp) if engine == 'ros' else {}
    learner['auth'] = exp['auth']
    learner['max_clock_skew_s'] = exp['max_clock_skew_s']
    # No keys_file here: every learner reads this file, so each gets ITS key file on its
    # command line (bringup.learner).
    _write_params(params / 'learner.yaml', '/**', _flatten(learner))
    # The bridge takes its experiment keys under their own names (unset ones left out).
    bridge = bridge_params.params_from_experiment(
        exp, publish_rab=plugins.needs_range_and_bearing(exp['learning']['task']),
        keys_file=keys.get('bridge', ''))
    _write_params(params / 'bridge.yaml', '/sim_bridge', bridge)
    if resume and Path(resume).resolve() != out.resolve():
        _copy_run_state(Path(resume), out, exp['robots'])
    return {'ROBOTS': exp['robots'], 'WORLD': exp['world'],
            'ITERATIONS': exp['learning']['iterations'], 'DIMENSION': cfg.dimension,
            'PARTICLES': cfg.optimiser.particles_total,
            'ALGORITHM': exp['optimiser']['algorithm'],
            'AUTH': 'true' if exp['auth'] else 'false',
            'KEYS_DIR': str(keyring.keys_dir(out).resolve()) if keys else '',
            'OPERATOR_KEYS': keys.get('operator', '')}


def prepare(args: argparse.Namespace) -> int:
    """Resolve and write a run folder; print its facts as NAME=VALUE lines."""
    exp = resolve(args.config, args.robots, args.seed, args.world, args.resume, args.set,
                  args.engine)
    for name, value in write(exp, Path(args.out), args.engine, args.resume).items():
        print(f'{name}={value}')
    return 0


def _keys(out: Path, exp: dict[str, Any]) -> dict[str, str]:
    """The run's key files, owner -> path ({} when auth is off): kept when every owner of
    these robots has a usable file (a resumed node keeps its keys), all made anew when
    robots were added or a file is missing (a new robot's public key must reach every
    other file). ValueError (one line) for an unusable existing file."""
    if not exp['auth']:
        return {}
    # A run folder of an older version: its keys.txt held every key; nobody reads it now.
    (out / 'keys.txt').unlink(missing_ok=True)
    owners = keyring.owners(exp['robots'])
    paths = {o: keyring.path_for(out, o) for o in owners}
    if all(p.is_file() for p in paths.values()):
        try:
            rings = {o: keyring.load(p, o) for o, p in paths.items()}
        except keyring.KeysError as exc:
            raise ValueError(str(exc)) from None
        if set(rings['bridge'].links) == set(keyring.robot_names(exp['robots'])):
            return {o: str(p.resolve()) for o, p in paths.items()}
    # New, or other robots than before: every process gets new keys.
    written = keyring.write_all(out, keyring.generate(exp['robots']))
    return {o: str(p.resolve()) for o, p in written.items()}


def _copy_run_state(src: Path, out: Path, robots: int) -> None:
    """Start a new run folder from another run's checkpoints (sim-to-real hand-over)."""
    (out / 'checkpoints').mkdir(parents=True, exist_ok=True)
    for k in range(robots):
        ck = src / 'checkpoints' / f'robot_{k}.json'
        if not ck.is_file():
            raise ValueError(f'--resume {src}: missing checkpoint {ck.name}')
        atomic_write_text(out / 'checkpoints' / ck.name, ck.read_text())


def _flatten(d: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            flat.update(_flatten(v, f'{prefix}{k}.'))
        elif v is not None and v != []:        # an empty list: the default (no ROS type)
            flat[f'{prefix}{k}'] = v
    return flat


def _write_params(path: Path, node: str, params: dict[str, Any]) -> None:
    # ROS parameter files are nested mappings; dotted names nest naturally.
    nested: dict[str, Any] = {}
    for key, v in params.items():
        cur = nested
        parts = key.split('.')
        for p in parts[:-1]:
            cur = cur.setdefault(p, {})
        cur[parts[-1]] = v
    atomic_write_text(path, yaml.safe_dump({node: {'ros__parameters': nested}}, sort_keys=False))


def progress_line(row: dict[str, Any], iterations: int, wall_s: float, alive: int,
                  robots: int) -> str:
    rtf = row['sim_time'] / wall_s if wall_s > 0 else float('nan')
    return (f"iter {row['iteration'] + 1:>4}/{iterations}  best {row['best']:.3f}  "
            f"mean {row['mean']:.3f}  sim {row['sim_time']:8.1f} s  RTF {rtf:6.1f}x  "
            f"robots {alive}/{robots}")


class Progress:
    """Prints one line per iteration that every live robot has recorded (polled)."""

    def __init__(self, out: Path, elapsed: float = 0.0, stdout: Any = None) -> None:
        exp = read_run(out)
        self.out = out
        self.stdout = stdout
        self.n, self.iterations = exp['robots'], exp['learning']['iterations']
        self.start = time.monotonic() - elapsed
        # A resumed run: the iterations already on disk were printed by the earlier run.
        self.printed = max((r['iteration'] for r in self._table()), default=-1)

    def _table(self) -> list[dict[str, Any]]:
        from swarm_pso_node.learning.results import iteration_table
        return iteration_table({f'robot_{k}': read_records(self.out / f'robot_{k}.jsonl')
                                for k in range(self.n)})

    def poll(self, alive: int) -> None:
        for row in self._table():
            if row['iteration'] > self.printed and (row['robots'] >= alive or alive == 0):
                print(progress_line(row, self.iterations, time.monotonic() - self.start,
                                    alive, self.n), file=self.stdout or sys.stdout, flush=True)
                self.printed = row['iteration']


def bridge_ended_run(out: Path) -> bool:
    """The sim bridge ended the run itself: its summary line says ``"end": "learners_done"``."""
    summary = _bridge_summary(out)
    return summary is not None and summary.get('end') == 'learners_done'


def restarted_and_working(path: Path, iterations: int, since_wall: float,
                          quiet_s: float) -> bool:
    """A robot whose learner was restarted during this run (a 'resume' record after
    ``since_wall``), whose records are not complete yet and were written to within the
    last ``quiet_s`` seconds: someone else's learner is still finishing its run."""
    records = read_records(path)
    if records_complete(records, iterations) or not any(
            r.get('type') == 'resume' and float(r.get('wall_time', 0)) > since_wall
            for r in records):
        return False
    try:
        return path.stat().st_mtime > time.time() - quiet_s
    except OSError:
        return False


def _bridge_summary(out: Path) -> dict[str, Any] | None:
    """The bridge's exit line (``{"event": "bridge_summary", ...}``) from its log."""
    import json
    try:
        lines = (out / 'logs' / 'bridge.log').read_text(errors='replace').splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        if line.startswith('{"event": "bridge_summary"'):
            try:
                return json.loads(line)
            except ValueError:
                return None
    return None


RESUMES = 'resumes.json'     # which 'resume' records a deliberate --resume made


def mark_resume(out: Path, robots: int) -> None:
    """Before a --resume starts its learners: their next 'resume' record is deliberate
    (the operator's --resume), not a restart after a fault."""
    import json
    path = out / RESUMES
    marks = json.loads(path.read_text()) if path.is_file() else {}
    for k in range(robots):
        robot = f'robot_{k}'
        n = sum(1 for r in read_records(out / f'{robot}.jsonl') if r.get('type') == 'resume')
        if n not in marks.setdefault(robot, []):
            marks[robot].append(n)
    atomic_write_text(path, json.dumps(marks, sort_keys=True) + '\n')


def _resumes(out: Path, robots: int) -> tuple[list[dict], list[dict]]:
    """(restarts, resumed): 'resume' records of learners restarted after a fault, and
    those of a deliberate --resume (see mark_resume)."""
    import json
    path = out / RESUMES
    marks = json.loads(path.read_text()) if path.is_file() else {}
    restarts, resumed = [], []
    for k in range(robots):
        robot = f'robot_{k}'
        recs = [r for r in read_records(out / f'{robot}.jsonl') if r.get('type') == 'resume']
        for i, r in enumerate(recs):
            row = {key: r.get(key) for key in ('robot', 'epoch', 'iteration', 'wall_time')}
            (resumed if i in marks.get(robot, []) else restarts).append(row)
    return restarts, resumed


def collect_run(out: Path, wall: float = float('nan'), exit_codes: Path | None = None,
                incomplete: str | None = None) -> dict[str, Any]:
    """Write and print the run's summary; return it (exit_code() reads it)."""
    failed: list[str] = []
    exp = read_run(out)
    iterations = exp['learning']['iterations']
    complete = {f'robot_{k}': records_complete(read_records(out / f'robot_{k}.jsonl'), iterations)
                for k in range(exp['robots'])}
    if not incomplete:
        # From the records: a robot whose records are complete is not failed (a learner
        # restarted after a crash that finished; one whose DDS teardown was cut short, see
        # swarm_pso_node.ros.node_main), one whose records are not is, whatever its
        # process's exit code (stale and stopped, stopped from outside).
        failed = [robot for robot, ok in complete.items() if not ok]
    elif exit_codes is not None and Path(exit_codes).is_file():
        # The run stopped early: only learners that failed by themselves count.
        for line in Path(exit_codes).read_text().splitlines():
            robot, code = line.split()
            if int(code) != 0 and not complete.get(robot) and robot not in failed:
                failed.append(robot)
    restarts, resumed = _resumes(out, exp['robots'])
    extra: dict[str, Any] = {'complete': not incomplete, 'restarts': restarts,
                             'resumed': resumed}
    if incomplete:
        extra['incomplete_reason'] = incomplete
    bridge = _bridge_summary(out)
    if bridge is not None:
        extra['bridge'] = {k: bridge.get(k) for k in ('steps', 'timeouts', 'invalid_commands',
                                                       'unauthenticated_commands',
                                                       'status_rejected', 'departed', 'rtf',
                                                       'control_refused', 'replayed_commands')}
    summary = collect(out, robots_failed=failed, wall_time_s=wall,
                      profile=_profile_dict(load_profile(exp['arena']['profile'])), extra=extra)
    print_summary(summary, out)
    if incomplete:
        print(f'run incomplete: {incomplete}; continue it with:\n'
              f'  scripts/run_swarm.sh --resume {out}', flush=True)
    return summary


def exit_code(summary: dict[str, Any]) -> int:
    """The run's exit code, from its summary alone."""
    if summary.get('complete') is False:
        return EXIT_INCOMPLETE
    return EXIT_ROBOTS_FAILED if summary['robots_failed'] else EXIT_OK


def collect_cmd(args: argparse.Namespace) -> int:
    return exit_code(collect_run(Path(args.dir), args.wall,
                                 Path(args.exit_codes) if args.exit_codes else None,
                                 args.incomplete))


def _counted(best: dict[str, Any]) -> str:
    """What the in-run best counts (own or confirmed estimates), for the summary line."""
    how = best.get('counted')
    if how is None:
        return 'own and confirmed estimates'
    text = f"{how}, {best.get('robot')}"
    claimed = (best.get('claimed') or {}).get('estimate')
    if claimed is not None and claimed == claimed and claimed > best['estimate']:
        text += f"; unconfirmed claim {claimed:.3f} not counted"
    return text


def print_summary(summary: dict[str, Any], out: Path) -> None:
    fe = summary['final_evaluation']
    rtf = summary['real_time_factor']
    print(f"done: {summary['iterations_completed']} iterations, {summary['evaluations']} "
          f"evaluations, sim {summary['sim_time_s']:.1f} s in {summary['wall_time_s']:.1f} s wall"
          + (f" (RTF {rtf:.1f}x)" if rtf else ''))
    if fe['runs']:
        std = f" ± {fe['std']:.3f}" if fe['std'] is not None else ''
        sel = summary['selected']
        how = (f"chosen by re-test of {sel['pool_size']} pool candidates x "
               f"{sel['runs_per_candidate']} runs: {sel['retest_mean']:.3f}"
               if sel['by'] == 'retest' else 'chosen by its estimate')
        print(f"final test of the selected controller ({how}): {fe['runs']} runs of "
              f"{fe['eval_s']:g} s, fitness {fe['mean']:.3f}{std}; in-run best estimate "
              f"{summary['in_run_best']['estimate']:.3f} ({_counted(summary['in_run_best'])})")
        for c in fe.get('choices', [])[1:]:
            # The robots disagreed on the choice: the others' tests, never averaged in.
            print(f"  robots disagreed: {', '.join(c['robots'])} tested another controller: "
                  f"{c['runs']} runs, fitness "
                  + (f"{c['mean']:.3f}" if c['mean'] is not None else 'none'))
    fb = summary.get('final_evaluation_batch')
    if fb:
        print(f"  (final test in {fe.get('physics', 'pybullet')}; the batch engine's own: "
              f"{fb['runs']} runs, fitness {fb['mean']:.3f})")
    if summary['robots_failed']:
        print(f"robots failed: {', '.join(summary['robots_failed'])}")
    if summary.get('resumed'):
        its = sorted({r['iteration'] for r in summary['resumed']})
        print(f"resumed with --resume at iteration {', '.join(map(str, its))}")
    if summary.get('restarts'):
        # Learners restarted during the run (after a crash or a kill), not by --resume.
        print('restarts: ' + ', '.join(f"{r['robot']} at iteration {r['iteration']}"
                                       for r in summary['restarts']))
    per_robot = summary.get('rejections', {}).values()
    flood = sorted({s for r in per_robot for s in r.get('flood_senders', [])})
    rejected = sum(r.get('messages_rejected', 0) for r in per_robot)
    kinds = {k: sum(r.get(k, 0) for r in per_robot) for k in (
        'pbest_rejected', 'pbest_unauthenticated', 'pbest_bad_tag', 'pbest_replayed',
        'pbest_ahead',
        'readings_rejected', 'poses_rejected', 'own_name_rejected', 'bridge_status_rejected')}
    bridge = summary.get('bridge') or {}
    cmds = {k: bridge.get(k) or 0 for k in ('invalid_commands', 'unauthenticated_commands',
                                            'status_rejected', 'replayed_commands',
                                            'control_refused')}
    if rejected or flood or any(cmds.values()):
        detail = ', '.join(f'{v} {k}' for k, v in kinds.items() if v)
        print(f'rejected inputs: {rejected}' + (f' ({detail})' if detail else '')
              + (f"; flood senders: {', '.join(flood)}" if flood else '')
              + ''.join(f'; bridge {k}: {v}' for k, v in cmds.items() if v))
    print(f'results in {out}/ (summary.json, fitness.png, diversity.png, best_controller.yaml, robot_<k>.jsonl)')




def _progress_printer(exp: dict[str, Any], start: float, feed: Any = None
                      ) -> Callable[[dict], None]:
    """A record sink that prints the progress line once every robot reported an iteration
    (and with a live view, ``live.EngineFeed``: feeds it the record and the line)."""
    from swarm_pso_node.learning.results import iteration_table
    n, iterations = exp['robots'], exp['learning']['iterations']
    seen: dict[int, list[dict]] = {}

    def on_iteration(record: dict) -> None:
        if feed is not None:
            feed.on_record(record)
        rows = seen.setdefault(record['iteration'], [])
        rows.append(record)
        if len(rows) == n:
            row = iteration_table({r['robot']: [r] for r in rows})[0]
            line = progress_line(row, iterations, time.monotonic() - start, n, n)
            print(line, flush=True)
            if feed is not None:
                feed.say(line)
    return on_iteration


def _live_feed(args: argparse.Namespace, out: Path) -> Any:
    """--live PORT: the live view of this process's engine (``live.EngineFeed``), or None."""
    if getattr(args, 'live', None) is None:
        return None
    from .live import EngineFeed, LiveError, view_for_run
    try:
        view = view_for_run(out, port=args.live, host=args.live_host)
    except LiveError as exc:
        raise ValueError(str(exc)) from None
    print(f'live view: ws://{args.live_host}:{view.port} (Foxglove: open connection, layout '
          'viz/foxglove_layout.json)', flush=True)
    return EngineFeed(view)


def inprocess(args: argparse.Namespace) -> int:
    from sim_bridge.inprocess import run_in_process
    out = Path(args.dir)
    exp = read_run(out)
    feed = _live_feed(args, out)
    start = time.monotonic()
    try:
        run_in_process(exp, out, _progress_printer(exp, start, feed), resume=args.resume,
                       on_step=feed.in_process_step if feed is not None else None)
    except CheckpointError as exc:
        raise ValueError(f'cannot resume: {exc}') from None
    finally:
        if feed is not None:
            feed.view.close()
    summary = collect(out, wall_time_s=time.monotonic() - start,
                      profile=_profile_dict(load_profile(exp['arena']['profile'])))
    print_summary(summary, out)
    return 0


def batch(args: argparse.Namespace) -> int:
    """Run a prepared experiment with the batch engine (final test in PyBullet)."""
    from sim_bridge.batch import check_supported, run_batch
    out = Path(args.dir)
    exp = read_run(out)
    check_supported(exp)
    feed = _live_feed(args, out)
    start = time.monotonic()
    printer = _progress_printer(exp, start, feed)
    for k in range(exp['robots']):            # a fresh run: no records of an earlier one
        (out / f'robot_{k}.jsonl').unlink(missing_ok=True)
    try:
        run_batch([(exp, exp['seed'])], out_dirs=[out], on_iteration=lambda _run, r: printer(r),
                  on_step=None if feed is None else
                  feed.batch_step(0, exp['arena']['control_period']))
    finally:
        if feed is not None:
            feed.view.close()
    summary = collect(out, wall_time_s=time.monotonic() - start,
                      profile=_profile_dict(load_profile(exp['arena']['profile'])))
    print_summary(summary, out)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='swarm_bringup.run', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='cmd', required=True)
    p = sub.add_parser('prepare', help='resolve the experiment, write params files')
    p.add_argument('--out', required=True)
    p.add_argument('--config')
    p.add_argument('--robots', type=int)
    p.add_argument('--seed', type=int)
    p.add_argument('--world', choices=('sim', 'hardware'))
    p.add_argument('--set', action='append', metavar='KEY=VALUE')
    p.add_argument('--resume', metavar='RUN_DIR')
    p.add_argument('--engine', default='ros', choices=('ros', 'inprocess', 'batch'),
                   help="the engine that will run it (default ros; ros also writes the run's "
                        'keys file)')
    p.set_defaults(func=prepare)
    c = sub.add_parser('collect', help='write summary.json, fitness.png, best_controller.yaml')
    c.add_argument('dir')
    c.add_argument('--wall', type=float, default=float('nan'))
    c.add_argument('--exit-codes')
    c.add_argument('--incomplete', metavar='REASON', help='the run did not finish: why')
    c.set_defaults(func=collect_cmd)
    i = sub.add_parser('inprocess', help='run a prepared experiment in one process')
    i.add_argument('dir')
    i.add_argument('--resume', action='store_true', help='continue from the checkpoints in DIR')
    i.set_defaults(func=inprocess)
    b = sub.add_parser('batch', help='run a prepared experiment with the batch engine')
    b.add_argument('dir')
    b.set_defaults(func=batch)
    from .live import DEFAULT_HOST
    for engine in (i, b):
        engine.add_argument('--live', type=int, metavar='PORT',
                            help='serve the run to Foxglove on ws://HOST:PORT (docs/live-view.md)')
        engine.add_argument('--live-host', default=DEFAULT_HOST, metavar='HOST',
                            help=f'listen address of --live ({DEFAULT_HOST})')
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f'run_swarm: {exc}', file=sys.stderr)
        return EXIT_CONFIG
    except OSError as exc:
        # Full disk, read-only or unwritable output: one line naming the path.
        where = f' {exc.filename}' if exc.filename else ''
        print(f'run_swarm: cannot write{where}: {exc.strerror or exc}', file=sys.stderr)
        return EXIT_OUTPUT


if __name__ == '__main__':
    sys.exit(main())
