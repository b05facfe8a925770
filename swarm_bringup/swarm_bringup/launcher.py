"""The supervisor of one run: what ``scripts/run_swarm.sh`` runs.

It checks everything it can before any process starts (arguments, every experiment key,
robots against the arena, the robots file, the output folder, the load on this
machine's cores), so that a bad input costs one line and no process. Then it starts the
run's processes by role from the one process description (``bringup.py``), follows them
(the learners' exit codes, the sim bridge as a watchdog: if it dies the learners are
stopped and the run is incomplete), turns SIGINT/SIGTERM into an orderly stop, kills by
PID with escalation (SIGTERM, then SIGKILL), collects the results and exits with the
code the collected summary gives (see ``run.exit_code``).

The chaos suite (``chaos.py``) starts its runs through the same ``Supervisor``.
"""
from __future__ import annotations

import argparse
import os
import random
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Optional, Sequence

from . import bringup, free_domain, live, run, shm

EXIT_INTERRUPTED = 130
# More processes per core than this make the lockstep crawl (step timeouts, stale
# robots): refused unless --force. The in-process and batch engines start none.
PROCESSES_PER_CORE = 4
STOP_GRACE_S = 3.0         # SIGTERM -> SIGKILL
POLL_S = 0.2               # learners' and bridges' exits
STALE_GRACE_S = 10.0       # the bridge or the learners ended the run: the others get this long
RESTARTED_QUIET_S = 30.0   # a restarted learner whose records stop this long is given up
PROGRESS_S = 0.5           # the progress lines
SHM_SNAPSHOT_S = 2.0       # which /dev/shm files the processes use (shm.py)

USAGE_EPILOG = """\
Without arguments: the limited-time adaptation of Di Mario & Martinoli (Robotica 2014)
Table II in simulation (configs/dimario_table2.yaml): 4 Khepera III robots in a 1 x 1 m
arena, noise-resistant PSO, then the final test of the best controller.

Prints one line per iteration (see README.md for its columns) and writes summary.json,
robot_<k>.jsonl, fitness.png, best_controller.yaml and checkpoints/ into the run folder.

Exit codes: 0 learning and the final test are done and every robot finished; 1 done,
but robot(s) failed (summary.json robots_failed); 2 bad arguments or configuration
(nothing was started); 3 incomplete (the bridge died or learners were stopped:
summary.json says "complete": false and the --resume command is printed); 4 an output
file could not be written (one line naming it); 130 interrupted (SIGINT/SIGTERM).
A learner restarted by hand with its command line (first line of logs/robot_<k>.log)
resumes from its checkpoint and never records an iteration twice.
"""


class Refused(Exception):
    """A problem found before anything started: one line, and an exit code."""

    def __init__(self, message: str, code: int = run.EXIT_CONFIG) -> None:
        super().__init__(message)
        self.code = code


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:          # one line, not the usage
        raise Refused(f'{message} (see --help)')


ENGINES = ('ros', 'inprocess', 'batch')


def _engine(value: str) -> str:
    if value not in ENGINES:
        raise argparse.ArgumentTypeError(f"unknown engine {value!r} ({', '.join(ENGINES)})")
    return value


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog='scripts/run_swarm.sh', epilog=USAGE_EPILOG,
                 description='Run a distributed-learning experiment: one sim bridge and one '
                             'learner process per robot (or one process with --engine '
                             'inprocess or batch), then collect the results.',
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--robots', type=int, metavar='N', help='number of robots (overrides the config)')
    ap.add_argument('--config', default=None, metavar='FILE',
                    help='experiment YAML (default configs/dimario_table2.yaml)')
    ap.add_argument('--out', metavar='DIR', help='run folder (default runs/<date>-<time>)')
    ap.add_argument('--seed', type=int, metavar='S', help='run seed (default from the config)')
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='override one setting, e.g. --set learning.iterations=10 (repeatable)')
    ap.add_argument('--engine', default='ros', type=_engine, metavar='{ros,inprocess,batch}',
                    help='ros (default): a bridge and one learner process per robot over DDS; '
                         'inprocess: arena and learners in one process; batch: the compiled '
                         'batch engine (fastest), final test in PyBullet')
    ap.add_argument('--in-process', dest='engine', action='store_const', const='inprocess',
                    help='the same as --engine inprocess')
    ap.add_argument('--resume', metavar='DIR',
                    help="continue the run in DIR from its checkpoints (with --out: a new run "
                         "folder from DIR's checkpoints, e.g. to hand over to --world hardware)")
    ap.add_argument('--world', choices=('sim', 'hardware'),
                    help='sim (default) or hardware: one hw_bridge per robot from --robots-file')
    ap.add_argument('--robots-file', metavar='FILE',
                    help='YAML list of robots for --world hardware')
    ap.add_argument('--deploy', metavar='FILE',
                    help='run a best_controller.yaml on every robot, no learning, until Ctrl-C')
    ap.add_argument('--domain-id', metavar='ID', default=os.environ.get('ROS_DOMAIN_ID') or None,
                    help='ROS_DOMAIN_ID to use (default: a free one)')
    ap.add_argument('--record', nargs='*', metavar='TOPIC',
                    help='record the topics (all, or those given) into an MCAP bag DIR/bag/; '
                         'needs --engine ros')
    ap.add_argument('--live', nargs='?', type=int, const=live.DEFAULT_PORT, metavar='PORT',
                    help=f'serve the run to Foxglove on ws://HOST:PORT (default port '
                         f'{live.DEFAULT_PORT}; layout viz/foxglove_layout.json, '
                         'docs/live-view.md)')
    ap.add_argument('--live-host', default=live.DEFAULT_HOST, metavar='HOST',
                    help=f'listen address of --live (default {live.DEFAULT_HOST})')
    ap.add_argument('--force', action='store_true',
                    help=f'start more than {PROCESSES_PER_CORE} processes per core anyway')
    ap.add_argument('--dry-run', action='store_true',
                    help='check everything, print what would start, start and write nothing')
    return ap


# ------------------------------------------------------------------------ the plan


@dataclass
class Plan:
    """A validated run: what to start, where, and how it was asked for."""
    args: argparse.Namespace
    root: Path
    out: Path
    exp: dict[str, Any]
    processes: list[bringup.Process] = field(default_factory=list)
    facts: dict[str, Any] = field(default_factory=dict)

    @property
    def engine(self) -> str:
        return self.args.engine


def _root() -> Path:
    return Path(os.environ.get('SWARM_ROOT') or Path.cwd())


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                    # not Linux
        return os.cpu_count() or 1


def _check_port(host: str, port: int) -> None:
    """--live: the port must be free now (the live node would fail after the start)."""
    import socket
    if not 0 < port < 65536:
        raise Refused(f'--live {port}: expected a port 1-65535')
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
            sock.bind((host, port))
    except OSError as exc:
        raise Refused(f'live view: cannot serve on {host}:{port}: {exc.strerror or exc} '
                      '(give another port: --live PORT)') from None


def _check_arguments(a: argparse.Namespace) -> None:
    if a.record is not None and a.engine != 'ros':
        raise Refused('--record records the DDS topics; it needs --engine ros')
    if a.live is not None:
        _check_port(a.live_host, a.live)
    if a.engine == 'batch' and (a.resume or a.deploy):
        raise Refused('the batch engine runs whole experiments; --resume and --deploy need '
                      '--engine ros or inprocess')
    if a.deploy and a.engine == 'inprocess':
        raise Refused('--deploy runs the nodes; it does not combine with --in-process')
    if a.robots is not None and a.robots < 1:
        raise Refused(f'--robots {a.robots}: need at least 1 robot')
    if a.domain_id is not None and not (a.domain_id.isdigit() and int(a.domain_id) <= 232):
        raise Refused(f'--domain-id {a.domain_id!r}: a ROS_DOMAIN_ID is an integer 0..232')
    if a.deploy and not Path(a.deploy).is_file():
        raise Refused(f'--deploy {a.deploy}: no such file')
    if a.resume and not (Path(a.resume) / 'experiment.yaml').is_file():
        raise Refused(f'--resume {a.resume}: not a run folder (no experiment.yaml)')


def _check_arena(exp: dict[str, Any]) -> None:
    """Robots against the arena, as the bridge would find at start-up."""
    if exp['world'] != 'sim':
        return
    from sim_bridge.arena.config import ArenaConfig
    from sim_bridge.arena.placement import PLACEMENT_GAP, WALL_MARGIN, check_fits
    from swarm_pso_node.learning.robot_profile import load_profile
    a = exp['arena']
    profile = load_profile(a['profile'])
    cfg = ArenaConfig(n_robots=exp['robots'], profile=a['profile'], side=a['side'],
                      control_period=a['control_period'], substeps=a['substeps'])
    cfg.validate()
    check_fits(exp['robots'], profile.radius, float(a['side']), PLACEMENT_GAP, WALL_MARGIN)


def _check_load(n: int, what: str, force: bool) -> None:
    cores = _cores()
    if n > PROCESSES_PER_CORE * cores and not force:
        raise Refused(f'{n} processes ({what}) on {cores} core(s) is more than '
                      f'{PROCESSES_PER_CORE} per core: the lockstep would crawl; use '
                      '--engine batch (one process), or --force to start them anyway')


def _check_out(out: Path, a: argparse.Namespace) -> None:
    try:
        if not a.dry_run:
            out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise Refused(f'cannot write {exc.filename or out}: {exc.strerror or exc}',
                      run.EXIT_OUTPUT) from None
    if not a.resume and not a.deploy and any((out / 'checkpoints').glob('robot_*.json')):
        raise Refused(f'{out} already holds a run (checkpoints/); continue it with '
                      f'--resume {out}, or choose another --out')


def plan(argv: Sequence[str]) -> Plan:
    """Check everything and write the run folder; start nothing. Refused on a problem."""
    a = parser().parse_args(list(argv))
    _check_arguments(a)
    root = _root()
    config = a.config or str(root / 'configs' / 'dimario_table2.yaml')
    try:
        exp = run.resolve(config, a.robots, a.seed, a.world, a.resume, a.set, a.engine)
        if a.engine == 'batch':
            from sim_bridge.batch import check_supported
            check_supported(exp)
        elif exp['world'] != 'sim' and a.engine != 'ros':
            raise ValueError(f"--engine {a.engine} simulates; --world {exp['world']} needs "
                             '--engine ros')
        _check_arena(exp)
    except ValueError as exc:
        raise Refused(str(exc)) from None
    except OSError as exc:
        raise Refused(f'cannot read {exc.filename or config}: {exc.strerror or exc}') from None
    if a.resume and not a.out:
        out = Path(a.resume)
    else:
        out = Path(a.out) if a.out else root / 'runs' / time.strftime('%Y%m%d-%H%M%S')
    out = out.absolute()
    p = Plan(a, root, out, exp)
    if a.engine == 'ros':
        exits = out / 'exit_codes.txt'
        try:
            p.processes = bringup.run_processes(
                str(out), exp['robots'], exp['world'], a.robots_file,
                str(Path(a.deploy).absolute()) if a.deploy else None, str(exits),
                a.record is not None and exp['world'] == 'sim', 'true' if exp['auth'] else 'false',
                str(exp['max_clock_skew_s']))
        except ValueError as exc:
            raise Refused(str(exc)) from None
        extra = [what for what, on in (('the recorder', a.record is not None),
                                       ('the live view', a.live is not None)) if on]
        n_learners = sum(pr.role == 'learner' for pr in p.processes)
        _check_load(len(p.processes) + len(extra),
                    ', '.join([f'{n_learners} learners',
                               f'{len(p.processes) - n_learners} bridge(s)', *extra]), a.force)
    _check_out(out, a)
    if a.dry_run:
        return p
    try:
        p.facts = run.write(exp, out, a.engine, a.resume)
    except ValueError as exc:
        raise Refused(str(exc)) from None
    except OSError as exc:
        raise Refused(f'cannot write {exc.filename or out}: {exc.strerror or exc}',
                      run.EXIT_OUTPUT) from None
    return p


# ------------------------------------------------------------------- the processes


def executable(package: str, name: str) -> str:
    """A node's executable in the colcon install tree on AMENT_PREFIX_PATH."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        path = Path(prefix) / 'lib' / package / name
        if prefix and path.is_file():
            return str(path)
    raise Refused(f'no executable {package}/{name} on AMENT_PREFIX_PATH: source '
                  'scripts/env.sh (after bash scripts/setup.sh)')


def stop_pids(procs: Sequence[subprocess.Popen], grace: float = STOP_GRACE_S,
              shm_record: Optional[Path] = None) -> None:
    """SIGTERM, then SIGKILL after `grace` s; by PID. Their /dev/shm files are recorded
    before the SIGKILL so that those of killed processes can be removed (shm.py)."""
    live = [p for p in procs if p.poll() is None]
    for p in live:
        try:
            p.send_signal(signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline and any(p.poll() is None for p in live):
        time.sleep(0.05)
    left = [p for p in live if p.poll() is None]
    if left and shm_record is not None:
        shm.snapshot(shm_record, [p.pid for p in left])
    for p in left:
        try:
            p.kill()
        except ProcessLookupError:
            pass
    for p in live:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass


def returncode(proc: subprocess.Popen) -> int:
    """As a shell reports it: 128 + N for a process killed by signal N."""
    code = proc.returncode
    return 128 - code if code is not None and code < 0 else code


class Supervisor:
    """Starts a plan's processes, follows them, stops them, collects the run."""

    def __init__(self, p: Plan, stdout: IO[str] = sys.stdout,
                 env: Optional[dict[str, str]] = None) -> None:
        self.plan = p
        self.out = p.out
        self.logs = p.out / 'logs'
        self.stdout = stdout
        self.env = dict(os.environ if env is None else env)
        self.claimed: Optional[int] = None
        self.interrupted: Optional[str] = None
        self.started: list[subprocess.Popen] = []        # in start order
        self.bridges: list[subprocess.Popen] = []
        self.learners: dict[subprocess.Popen, str] = {}  # -> robot name
        self.recorder: Optional[subprocess.Popen] = None
        self.bag: Optional[Path] = None
        self.live_record: Optional[Path] = None     # --live --record: goes into the bag
        self.exits = p.out / 'exit_codes.txt'
        self.shm_record = p.out / '.shm_files'
        self.t0 = time.monotonic()
        self.t0_wall = time.time()

    def say(self, text: str, err: bool = False) -> None:
        print(text, file=sys.stderr if err else self.stdout, flush=True)

    # -- set-up
    def wrap(self, process: bringup.Process, argv: list[str]) -> list[str]:
        """The command line that starts ``process`` (a subclass may prefix it, e.g. to
        start it in a network namespace)."""
        return argv

    def _domain(self) -> None:
        a = self.plan.args
        if a.domain_id is not None:
            self.env['ROS_DOMAIN_ID'] = str(a.domain_id)
        else:
            self.claimed = free_domain.claim(os.getpid(), random.Random())
            self.env['ROS_DOMAIN_ID'] = str(self.claimed)
        self.env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

    def _start(self, argv: list[str], log: Path, header: Optional[str] = None
               ) -> subprocess.Popen:
        with open(log, 'a') as f:
            if header:
                f.write(header + '\n')
                f.flush()
            proc = subprocess.Popen(argv, env=self.env, stdout=f, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL)
        self.started.append(proc)
        return proc

    def _start_recorder(self) -> None:
        a, facts = self.plan.args, self.plan.facts
        # Started first and subscribed to the swarm's topics (--contract) before any node
        # exists, so that it misses no step; a new bag folder on --resume.
        bag = self.out / 'bag'
        n = 2
        while bag.exists():
            bag, n = self.out / f'bag_{n}', n + 1
        argv = [sys.executable, '-m', 'swarm_bringup.ros2cli', 'bag', 'record', '-o', str(bag),
                '--polling-interval', '0.1', '--contract', str(facts['ROBOTS'])]
        if facts['WORLD'] == 'sim':
            # The bridge starts paused; the recorder resumes it once it has matched every
            # robot's publishers (discovery can take longer than a short run).
            argv.append('--start-swarm')
            if facts.get('OPERATOR_KEYS'):      # signed: the bridge serves only the operator
                argv += ['--operator-keys', facts['OPERATOR_KEYS']]
        argv += list(a.record) if a.record else ['-a']
        log = self.logs / 'recorder.log'
        self.recorder = self._start(argv, log)
        deadline = time.monotonic() + 15.0
        while 'Recording into' not in log.read_text(errors='replace'):
            if self.recorder.poll() is not None or time.monotonic() > deadline:
                raise Refused(f'the recorder failed (see {log})')
            time.sleep(0.1)
        self.bag = bag
        self.say(f'recorder pid {self.recorder.pid} -> {bag} (log {log})')

    def _start_live(self) -> None:
        a = self.plan.args
        argv = [sys.executable, '-m', 'swarm_bringup.live_node', str(self.out),
                '--port', str(a.live), '--host', a.live_host]
        if self.plan.facts['WORLD'] != 'sim':
            argv += ['--source', 'topics']        # no sim bridge publishes /swarm/markers
        if a.record is not None:
            self.live_record = self.out / 'live.mcap'
            argv += ['--record', str(self.live_record)]
        log = self.logs / 'live.log'
        proc = self._start(argv, log)
        deadline = time.monotonic() + 30.0
        while 'live view: ws://' not in log.read_text(errors='replace'):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise Refused(f'the live view failed (see {log})')
            time.sleep(0.1)
        self.say(f'live view pid {proc.pid}: ws://{a.live_host}:{a.live} '
                 '(Foxglove; layout viz/foxglove_layout.json)')

    def _live_into_bag(self) -> None:
        """--live --record: the live channels join the bag (Foxglove replays it with the
        layout); the live node's own recording goes once they are in."""
        rec, self.live_record = self.live_record, None
        if rec is None or self.bag is None or not rec.is_file():
            return
        try:
            n = live.merge_into_bag(rec, self.bag)
        except (OSError, ValueError) as exc:
            self.say(f'run_swarm.sh: the live channels stay in {rec}: {exc}', err=True)
            return
        rec.unlink()
        self.say(f'bag: {n} live-view messages (/live/*) added to {self.bag}')

    def start(self) -> None:
        self._domain()
        self.logs.mkdir(parents=True, exist_ok=True)
        self.exits.write_text('')
        if self.plan.args.resume:
            stamp = time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())
            for f in self.logs.glob('*.log'):
                with open(f, 'a') as fh:
                    fh.write(f'----- run_swarm.sh --resume, {stamp} -----\n')
            run.mark_resume(self.out, self.plan.exp['robots'])
        else:
            for f in self.logs.glob('*.log'):
                f.unlink()
        if self.plan.args.record is not None:
            self._start_recorder()
        if self.plan.args.live is not None:
            self._start_live()
        domain = self.env['ROS_DOMAIN_ID']
        for pr in self.plan.processes:
            argv = self.wrap(pr, [executable(pr.package, pr.executable), '--ros-args',
                                  *pr.ros_arguments()])
            log = self.logs / f'{pr.name}.log'
            if pr.role in ('bridge', 'hw_bridge'):
                proc = self._start(argv, log)
                self.bridges.append(proc)
                self.say(f'{pr.name} pid {proc.pid} (log {log}), ROS_DOMAIN_ID={domain}')
            elif pr.role == 'learner':
                # The first line of its log restarts it by hand (it resumes: resume:=auto).
                header = f'command: ROS_DOMAIN_ID={domain} ' + ' '.join(argv)
                self.learners[self._start(argv, log, header)] = pr.name
            else:
                raise Refused(f'unexpected process role {pr.role!r}')
        self.say(f"learner pids {' '.join(str(p.pid) for p in self.learners)} "
                 f'(logs {self.logs}/robot_<k>.log)')
        (self.out / 'pids').write_text(' '.join(str(p) for p in [os.getpid()] + [
            q.pid for q in self.started]) + '\n')

    # -- following
    def _learner_exited(self, proc: subprocess.Popen) -> None:
        name, code = self.learners.pop(proc), returncode(proc)
        with open(self.exits, 'a') as f:          # the bridge reads it: no waiting for it
            f.write(f'{name} {code}\n')
        if code != 0:
            log = self.logs / f'{name}.log'
            why = [ln for ln in log.read_text(errors='replace').splitlines()
                   if ln.startswith('learner: ')] if log.is_file() else []
            self.say(f'{name} exited with code {code} (see {log})'
                     + (f': {why[-1]}' if why else ''), err=True)

    def _reap(self) -> None:
        for proc in [p for p in self.learners if p.poll() is not None]:
            self._learner_exited(proc)

    def follow(self) -> Optional[str]:
        """Until every learner has ended; the reason if the run cannot be complete. Setting
        ``interrupted`` (a signal handler, or another thread) stops the learners."""
        sim = self.plan.facts['WORLD'] == 'sim'
        progress = run.Progress(self.out, stdout=self.stdout)
        next_snapshot = next_progress = 0.0
        watched = list(self.bridges)
        incomplete = None
        run_over = False          # the sim bridge ended the run itself (no learner live)
        while self.learners:
            self._reap()
            for proc in [p for p in watched if p.poll() is not None]:
                watched.remove(proc)
                code = returncode(proc)
                if sim and code == 0 and run.bridge_ended_run(self.out):
                    run_over = True           # learners still running are stale
                elif sim and self.learners:
                    incomplete = (f'the bridge exited with code {code} while '
                                  f'{len(self.learners)} learner(s) were running')
                elif not sim and code != 0:   # (0: its learner is done, or long gone)
                    self.say(f'run_swarm.sh: hw_bridge pid {proc.pid} exited with code {code} '
                             '(its learner stops after its bridge_timeout_s without readings)',
                             err=True)
            if self.interrupted and not incomplete:
                incomplete = f'interrupted ({self.interrupted})'
            if run_over and self.learners and not incomplete:
                # Learners that are done may still be tearing down: give them a moment.
                deadline = time.monotonic() + STALE_GRACE_S
                while self.learners and time.monotonic() < deadline and not self.interrupted:
                    time.sleep(POLL_S)
                    self._reap()
                if self.learners:
                    self.say(f'run_swarm.sh: the bridge ended the run (no learner live); '
                             f'stopping {len(self.learners)} stale learner(s)', err=True)
            if incomplete or run_over:
                if incomplete and not self.interrupted:
                    self.say(f'run_swarm.sh: {incomplete} (see {self.logs}/bridge.log): '
                             'stopping the learners', err=True)
                stop_pids(list(self.learners), shm_record=self.shm_record)
                for proc in list(self.learners):
                    self._learner_exited(proc)
                break
            now = time.monotonic()
            if now >= next_snapshot:
                shm.snapshot(self.shm_record, [p.pid for p in self.started if p.poll() is None])
                next_snapshot = now + SHM_SNAPSHOT_S
            if now >= next_progress:       # reads every record file: not at every poll
                progress.poll(sum(p.poll() is None for p in self.learners))
                next_progress = now + PROGRESS_S
            if self.learners:
                time.sleep(POLL_S)
        if not incomplete:
            self._wait_for_restarted(progress)
        progress.poll(0)
        return incomplete

    def _wait_for_restarted(self, progress: 'run.Progress') -> None:
        """A learner restarted by someone else (by hand, by a restart policy) may still be
        finishing its run after ours are done: while a bridge runs and such a robot's
        records (a 'resume' record of this run, not yet complete) keep growing, wait; the
        bridge steps it alone (and, where it can, ends the run by itself)."""
        n, iterations = self.plan.exp['robots'], self.plan.exp['learning']['iterations']
        while any(p.poll() is None for p in self.bridges) and not self.interrupted:
            late = [k for k in range(n) if run.restarted_and_working(
                self.out / f'robot_{k}.jsonl', iterations, self.t0_wall, RESTARTED_QUIET_S)]
            if not late:
                break
            progress.poll(len(late))
            time.sleep(PROGRESS_S)
        # A learner writes its final record before it leaves, and the bridges see it leave
        # a moment later (a restarted one, not ours, may have just finished too): give
        # them that moment to end the run by themselves, rather than by a signal.
        deadline = time.monotonic() + STALE_GRACE_S
        while (not self.interrupted and time.monotonic() < deadline
               and any(p.poll() is None for p in self.bridges)):
            time.sleep(POLL_S)

    def stop_all(self) -> None:
        """Bridges first (their exit line goes into the summary), then the recorder
        (SIGTERM: it closes the MCAP file and writes metadata.yaml), then anything left."""
        stop_pids(self.bridges, shm_record=self.shm_record)
        if self.recorder is not None:
            stop_pids([self.recorder])
            text = (self.logs / 'recorder.log').read_text(errors='replace')
            m = re.findall(r'Recorded \d+ messages', text)
            self.say(f"bag: {self.bag} ({m[-1] if m else 'Recorded ? messages'}; "
                     f'scripts/ros2 bag info {self.bag})')
            self.recorder = None
        stop_pids(self.started, shm_record=self.shm_record)
        self._live_into_bag()
        shm.clean(self.shm_record)
        self.shm_record.unlink(missing_ok=True)
        if self.claimed is not None:
            free_domain.release(self.claimed, os.getpid())
            self.claimed = None


# ------------------------------------------------------------------------ main


def _on_signal(sup: Supervisor):
    def handler(signum: int, _frame: Any) -> None:
        sup.interrupted = signal.Signals(signum).name
    return handler


def supervise(p: Plan) -> int:
    sup = Supervisor(p)
    previous = {s: signal.signal(s, _on_signal(sup)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        sup.start()
        incomplete = sup.follow()
    except Refused as exc:
        sup.say(f'run_swarm.sh: {exc}', err=True)
        return exc.code
    finally:
        sup.stop_all()
        for s, h in previous.items():
            signal.signal(s, h)
    if p.args.deploy:
        return EXIT_INTERRUPTED if sup.interrupted else run.EXIT_OK
    try:
        summary = run.collect_run(p.out, time.monotonic() - sup.t0, sup.exits, incomplete)
    except ValueError as exc:
        sup.say(f'run_swarm: {exc}', err=True)
        return run.EXIT_CONFIG
    except OSError as exc:
        where = f' {exc.filename}' if exc.filename else ''
        sup.say(f'run_swarm: cannot write{where}: {exc.strerror or exc}', err=True)
        return run.EXIT_OUTPUT
    if sup.interrupted:
        return EXIT_INTERRUPTED
    return run.exit_code(summary)


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if any(a in ('-h', '--help') for a in argv):
        parser().print_help()
        return 0
    try:
        p = plan(argv)
    except Refused as exc:
        print(f'run_swarm.sh: {exc}', file=sys.stderr)
        return exc.code
    if p.args.dry_run:
        print(f"dry run: {p.exp['optimiser']['algorithm']}, {p.exp['robots']} robots, "
              f"{p.exp['learning']['iterations']} iterations, engine {p.engine} -> {p.out}")
        for pr in p.processes:
            print(f'  {pr.role} {pr.name}: {pr.package}/{pr.executable} '
                  + ' '.join(pr.ros_arguments()))
        return 0
    f = p.facts
    print(f"run: {f['ALGORITHM']}, {f['ROBOTS']} robots, D = {f['DIMENSION']}, "
          f"{f['PARTICLES']} particles, {f['ITERATIONS']} iterations -> {p.out}", flush=True)
    if p.engine != 'ros':
        if p.args.resume:
            run.mark_resume(p.out, p.exp['robots'])
        live_args = ([] if p.args.live is None else
                     ['--live', str(p.args.live), '--live-host', p.args.live_host])
        return run.main([p.engine, str(p.out)] + (['--resume'] if p.args.resume else [])
                        + live_args)
    return supervise(p)


if __name__ == '__main__':
    sys.exit(main())
