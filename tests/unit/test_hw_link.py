"""The hardware bridge's link logic (hw_bridge/protocol/link.py), ROS-free: a fake
transport (scripted answers and failures) and the fake robot on a pty; time is passed in."""
from __future__ import annotations

import threading
from collections import deque

import pytest

from hw_bridge.fake_robot import FakeRobot
from hw_bridge.protocol import AnswerTimeout, LinkError, SerialLink, make_backend
from hw_bridge.protocol.link import LinkConfigError, LinkWorker, RobotLink

IR_LINE = b'n,' + b','.join(str(v).encode() for v in range(8))


class FakeTransport:
    """SerialLink's interface; ``script`` decides each answer (bytes, or an exception
    to raise), ``opens`` each open() (None: success, or an exception)."""

    def __init__(self) -> None:
        self.port = 'fake://robot'
        self.is_open = False
        self.discarded_lines = 0
        self.commands: list[bytes] = []
        self.opens: deque = deque()
        self.script: deque = deque()
        self.open_calls = 0

    def open(self) -> None:
        self.open_calls += 1
        outcome = self.opens.popleft() if self.opens else None
        if outcome is not None:
            raise outcome
        self.is_open = True

    def close(self) -> None:
        self.is_open = False

    def transact(self, command: bytes, letter: str, timeout: float) -> bytes:
        if not self.is_open:
            raise LinkError('not open')
        self.commands.append(command)
        answer = self.script.popleft() if self.script else None
        if isinstance(answer, BaseException):
            raise answer
        if answer is None:
            answer = b'd' if letter == 'd' else IR_LINE
        return answer


class Log(list):
    def __call__(self, level: str, text: str) -> None:
        self.append((level, text))


def make(transport=None, **kw):
    t = transport or FakeTransport()
    log = Log()
    link = RobotLink(t, make_backend('epuck', max_speed_mps=0.129), watchdog_s=0.5,
                     answer_timeout_s=0.05, reconnect_max_s=2.0, wall_ns=lambda: 1000,
                     log=log, **kw)
    return link, t, log


def test_first_tick_connects_stops_the_motors_and_reads() -> None:
    link, t, _ = make()
    raw, stamp = link.tick(0.0)
    assert t.commands == [b'D,0,0\r', b'N\r'] and raw == list(range(8)) and stamp == 1000
    assert link.changed and link.is_up and link.sent == (0, 0)
    assert link.tick(0.1) is not None and t.commands[-1] == b'N\r'    # no speed resent


def test_commands_drive_until_the_watchdog_stops_them() -> None:
    link, t, log = make()
    link.tick(0.0)
    link.command((500, -500), 1.0)
    assert ('info', 'commands arriving: motors follow cmd_vel') in log
    link.tick(1.1)
    assert t.commands[-2] == b'D,500,-500\r' and link.sent == (500, -500)
    link.tick(1.4)                                       # within watchdog_s: unchanged
    assert t.commands[-1] == b'N\r' and t.commands[-2] == b'N\r'
    link.tick(1.6)                                       # 0.6 s without a command
    assert t.commands[-2] == b'D,0,0\r' and link.watchdog_active
    assert link.counters['watchdog_stops'] == 1 and 'watchdog' in log[-1][1]
    link.tick(1.8)
    assert link.counters['watchdog_stops'] == 1          # counted once per silence


def test_protocol_errors_are_counted_stop_the_motors_and_nothing_is_read() -> None:
    link, t, _ = make()
    link.tick(0.0)
    link.command((300, 300), 0.0)
    t.script.extend([b'd', AnswerTimeout('late')])     # speed acked, IR answer lost
    assert link.tick(0.1) is None
    assert link.counters['timeouts'] == 1 and t.commands[-1] == b'D,0,0\r'
    t.script.extend([b'd', b'n,1,2'])                  # a short IR answer
    assert link.tick(0.2) is None and link.counters['malformed'] == 1
    assert link.tick(0.3) is not None and t.commands[-2] == b'D,300,300\r'   # resent


def test_a_lost_link_reconnects_with_backoff_and_logs_once() -> None:
    link, t, log = make()
    link.tick(0.0)
    link.changed = False
    t.script.append(LinkError('EIO'))
    assert link.tick(1.0) is None and not link.is_up and link.changed
    assert link.counters['link_drops'] == 1 and 'link lost' in log[-1][1]
    t.opens.extend([LinkError('gone')] * 5)
    now, attempts = 1.0, []
    while len(attempts) < 5:
        before = t.open_calls
        link.tick(now)
        if t.open_calls > before:
            attempts.append(now)
        now = round(now + 0.05, 2)
    gaps = [b - a for a, b in zip(attempts, attempts[1:])]
    assert gaps == pytest.approx([0.1, 0.2, 0.4, 0.8], abs=0.051)   # doubling from 0.1 s
    assert sum('link lost' in m or 'gone' in m for _, m in log) == 1   # no log per retry
    link.tick(now + 2.0)
    assert link.is_up and link.counters['reconnects'] == 1
    assert t.commands[-2:] == [b'D,0,0\r', b'N\r']      # safe start after reconnecting


def test_backoff_is_capped() -> None:
    link, t, _ = make()
    t.opens.extend([LinkError('gone')] * 50)
    now, attempts = 0.0, []
    for _ in range(2000):
        before = t.open_calls
        link.tick(now)
        if t.open_calls > before:
            attempts.append(now)
        now = round(now + 0.05, 2)
    assert max(b - a for a, b in zip(attempts, attempts[1:])) == pytest.approx(2.0)


def test_a_malformed_url_is_a_configuration_error() -> None:
    link, t, _ = make()
    t.opens.append(ValueError('bad URL'))
    with pytest.raises(LinkConfigError, match='fake://robot'):
        link.tick(0.0)


def test_stop_motors_retries_then_closes() -> None:
    link, t, _ = make()
    link.tick(0.0)
    t.script.extend([AnswerTimeout('x'), AnswerTimeout('y'), b'd'])
    assert link.stop_motors() and not link.is_up
    assert t.commands[-3:] == [b'D,0,0\r'] * 3
    assert not link.stop_motors()                       # closed: nothing to do


def test_over_the_fake_robot_on_a_pty(tmp_path) -> None:
    with FakeRobot('epuck', ir_values=[0, 1, 2, 3, 4, 5, 6, 4095],
                   link_path=str(tmp_path / 'e0')) as fake:
        link, _, _ = make(SerialLink(fake.port))
        raw, _ = link.tick(0.0)
        assert raw == [0, 1, 2, 3, 4, 5, 6, 4095]
        link.command((100, 200), 0.0)
        link.tick(0.1)
        assert fake.wheel_speeds == (100, 200)
        assert link.stop_motors() and fake.wheel_speeds == (0, 0)


class BlockingTransport(FakeTransport):
    """Every transact after ``hang()`` blocks until ``release()`` (a port that hangs)."""

    def __init__(self) -> None:
        super().__init__()
        self._free = threading.Event()
        self._free.set()
        self.blocked = threading.Event()

    def hang(self) -> None:
        self._free.clear()

    def release(self) -> None:
        self._free.set()

    def transact(self, command: bytes, letter: str, timeout: float) -> bytes:
        if not self._free.is_set():
            self.blocked.set()
            self._free.wait()
        return super().transact(command, letter, timeout)


def test_worker_exchanges_commands_and_readings_without_touching_the_port() -> None:
    t = BlockingTransport()
    link, _, _ = make(t)
    worker = LinkWorker(link, period=0.01)
    worker.start()
    try:
        for _ in range(500):
            if worker.take_reading() is not None:
                break
            threading.Event().wait(0.01)
        else:
            pytest.fail('no reading from the worker')
        t.hang()
        assert t.blocked.wait(30)
        # The port hangs inside a transact: the node's side still works at once.
        worker.set_command((10, 10))
        status, _ = worker.status()
        assert status['link_up'] and status['busy_s'] >= 0.0
        assert not worker.stop(timeout=0.05)            # still inside the serial call
        t.release()
        assert worker.stop(timeout=30) and worker.motors_stopped
        assert t.commands[-1] == b'D,0,0\r' and not link.is_up
    finally:
        t.release()
        worker.stop(timeout=5)


def test_worker_reports_a_fatal_configuration_error() -> None:
    t = FakeTransport()
    t.opens.append(ValueError('bad URL'))
    link, _, _ = make(t)
    worker = LinkWorker(link, period=0.01)
    worker.start()
    assert worker.wait(timeout=30)                      # it ends by itself
    assert isinstance(worker.fatal, LinkConfigError)
