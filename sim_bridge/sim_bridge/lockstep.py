"""The sim bridge's step scheduling, ROS-free (docs/architecture.md section 5).

``SimBridge`` owns the arena and the topics; these classes decide *when* it steps and
whose command counts. Time is passed in as ``now`` (wall seconds, monotonic), so tests
drive them with a fake clock; logging goes through an injected ``log(level, text)``.

``make_scheduler`` picks one for the bridge's configuration; ``RunClock`` keeps the
wall-time accounting of a run (pauses, start-up, where a step's time goes) for the
bridge's status and exit summary. Both schedulers have the same small interface, used by
the bridge's one run loop:

* ``due(now)``: the current step may be closed (the bridge then steps);
* ``close_step(now) -> StepReport``: misses, stale robots, the end of start-up, and which
  robots' wheels must be stopped for the next physics step;
* ``begin(now)``: the readings of a new step were just published;
* ``command(k, current, now) -> bool``: a valid command of robot k arrived (``current``:
  stamped for the current step); True if it is to be applied;
* ``resend(now) -> list[int]``: robots whose readings should be published again;
* ``wake(now)``: the next time something is due (the loop sleeps until then);
* ``retire(ks)``: robots whose learner has left; ``resume(now)``: after a pause;
* ``finish(k, done)``: robot k's learner said (``status``) whether it has finished its run;
* ``rejoin(now) -> list[int]``: while paused, robots that are not live, to re-send the
  current readings to (a learner restarted during a pause answers and is live again
  before the swarm resumes);
* ``over(now)``: the run is over (below); the bridge then exits.

The end of a run (docs/architecture.md section 5.1): a robot has work left while it is
live (it answers), whatever its phase: learning, the final-pool re-test or the final
test. A learner that is done answers one more reading with a stop and exits; its robot is
then parked at its first missed step (no miss is counted): its body stays in the arena
with its wheels stopped (every step stops a robot that did not answer) and its readings
are still published. The run is over once some learner has finished or left and no robot
is live any more, so a restarted learner that is behind keeps the bridge stepping until
it is done too. A robot that is stale by the rules above but has not left (its learner
is still on the graph: slow, or frozen) holds the end for at most ``startup_timeout``
more; one that answers in that time is live again. Before any learner has finished or
left (start-up, a swarm that is all silent for a while) the bridge keeps waiting.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

RESEND_FRACTION = 0.2          # re-send readings after this fraction of step_timeout
STARTUP_RESEND_S = 0.25        # re-send step 0 this often while robots are starting

Log = Callable[[str, str], None]     # (level 'info' | 'warning', text)


def _no_log(_level: str, _text: str) -> None:
    pass


@dataclass
class StepReport:
    """What closing a step found (the bridge logs nothing itself: the scheduler did)."""

    stopped: list[int] = field(default_factory=list)   # wheels to 0 for the next step
    started: bool = False                              # start-up ended with this step


class _Scheduler:
    def __init__(self, names: Sequence[str], step_timeout: float, max_misses: int,
                 startup_timeout: float, log: Log = _no_log) -> None:
        self.names = list(names)
        self.n = len(self.names)
        self.step_timeout = step_timeout
        self.max_misses = max_misses
        self.startup_timeout = startup_timeout
        self.log = log
        self.live = [True] * self.n
        self.finished = [False] * self.n   # its learner said it is done
        self.left = [False] * self.n       # its learner has left (until it answers again)
        self.startup = True
        self.timeouts = 0
        self.departed = 0
        # Some learner finished or left: from then on the run ends when no robot is live
        # (before, a silent swarm is waited for, as at start-up).
        self.ending = False
        self._rejoin_at = -math.inf
        self._idle_since: float | None = None   # since when no robot is live (ending)
        self.changed = True            # live/stale set or counters changed: publish status

    def live_names(self) -> list[str]:
        return [n for n, live in zip(self.names, self.live) if live]

    def stale_names(self) -> list[str]:
        return [n for n, live in zip(self.names, self.live) if not live]

    def finished_names(self) -> list[str]:
        return [n for n, done in zip(self.names, self.finished) if done]

    def finish(self, k: int, done: bool) -> None:
        """Robot k's learner reported whether it is done (a later report of another
        phase, e.g. a resumed run with more iterations, undoes it)."""
        if not 0 <= k < self.n or self.finished[k] == done:
            return
        self.finished[k] = done
        self.changed = True
        if done:
            self.ending = True
            self.log('info', f'{self.names[k]} finished: parked once it stops answering '
                             '(wheels stopped, readings still published)')

    def rejoin(self, now: float) -> list[int]:
        if now < self._rejoin_at:
            return []
        self._rejoin_at = now + STARTUP_RESEND_S
        return [k for k in range(self.n) if not self.live[k]]

    def over(self, now: float) -> bool:
        """The run is over: some learner finished or left, no robot is live, and every
        robot that is not live has left or finished, or ``startup_timeout`` has passed
        since the last one stopped answering (a stale robot still on the graph may be
        only slow)."""
        if self.startup or not self.ending or any(self.live):
            self._idle_since = None
            return False
        if self._idle_since is None:
            self._idle_since = now
        present = [k for k in range(self.n) if not self.left[k] and not self.finished[k]]
        return not present or now - self._idle_since >= self.startup_timeout

    def _back(self, k: int) -> None:
        self.left[k] = False            # it answers: whatever left, a learner is back

    def retire(self, gone: Sequence[int]) -> list[int]:
        """Stop waiting for robots whose learner has left; returns those newly retired."""
        out = []
        for k in dict.fromkeys(gone):
            if 0 <= k < self.n:
                self.ending = True          # stale or not: a learner has left
                self.left[k] = True
            if 0 <= k < self.n and self.live[k]:
                self._drop(k)
                self.departed += 1
                out.append(k)
        if out:
            self.changed = True
            self.log('info', f'{[self.names[k] for k in out]}: learner left, no longer '
                             'waited for')
        return out

    def _drop(self, k: int) -> None:
        self.live[k] = False


class Lockstep(_Scheduler):
    """Publish step s, wait for every live robot's answer stamped for s, then step.

    A live robot silent for ``step_timeout`` is stopped for that step and gets a miss;
    after ``max_misses`` misses in a row it is stale (not waited for) until it answers
    a current step (an old stamp, maybe a replay, never revives it). Readings are
    re-sent to live robots that have not answered after ``RESEND_FRACTION`` of the
    timeout. Start-up: step 0 is re-sent every
    ``STARTUP_RESEND_S`` until every robot answered or ``startup_timeout`` passed;
    robots silent by then start stale. With no live robot the bridge still steps, once
    per ``step_timeout``.
    """

    def __init__(self, names: Sequence[str], step_timeout: float, max_misses: int,
                 startup_timeout: float, now: float, log: Log = _no_log) -> None:
        super().__init__(names, step_timeout, max_misses, startup_timeout, log)
        self.answered = [False] * self.n
        self.misses = [0] * self.n
        self.begin(now)
        self.deadline = now + startup_timeout
        self._resend_every = STARTUP_RESEND_S
        self.resend_at = now + STARTUP_RESEND_S

    def begin(self, now: float) -> None:
        self.answered = [False] * self.n
        self.pending = sum(self.live)          # live robots that have not answered
        self.deadline = now + self.step_timeout
        self._resend_every = max(RESEND_FRACTION * self.step_timeout, 0.001)
        self.resend_at = now + self._resend_every

    def command(self, k: int, current: bool, now: float) -> bool:
        if not current:
            # An old stamp never revives a robot or counts: it may be a replay.
            return False
        self._back(k)
        if not self.live[k]:
            # An answer for the current step shows the robot is back: wait for it again.
            self.live[k] = True
            self.misses[k] = 0
            self.changed = True
            if not self.startup:
                self.log('info', f'{self.names[k]} answers again: live')
            if not self.answered[k]:
                self.pending += 1
        if not self.answered[k]:
            self.answered[k] = True
            self.pending -= 1
            self.misses[k] = 0
            return True
        return False                            # an old stamp or a second answer

    def due(self, now: float) -> bool:
        if now >= self.deadline:
            return True
        return self.pending <= 0 and any(self.live)

    def close_step(self, now: float) -> StepReport:
        report = StepReport(stopped=[k for k in range(self.n) if not self.answered[k]])
        if self.pending > 0 or not any(self.live):
            self._on_timeout()
        if self.startup:
            self.startup = False
            self.changed = True
            report.started = True
        return report

    def _on_timeout(self) -> None:
        went_stale = []
        parked = []
        for k in range(self.n):
            if self.live[k] and not self.answered[k]:
                if self.startup:
                    went_stale.append(k)     # never answered: not waited for from now on
                    continue
                if self.finished[k]:
                    # Done: it answered its last reading (with a stop) and is leaving;
                    # not a miss, and not waited for again (parked).
                    parked.append(k)
                    continue
                self.timeouts += 1
                self.misses[k] += 1
                self.changed = True
                if self.misses[k] >= self.max_misses:
                    went_stale.append(k)
        for k in went_stale + parked:
            self.live[k] = False
        if parked:
            self.changed = True
        if went_stale:
            names = [self.names[k] for k in went_stale]
            if self.startup:
                self.log('warning', f'start-up: no answer within {self.startup_timeout} s '
                                    f'from {names}; starting without them (they join when '
                                    'they answer)')
            else:
                self.log('warning', f'{names} missed {self.max_misses} step(s) in a row: '
                                    'stale, no longer waited for')

    def resend(self, now: float) -> list[int]:
        if now < self.resend_at:
            return []
        self.resend_at = now + self._resend_every
        return [k for k in range(self.n) if self.live[k] and not self.answered[k]]

    def wake(self, now: float) -> float:
        return min(self.resend_at, self.deadline)

    def resume(self, now: float) -> None:
        # A fresh timeout: nobody is penalised for the pause. In start-up that is a whole
        # start-up window (a bridge started paused and resumed at once must still wait for
        # learners that are slow to come up, not one step timeout).
        self.deadline = now + (self.startup_timeout if self.startup else self.step_timeout)
        self.resend_at = now

    def _drop(self, k: int) -> None:
        self.live[k] = False
        self.misses[k] = 0
        if not self.answered[k]:
            self.pending -= 1


class FreeRun(_Scheduler):
    """Step every ``period_wall`` seconds (0: as fast as possible) with each robot's
    latest command, whatever its stamp.

    Start-up gives the robots up to ``startup_timeout`` for their first command (step 0
    re-sent to the silent ones) so the first seconds are not lost to discovery. A command
    older than ``step_timeout`` is replaced by a stop (watchdog, counted once per
    silence in ``timeouts``); a robot silent for ``max_misses * step_timeout`` is stale.
    """

    def __init__(self, names: Sequence[str], step_timeout: float, max_misses: int,
                 startup_timeout: float, period_wall: float, now: float,
                 log: Log = _no_log) -> None:
        super().__init__(names, step_timeout, max_misses, startup_timeout, log)
        self.period_wall = period_wall
        self.last_cmd = [-math.inf] * self.n
        self._stopped = [True] * self.n         # wheels stopped by the watchdog (or never set)
        self._startup_end = now + startup_timeout
        self.resend_at = now
        self.next_step = now

    def command(self, k: int, current: bool, now: float) -> bool:
        self._back(k)
        self.last_cmd[k] = now
        self._stopped[k] = False
        if not self.live[k]:
            self.live[k] = True
            self.changed = True
        return True

    def due(self, now: float) -> bool:
        if self.startup:
            return all(c > -math.inf for c in self.last_cmd) or now >= self._startup_end
        return now >= self.next_step

    def close_step(self, now: float) -> StepReport:
        report = StepReport()
        if self.startup:
            self.startup = False
            self.live = [c > -math.inf for c in self.last_cmd]
            self.changed = True
            report.started = True
            self.next_step = now
        stale_after = self.step_timeout * self.max_misses
        for k in range(self.n):
            age = now - self.last_cmd[k]
            if age > self.step_timeout:
                if not self._stopped[k]:
                    self._stopped[k] = True
                    self.timeouts += 1
                    self.changed = True
                report.stopped.append(k)          # watchdog: a silent robot stops
            if self.live[k] and age > stale_after:
                self.live[k] = False
                self.changed = True
                self.log('warning', f'{self.names[k]} silent for {stale_after:.2f} s: stale')
        return report

    def begin(self, now: float) -> None:
        if self.startup:
            return
        # Do not try to catch up more than one second of lag in a burst.
        self.next_step = max(self.next_step + self.period_wall, now - 1.0)

    def resend(self, now: float) -> list[int]:
        if not self.startup or now < self.resend_at:
            return []
        self.resend_at = now + STARTUP_RESEND_S
        return [k for k in range(self.n) if self.last_cmd[k] == -math.inf]

    def wake(self, now: float) -> float:
        if self.startup:
            return min(self.resend_at, self._startup_end)
        return self.next_step

    def resume(self, now: float) -> None:
        self.next_step = now
        if self.startup:                 # the start-up window counts from the resume
            self._startup_end = now + self.startup_timeout
            self.resend_at = now


def make_scheduler(cfg: Any, now: float, log: Log = _no_log) -> 'Lockstep | FreeRun':
    """The scheduler for a bridge configuration (``bridge_params.BridgeConfig``:
    ``mode``, ``robot_names``, ``step_timeout``, ``max_misses``, ``startup_timeout``,
    ``control_period``, ``real_time_factor``)."""
    if cfg.mode == 'free_run':
        period_wall = cfg.control_period / cfg.real_time_factor if cfg.real_time_factor else 0.0
        return FreeRun(cfg.robot_names, cfg.step_timeout, cfg.max_misses, cfg.startup_timeout,
                       period_wall, now, log)
    return Lockstep(cfg.robot_names, cfg.step_timeout, cfg.max_misses, cfg.startup_timeout,
                    now, log)


class RunClock:
    """Wall-time accounting of a run: start-up, pauses, and where a step's time goes
    (arena, publishing, the rest is waiting). Times (wall s, CPU s) are passed in."""

    def __init__(self, now: float, paused: bool) -> None:
        self.t_start = now
        self.start_wall: Optional[float] = None     # start-up over (stepping began)
        self.start_step = 0
        self.start_cpu = 0.0
        self.paused_wall = 0.0
        self.paused_since: Optional[float] = now if paused else None
        self.t_arena = 0.0
        self.t_publish = 0.0
        self.steps_timed = 0

    def started(self, now: float, step: int, cpu: float) -> None:
        self.start_wall, self.start_step, self.start_cpu = now, step, cpu
        # A pause before stepping began (bridge.start_paused) is not part of the run's
        # wall time: counting it made the RTF too high, or 0 (negative wall time).
        self.paused_wall = 0.0

    def pause(self, now: float) -> None:
        if self.paused_since is None:
            self.paused_since = now

    def resume(self, now: float) -> None:
        if self.paused_since is not None:
            self.paused_wall += now - self.paused_since
        self.paused_since = None

    def timed_step(self, arena_s: float, publish_s: float) -> None:
        self.t_arena += arena_s
        self.t_publish += publish_s
        self.steps_timed += 1

    def rtf(self, now: float, step: int, period_ns: int) -> float:
        """Simulated seconds per wall second since start-up, pauses left out."""
        if self.start_wall is None:
            return 0.0
        paused = self.paused_wall + (now - self.paused_since if self.paused_since else 0.0)
        wall = now - self.start_wall - paused
        sim = (step - self.start_step) * period_ns * 1e-9
        return sim / wall if wall > 0 else 0.0

    def report(self, now: float, step: int, period_ns: int, cpu: float,
               arena_timing: dict[str, float]) -> dict[str, Any]:
        """The exit summary's timing fields (per step, in ms)."""
        steps = step - self.start_step if self.start_wall is not None else 0
        wall = (now - self.start_wall - self.paused_wall) if self.start_wall else 0.0
        timed = max(self.steps_timed, 1)
        per_step = wall / steps * 1e3 if steps else 0.0
        arena_ms = self.t_arena / timed * 1e3
        publish_ms = self.t_publish / timed * 1e3
        return {
            'steps': steps, 'wall_time': wall, 'rtf': self.rtf(now, step, period_ns),
            'ms_per_step': per_step,
            # CPU of the bridge process per step: on a shared 2-core machine the wall
            # time depends on the neighbours, this does much less.
            'cpu_ms_per_step': (cpu - self.start_cpu) / steps * 1e3 if steps else 0.0,
            'arena_ms': arena_ms, 'publish_ms': publish_ms,
            'wait_ms': max(per_step - arena_ms - publish_ms, 0.0),
            'physics_ms': arena_timing.get('physics_s', 0.0) / timed * 1e3,
            'rays_ms': arena_timing.get('rays_s', 0.0) / timed * 1e3,
            'startup_s': (self.start_wall - self.t_start) if self.start_wall else None,
        }


class ExitsFile:
    """The launcher's ``exit_codes.txt``: one ``robot_<k> <code>`` line per learner that
    ended. ``new_names()`` returns the names of lines added since the last call."""

    def __init__(self, path: str) -> None:
        self.path = path
        self._read = 0             # bytes already handled

    def new_names(self) -> list[str]:
        if not self.path:
            return []
        try:
            with open(self.path, 'rb') as f:
                f.seek(self._read)
                chunk = f.read(1 << 20)        # a bounded read: the file is a few lines
        except OSError:
            return []
        # Whole lines only: the launcher may be half-way through writing one.
        cut = chunk.rfind(b'\n') + 1
        self._read += cut
        names = []
        for line in chunk[:cut].decode(errors='replace').splitlines():
            parts = line.split()
            if parts:
                names.append(parts[0])
        return names
