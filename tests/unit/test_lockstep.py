"""The sim bridge's step scheduling (sim_bridge/lockstep.py), ROS-free, on a fake clock."""
from __future__ import annotations

import pytest

from sim_bridge.lockstep import (RESEND_FRACTION, STARTUP_RESEND_S, ExitsFile, FreeRun,
                                 Lockstep)

NAMES = ['robot_0', 'robot_1', 'robot_2']


class Clock:
    """A fake monotonic clock: time moves only when the test says so."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> float:
        self.t += dt
        return self.t


class Log(list):
    def __call__(self, level: str, text: str) -> None:
        self.append((level, text))


def started(names=NAMES, timeout=0.5, misses=3) -> tuple[Lockstep, Clock, Log]:
    """A lockstep scheduler past start-up with every robot live, waiting on step 1."""
    clock, log = Clock(), Log()
    s = Lockstep(names, timeout, misses, startup_timeout=10.0, now=clock(), log=log)
    for k in range(len(names)):
        assert s.command(k, True, clock())
    assert s.due(clock())
    assert s.close_step(clock()).started
    s.begin(clock())
    return s, clock, log


def test_steps_once_every_live_robot_answered_the_current_stamp() -> None:
    s, clock, _ = started()
    assert not s.due(clock())
    assert s.command(0, True, clock()) and s.command(1, True, clock())
    assert not s.command(0, True, clock())          # a second answer is not applied
    assert not s.command(2, False, clock())         # an old stamp is not an answer
    assert not s.due(clock())
    assert s.command(2, True, clock())
    assert s.due(clock())
    report = s.close_step(clock())
    assert report.stopped == [] and not report.started and s.timeouts == 0


def test_a_silent_robot_is_stopped_missed_then_stale_and_back_on_a_current_answer() -> None:
    s, clock, log = started(misses=2)
    for step in range(2):
        s.command(0, True, clock())
        s.command(1, True, clock())
        assert not s.due(clock.advance(0.49))
        assert s.due(clock.advance(0.02))            # the deadline passed
        report = s.close_step(clock())
        assert report.stopped == [2]                 # its wheels stop for this step
        s.begin(clock())
    assert s.timeouts == 2 and s.live_names() == ['robot_0', 'robot_1']
    assert s.stale_names() == ['robot_2'] and 'stale' in log[-1][1]
    # Not waited for any more: the others alone make the step.
    s.command(0, True, clock())
    s.command(1, True, clock())
    assert s.due(clock())
    s.close_step(clock())
    s.begin(clock())
    # An old stamp (maybe a replay of its last command) never revives it ...
    assert not s.command(2, False, clock())
    assert s.stale_names() == ['robot_2']
    # ... an answer for the current step does; it is then waited for.
    assert s.command(2, True, clock())
    assert s.live_names() == NAMES and 'answers again' in log[-1][1]
    s.close_step(clock())
    s.begin(clock())
    s.command(0, True, clock())
    s.command(1, True, clock())
    assert not s.due(clock())
    assert s.command(2, True, clock()) and s.due(clock())


def test_readings_are_resent_to_the_robots_that_have_not_answered() -> None:
    s, clock, _ = started(timeout=1.0)
    s.command(1, True, clock())
    assert s.resend(clock()) == []
    clock.advance(RESEND_FRACTION * 1.0 + 1e-6)
    assert s.resend(clock()) == [0, 2]
    assert s.resend(clock()) == []                   # not again before the next interval
    assert s.wake(clock()) == pytest.approx(clock() + RESEND_FRACTION)


def test_startup_waits_for_everyone_then_starts_without_the_silent() -> None:
    clock, log = Clock(), Log()
    s = Lockstep(NAMES, 0.5, 3, startup_timeout=5.0, now=clock(), log=log)
    s.command(0, True, clock())
    assert not s.due(clock.advance(1.0))             # step_timeout does not apply yet
    assert s.resend(clock()) == [1, 2]               # step 0 re-sent while starting
    assert not s.due(clock.advance(3.9))
    assert s.due(clock.advance(0.2))
    report = s.close_step(clock())
    assert report.started and report.stopped == [1, 2]
    assert s.live_names() == ['robot_0'] and s.timeouts == 0   # no misses at start-up
    assert 'start-up' in log[-1][1]


def test_with_no_live_robot_it_still_steps_once_per_timeout() -> None:
    clock = Clock()
    s = Lockstep(NAMES, 0.5, 3, startup_timeout=1.0, now=clock())
    assert s.due(clock.advance(1.0))
    s.close_step(clock())
    s.begin(clock())
    assert s.live_names() == []
    assert not s.due(clock.advance(0.4))
    assert s.due(clock.advance(0.2))


def test_a_departed_learner_is_not_waited_for_and_counted_once() -> None:
    s, clock, log = started()
    s.command(0, True, clock())
    assert s.retire([2, 2, 7]) == [2]                # unknown index and repeats ignored
    assert s.retire([2]) == [] and s.departed == 1
    assert 'learner left' in log[-1][1]
    s.command(1, True, clock())
    assert s.due(clock()) and s.timeouts == 0


def test_resume_gives_a_fresh_timeout() -> None:
    s, clock, _ = started(timeout=0.5)
    clock.advance(5.0)                               # paused meanwhile
    s.resume(clock())
    assert not s.due(clock.advance(0.4))
    assert s.resend(clock()) == [0, 1, 2]


def test_a_resume_in_start_up_gives_a_whole_start_up_window() -> None:
    # A bridge started paused and resumed at once: a learner still coming up is waited for
    # (it was cut to one step timeout, and the slow robot started stale, unseen by
    # the timeout counters, so a held run differed from an unheld one).
    clock, log = Clock(), Log()
    s = Lockstep(NAMES, 0.5, 3, startup_timeout=10.0, now=clock(), log=log)
    clock.advance(30.0)                              # paused, longer than start-up
    s.resume(clock())
    s.command(0, True, clock())
    s.command(1, True, clock())
    assert not s.due(clock.advance(9.0))
    assert s.resend(clock()) == [2]
    s.command(2, True, clock())
    assert s.due(clock())
    assert s.close_step(clock()).started and all(s.live) and log == []
    f = FreeRun(NAMES, 0.5, 2, startup_timeout=3.0, period_wall=0.1, now=clock(), log=log)
    clock.advance(30.0)
    f.resume(clock())
    f.command(0, False, clock())
    assert not f.due(clock.advance(2.0)) and f.resend(clock()) == [1, 2]
    assert f.due(clock.advance(1.5))


def test_free_run_steps_on_its_period_with_a_watchdog() -> None:
    clock, log = Clock(), Log()
    s = FreeRun(NAMES[:2], 0.5, 2, startup_timeout=3.0, period_wall=0.1, now=clock(), log=log)
    assert s.resend(clock()) == [0, 1]
    assert s.command(0, False, clock())              # any stamp is taken
    assert not s.due(clock.advance(STARTUP_RESEND_S))
    assert s.resend(clock()) == [1]
    assert s.due(clock.advance(3.0))                 # start-up over without robot_1
    s.command(0, False, clock())
    report = s.close_step(clock())
    assert report.started and report.stopped == [1] and s.live_names() == ['robot_0']
    s.begin(clock())
    assert not s.due(clock.advance(0.05)) and s.due(clock.advance(0.06))
    assert s.close_step(clock()).stopped == [1]      # never commanded: stays stopped
    s.begin(clock())
    # robot_0 falls silent: stopped after step_timeout (counted once), stale after 2x.
    clock.advance(0.6)
    assert s.close_step(clock()).stopped == [0, 1] and s.timeouts == 1
    assert s.close_step(clock.advance(0.1)).stopped == [0, 1] and s.timeouts == 1
    s.close_step(clock.advance(0.4))
    assert s.live_names() == [] and 'stale' in log[-1][1]
    s.command(0, False, clock())
    assert s.live_names() == ['robot_0'] and s.close_step(clock()).stopped == [1]


def test_free_run_does_not_burst_to_catch_up_more_than_a_second() -> None:
    clock = Clock()
    s = FreeRun(NAMES[:1], 0.5, 2, startup_timeout=0.0, period_wall=0.1, now=clock())
    s.close_step(clock())
    s.begin(clock.advance(10.0))                    # a 10 s stall
    assert s.next_step == pytest.approx(clock() - 1.0)


def test_exits_file_yields_whole_new_lines_once(tmp_path) -> None:
    path = tmp_path / 'exit_codes.txt'
    exits = ExitsFile(str(path))
    assert exits.new_names() == []                   # no file yet
    path.write_text('robot_1 3\nrobot_2')            # the second line is half-written
    assert exits.new_names() == ['robot_1']
    with path.open('a') as f:
        f.write(' 0\n\n')
    assert exits.new_names() == ['robot_2']
    assert exits.new_names() == [] and ExitsFile('').new_names() == []


# ------------------------------------------------------------------ the end of a run
def _step(s: Lockstep, clock: Clock, answering: list[int]) -> None:
    for k in answering:
        s.command(k, True, clock())
    if not s.due(clock()):
        clock.advance(s.step_timeout + 1e-6)
    assert s.due(clock())
    s.close_step(clock())
    s.begin(clock())


def test_the_run_is_not_over_while_a_restarted_robot_still_answers() -> None:
    s, clock, log = started()
    assert not s.over(clock())
    s.retire([1])                                    # robot_1 killed: its learner left
    assert not s.over(clock())
    for k in (0, 2):                                 # the others finish and leave
        s.finish(k, True)
    assert 'finished' in log[-1][1] and s.finished_names() == ['robot_0', 'robot_2']
    _step(s, clock, [0, 2])                          # their last answer (a stop)
    assert not s.over(clock())                              # still live until they have left
    s.retire([0, 2])
    assert s.over(clock())                                  # nobody left: over
    # ... unless robot_1 was restarted: an old stamp does not count, an answer for the
    # current step makes it live, and it holds the run alone (the parked robots are not
    # waited for) until it is done and leaves too.
    s.command(1, False, clock())
    assert s.over(clock())
    s.command(1, True, clock())
    assert not s.over(clock())
    _step(s, clock, [1])
    assert not s.over(clock()) and s.live_names() == ['robot_1']
    s.finish(1, True)
    _step(s, clock, [1])
    assert not s.over(clock())
    s.retire([1])
    assert s.over(clock()) and s.departed == 4


def test_a_stale_robot_holds_the_end_for_startup_timeout_a_silent_swarm_longer() -> None:
    s, clock, _ = started(misses=2)                  # startup_timeout 10 s
    for _ in range(2):
        _step(s, clock, [0, 1])                      # robot_2 silent: stale
    assert s.stale_names() == ['robot_2']
    assert not s.over(clock())                       # nobody finished or left yet
    for _ in range(2):
        _step(s, clock, [])                          # the whole swarm silent
    assert s.live_names() == [] and not s.over(clock.advance(60.0))   # waited for
    s.command(0, False, clock())
    s.command(1, False, clock())
    s.finish(0, True)
    s.finish(1, True)
    s.retire([0, 1])
    # robot_2 is stale but still there (slow, or frozen): it may yet answer.
    assert not s.over(clock())
    assert not s.over(clock.advance(9.0))
    s.command(2, True, clock())                      # it does (the current step): live
    assert not s.over(clock.advance(20.0))
    for _ in range(3):
        _step(s, clock, [])                          # the step it answered, 2 misses: stale
    assert not s.over(clock())
    assert s.over(clock.advance(10.0))               # not back within startup_timeout
    s2, clock2, _ = started()
    s2.retire([0, 1, 2])                             # all left: over at once
    assert s2.over(clock2())


def test_a_finished_report_is_undone_by_a_later_phase_and_not_before_startup() -> None:
    clock = Clock()
    s = Lockstep(NAMES[:1], 0.5, 3, startup_timeout=10.0, now=clock())
    s.finish(0, True)
    s.retire([0])
    assert not s.over(clock())                       # start-up is not over
    s.finish(0, False)
    assert s.finished_names() == []
    s.finish(5, True)                                # unknown index: ignored
    assert s.finished_names() == []


def test_while_paused_robots_that_are_not_live_get_the_readings_again() -> None:
    s, clock, _ = started()
    s.retire([1])                                    # killed; restarted during a pause
    assert s.rejoin(clock()) == [1]
    assert s.rejoin(clock.advance(STARTUP_RESEND_S / 2)) == []
    assert s.rejoin(clock.advance(STARTUP_RESEND_S)) == [1]
    assert s.command(1, True, clock())               # it answers: live before the resume
    assert s.live_names() == NAMES and s.rejoin(clock.advance(1.0)) == []


def test_a_finished_robot_that_stops_answering_is_parked_without_misses() -> None:
    s, clock, log = started(misses=3)
    s.finish(2, True)
    _step(s, clock, [0, 1, 2])                       # its last answer (a stop)
    _step(s, clock, [0, 1])                          # then it is gone: one timeout
    assert s.stale_names() == ['robot_2'] and s.timeouts == 0
    assert 'missed' not in log[-1][1]
    _step(s, clock, [0, 1])
    assert s.timeouts == 0                           # not waited for any more
