"""The learner's intake of ``/swarm/pbest``: what it keeps of what arrives, and why.

A learner has two readers of the topic: a best-effort "hot" one, always open, and a
reliable transient-local "catch-up" one, open only while the learner is behind (it
brings the writers' last messages and what the hot reader lost). ``Intake`` decides,
from raw bytes and their header alone, what to do with each message:

* its own messages echoed by DDS are ignored; others under its name are counted;
* malformed headers, impossible senders and (with keys) unsigned, wrongly signed,
  replayed or far-ahead messages are dropped and counted, and the verdict is remembered for the
  same bytes (a flood repeats itself), so a repeat costs no parsing or signature check;
* of each sender only the newest message waits for the next control step (a flood
  costs one deserialisation per sender and step), and senders of many messages per
  step are reported as flood senders (only messages that authenticated count: a
  flood under an honest robot's name is counted as unauthenticated, not blamed on it);
* the two readers' copies of one message ("twins") count once.

ROS-free (bytes in, bytes out; the header parser is given): the node creates and destroys the catch-up reader when
``behind()`` says so and deserialises what ``step()`` hands over.
"""
from __future__ import annotations

from collections import deque
from typing import Callable, Optional

from . import auth

FLOOD_PER_STEP = 10       # messages of one claimed sender between two readings: a flood
MAX_TRACKED_NAMES = 256   # bound on the per-name bookkeeping of unknown senders
TWINS_MEMORY = 4096       # bound on the raw messages remembered to pair the two readers' copies
DROPPED_MEMORY = 64       # recently dropped messages whose repeats are dropped at once
SENT_MEMORY = 8           # own messages remembered to recognise DDS's echoes
CATCH_UP_STEPS = 8        # a wait this many steps past the exchange time opens the catch-up reader


class Intake:
    """One robot's ``/swarm/pbest`` intake (see the module docstring)."""

    def __init__(self, robot_index: int, n_robots: int,
                 parse_header: Callable[[bytes], tuple],
                 verifier: Optional[auth.Verifier] = None, joined: bool = False) -> None:
        """``parse_header(raw)`` -> (robot, index, epoch, iteration, round, final, seq,
        tag offset), ValueError if malformed (``ros.cdr.parse_pbest_header``)."""
        self.index = robot_index
        self.robot = f'robot_{robot_index}'
        self.n_robots = n_robots
        self.verifier = verifier
        self._parse = parse_header
        self.joined = joined           # a first wait is over (or nothing to share)
        self.catch_up_open = False
        self.catch_ups = 0             # how often the catch-up reader was opened
        self._opened_ns = 0            # when (wall clock, as DDS source timestamps)
        # Counters (rejections in the records and on status).
        self.rejected = 0              # malformed headers, impossible senders
        self.own_name_rejected = 0
        self.superseded = 0
        self.flood_senders: set[str] = set()
        # raw -> copies seen by the hot reader only (> 0) or the catch-up reader only (< 0)
        self._twins: dict[bytes, int] = {}
        self.pending: dict[int, tuple[tuple, bytes]] = {}       # sender -> (key, raw)
        self._dropped: dict[bytes, tuple[Optional[str], str]] = {}  # raw -> (sender, why)
        self._step_counts: dict[str, int] = {}                   # claimed sender -> messages
        self._sent: deque[bytes] = deque(maxlen=SENT_MEMORY)

    # ---------------------------------------------------------------- readers
    def sent(self, raw: bytes) -> None:
        """A message this robot published (as signed): its echo is not a message."""
        self._sent.append(raw)

    def was_sent(self, raw: bytes) -> bool:
        return raw in self._sent

    def hot(self, data: bytes) -> None:
        """A message from the hot (best-effort) reader."""
        if self.catch_up_open or self._twins:
            n = self._twins.get(data, 0)
            if n < 0:                             # the catch-up reader's copy came first
                self._pair(data, n + 1)
                return
            if self.catch_up_open:
                self._pair(data, n + 1)
        self._take(data, count=True)

    def catch_up(self, data: bytes, source_timestamp_ns: int) -> None:
        """A message from the catch-up reader. Sent before the reader was opened: the
        writers' history, which the hot reader had (counted then) or lost, so used if new
        and counted never. Sent after: the hot reader gets it too; the first copy counts."""
        if source_timestamp_ns < self._opened_ns:
            self._take(data, count=False)
            return
        n = self._twins.get(data, 0)
        self._pair(data, n - 1)
        if n <= 0:
            self._take(data, count=True)

    def opened(self, now_ns: int) -> None:
        """The node opened the catch-up reader (now_ns: wall clock, ns)."""
        self.catch_up_open = True
        self._opened_ns = now_ns
        self.catch_ups += 1

    def closed(self) -> None:
        """The node closed the catch-up reader."""
        self.catch_up_open = False
        # Hot copies can no longer get a twin; catch-up copies still can.
        self._twins = {raw: n for raw, n in self._twins.items() if n < 0}

    def behind(self, waits_completed: int, phase: str, overdue_steps: int) -> bool:
        """Whether the catch-up reader should be open: until a first wait for the
        neighbours is over, or in a wait CATCH_UP_STEPS longer than the exchange time."""
        if waits_completed or phase in ('final_test', 'done'):
            self.joined = True
        return not self.joined or overdue_steps >= CATCH_UP_STEPS

    # ------------------------------------------------------------------- step
    def step(self) -> tuple[list[bytes], list[tuple[str, int]]]:
        """Once per control step: the newest message of each sender (to deserialise and
        use, oldest sender first) and the senders newly seen flooding (name, count)."""
        new_floods = []
        for name, count in self._step_counts.items():
            if (count > FLOOD_PER_STEP and name not in self.flood_senders
                    and len(self.flood_senders) < MAX_TRACKED_NAMES):
                self.flood_senders.add(name)
                new_floods.append((name, count))
        self._step_counts.clear()
        pending, self.pending = self.pending, {}
        return [data for _key, data in pending.values()], new_floods

    def counts(self) -> dict:
        a = (self.verifier.counts() if self.verifier is not None
             else dict.fromkeys(auth.COUNT_KEYS, 0))
        return {**a, 'own_name_rejected': self.own_name_rejected,
                'pbest_superseded': self.superseded,
                'flood_senders': sorted(self.flood_senders), 'catch_ups': self.catch_ups}

    # -------------------------------------------------------------- internals
    def _take(self, data: bytes, count: bool) -> None:
        """Sort one raw message by its header; the newest per sender waits. Drops are
        counted (with ``count``) and the verdict remembered for repeats."""
        seen = self._dropped.get(data)
        if seen is not None:
            if count:
                self._count_drop(*seen)
            return
        try:
            robot, idx, epoch, iteration, rnd, final, seq, tag_at = self._parse(data)
        except ValueError:
            why, robot = 'malformed', None
        else:
            why = None
            if robot == self.robot or idx == self.index:
                if data in self._sent:
                    return                        # our own, echoed by DDS
                why = 'own'                       # someone speaks in our name
            elif not 0 <= idx < self.n_robots or robot != f'robot_{idx}':
                why = 'invalid'
            elif self.verifier is not None:
                # Authenticated before it is kept: a forgery must not displace a real one.
                # Every verdict holds for the same bytes again (a replayed seq stays at
                # or below the last accepted one), so it is remembered with the others.
                why = self.verifier.check(robot, seq, data, tag_at, count=False)
        if why is not None:
            if len(self._dropped) >= DROPPED_MEMORY:
                self._dropped.clear()             # bounded; a flood refills it at once
            self._dropped[data] = (robot, why)
            if count:
                self._count_drop(robot, why)
            return
        if count:
            self._count_sender(robot)
        cur = self.pending.get(idx)
        if cur is not None:
            if count:
                self.superseded += 1
            if (epoch, iteration, rnd, final) < cur[0]:
                return                            # older than the one waiting: drop it
        self.pending[idx] = ((epoch, iteration, rnd, final), data)

    def _count_sender(self, robot: Optional[str]) -> None:
        counts = self._step_counts
        if robot is not None and (robot in counts or len(counts) < MAX_TRACKED_NAMES):
            counts[robot] = counts.get(robot, 0) + 1

    def _count_drop(self, robot: Optional[str], why: str) -> None:
        # Not counted for flood_senders: the name of a message that did not authenticate
        # is anyone's to claim, so a flood under an honest robot's name is counted as
        # what it is (unauthenticated, bad tag, replayed, ...), never blamed on the robot.
        if why == 'own':
            self.own_name_rejected += 1
        elif why in ('malformed', 'invalid'):
            self.rejected += 1
        else:
            self.verifier.count(why)

    def _pair(self, data: bytes, n: int) -> None:
        if n:
            if len(self._twins) >= TWINS_MEMORY:
                self._twins.clear()               # bounded; at worst a twin is counted
            self._twins[data] = n
        else:
            self._twins.pop(data, None)
