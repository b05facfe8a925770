"""One robot's serial link as the hardware bridge drives it: connect with backoff, safe
start, watchdog, one control tick; and the worker thread that owns it (ROS-free).

``RobotLink`` holds the logic (time comes in as ``now``, the transport is anything with
``SerialLink``'s ``open/close/is_open/transact/discarded_lines``, so tests use a fake
robot or a fake transport). ``LinkWorker`` runs ``RobotLink.tick`` in a thread of its own
that alone touches the port: a ``transact`` may block for seconds (answer deadlines,
drains after a timeout), and the node's executor must stay free for services and
shutdown. The node only hands over the latest command and takes the latest reading.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Optional

from .backends import Backend
from .errors import AnswerTimeout, LinkError, ProtocolError

Log = Callable[[str, str], None]       # (level 'info' | 'warning' | 'error', text)
Reading = tuple[list[int], int]        # raw IR values, wall-clock stamp in ns


def _no_log(_level: str, _text: str) -> None:
    pass


class LinkConfigError(ValueError):
    """The port cannot be used at all (e.g. a malformed pyserial URL): not retried."""


class RobotLink:
    """Connection state machine and control step of one robot (see the module docstring).

    Safety rules: the motors are stopped when no command came for ``watchdog_s``, after
    any protocol error (the wanted speed is sent again on the next tick), on every
    (re)connection and by ``stop_motors``. A dropped link is logged once and reopened
    with exponential backoff (0.1 s doubling, at most ``reconnect_max_s``).
    """

    def __init__(self, transport: Any, backend: Backend, *, watchdog_s: float,
                 answer_timeout_s: float, reconnect_max_s: float, port: str = '',
                 wall_ns: Callable[[], int] = time.time_ns, log: Log = _no_log) -> None:
        self.transport = transport
        self.backend = backend
        self.watchdog_s = watchdog_s
        self.answer_timeout_s = answer_timeout_s
        self.reconnect_max_s = reconnect_max_s
        self.port = port or getattr(transport, 'port', '')
        self.wall_ns = wall_ns
        self.log = log
        self.counters = dict(malformed=0, timeouts=0, discarded_lines=0, link_drops=0,
                             reconnects=0, watchdog_stops=0)
        self.last_error = ''
        self.watchdog_active = True
        self.sent: Optional[tuple[int, int]] = None    # last acknowledged wheel units
        self.changed = False                           # link went up or down
        self._wanted: tuple[int, int] = (0, 0)
        self._last_cmd: Optional[float] = None
        self._ever_up = False
        self._down_logged = False
        self._backoff = 0.0
        self._next_retry = 0.0

    @property
    def is_up(self) -> bool:
        return bool(self.transport.is_open)

    # ----- commands ----------------------------------------------------------------
    def command(self, units: tuple[int, int], now: float) -> None:
        """The wheel units of the latest valid command, received at ``now``."""
        self._wanted = units
        self._last_cmd = now
        if self.watchdog_active:
            self.watchdog_active = False
            self.log('info', 'commands arriving: motors follow cmd_vel')

    def wanted_units(self, now: float) -> tuple[int, int]:
        if self._last_cmd is None:
            return (0, 0)
        if now - self._last_cmd > self.watchdog_s:
            if not self.watchdog_active:
                self.watchdog_active = True
                self.counters['watchdog_stops'] += 1
                self.log('warning', f'watchdog: no cmd_vel for {self.watchdog_s} s, '
                                    'stopping the motors')
            return (0, 0)
        return self._wanted

    # ----- serial I/O ----------------------------------------------------------------
    def _set_units(self, units: tuple[int, int]) -> None:
        line = self.transport.transact(self.backend.encode_units(*units),
                                       self.backend.ack_prefix, self.answer_timeout_s)
        self.backend.parse_ack(line)
        self.sent = units

    def _try_stop(self) -> None:
        """Best-effort stop after a protocol error; a dead link is handled by the caller."""
        try:
            self._set_units((0, 0))
        except ProtocolError:
            self.sent = None   # unknown state: send again next tick

    def _link_lost(self, exc: Exception, now: float) -> None:
        self.transport.close()
        self.sent = None
        self.counters['link_drops'] += 1
        self.last_error = str(exc)
        self._backoff = 0.0
        self._next_retry = now
        self._down_logged = True
        self.changed = True
        self.log('error', f'link lost ({exc}); reconnecting, nothing is published until '
                          'the robot answers again')

    def _try_connect(self, now: float) -> bool:
        if now < self._next_retry:
            return False
        try:
            self.transport.open()
        except LinkError as exc:
            self.last_error = str(exc)
            if not self._down_logged:
                self._down_logged = True
                self.log('error', f'{exc}; retrying with backoff up to '
                                  f'{self.reconnect_max_s} s')
            self._backoff = min(self.reconnect_max_s, max(0.1, self._backoff * 2))
            self._next_retry = now + self._backoff
            return False
        except ValueError as exc:   # bad URL that slipped through validation
            raise LinkConfigError(f'port {self.port!r}: {exc}') from exc
        if self._ever_up:
            self.counters['reconnects'] += 1
        self._ever_up = True
        self._down_logged = False
        self._backoff = 0.0
        self.sent = None
        self.log('info', f'link up on {self.port}')
        return True

    def _protocol_error(self, exc: ProtocolError, now: float) -> None:
        self.counters['timeouts' if isinstance(exc, AnswerTimeout) else 'malformed'] += 1
        self.last_error = str(exc)
        try:
            self._try_stop()
        except LinkError as link_exc:
            self._link_lost(link_exc, now)

    def _failed(self, exc: LinkError | ProtocolError, now: float) -> None:
        if isinstance(exc, LinkError):
            self._link_lost(exc, now)
        else:
            self._protocol_error(exc, now)

    def tick(self, now: float) -> Optional[Reading]:
        """One control step: (re)connect if needed, send the wanted speeds if they changed,
        read the IR. Returns the raw reading and its stamp (the midpoint of request and
        answer, wall clock ns), or None (link down, protocol error: nothing to publish)."""
        if not self.transport.is_open:
            if not self._try_connect(now):
                return None
            try:
                # The robot may still run the speeds it had when the link dropped.
                self._set_units((0, 0))
            except (LinkError, ProtocolError) as exc:
                self._failed(exc, now)
                return None
            finally:
                self.changed = True
        try:
            wanted = self.wanted_units(now)
            if wanted != self.sent:
                self._set_units(wanted)
            t_send = self.wall_ns()
            line = self.transport.transact(self.backend.encode_read_ir(),
                                           self.backend.ir_prefix, self.answer_timeout_s)
            t_recv = self.wall_ns()
            raw = self.backend.parse_ir(line)
        except (LinkError, ProtocolError) as exc:
            self._failed(exc, now)
            return None
        finally:
            self.counters['discarded_lines'] = self.transport.discarded_lines
        return list(raw), (t_send + t_recv) // 2

    def stop_motors(self) -> bool:
        """Stop the wheels and close the port (shutdown; never raises). True if the
        robot acknowledged the stop."""
        if not self.transport.is_open:
            return False
        ok = False
        for _ in range(3):
            try:
                self._set_units((0, 0))
                ok = True
                break
            except (ProtocolError, LinkError):
                if not self.transport.is_open:
                    break
        self.transport.close()
        return ok

    def status(self) -> dict[str, Any]:
        return {'link_up': self.is_up,
                'wheels_units': list(self.sent) if self.sent is not None else None,
                'watchdog_active': self.watchdog_active, 'counters': dict(self.counters),
                'last_error': self.last_error}


class LinkWorker:
    """Runs ``RobotLink.tick`` every ``period`` seconds in its own thread (the only one
    that touches the port). Thread-safe exchange: ``set_command`` (latest wins),
    ``take_reading`` (each reading once), ``status`` (a copy after the last tick)."""

    def __init__(self, link: RobotLink, period: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.link = link
        self.period = period
        self.clock = clock
        self._lock = threading.Lock()
        self._command: Optional[tuple[tuple[int, int], float]] = None
        self._reading: Optional[Reading] = None
        self._status = link.status()
        self._changed = False
        self._busy_since: Optional[float] = None
        self.fatal: Optional[BaseException] = None     # LinkConfigError: the node exits 2
        self.motors_stopped = False
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name='serial-link', daemon=True)

    def start(self) -> None:
        self._thread.start()

    def set_command(self, units: tuple[int, int]) -> None:
        with self._lock:
            self._command = (units, self.clock())

    def take_reading(self) -> Optional[Reading]:
        with self._lock:
            reading, self._reading = self._reading, None
        return reading

    def status(self) -> tuple[dict[str, Any], bool]:
        """(status of the link after its last tick, whether it went up/down since the
        last call); ``busy_s``: how long the current serial call has been running."""
        with self._lock:
            status, changed, self._changed = dict(self._status), self._changed, False
            busy = self._busy_since
        status['busy_s'] = round(self.clock() - busy, 3) if busy is not None else 0.0
        return status, changed

    def _publish(self, reading: Optional[Reading]) -> None:
        with self._lock:
            if reading is not None:
                self._reading = reading
            self._status = self.link.status()
            if self.link.changed:
                self._changed = True
                self.link.changed = False

    def _run(self) -> None:
        next_tick = self.clock()
        try:
            while not self._stop.is_set():
                with self._lock:
                    command, self._command = self._command, None
                if command is not None:
                    self.link.command(*command)
                self._busy_since = self.clock()
                reading = self.link.tick(self._busy_since)
                self._busy_since = None
                self._publish(reading)
                # Fixed rate, but no burst to catch up after a long blocking call.
                next_tick = max(next_tick + self.period, self.clock())
                self._stop.wait(max(next_tick - self.clock(), 0.0))
        except Exception as exc:     # LinkConfigError, or a bug: the node reports it and exits
            self.fatal = exc
        finally:
            self._busy_since = self.clock()
            self.motors_stopped = self.link.stop_motors()
            self._busy_since = None
            self._publish(None)
            self._done.set()

    def wait(self, timeout: float) -> bool:
        """Wait at most ``timeout`` seconds for the worker to end; True if it has."""
        return self._done.wait(timeout)

    def stop(self, timeout: float) -> bool:
        """Ask the worker to stop the motors and end; wait at most ``timeout`` seconds.
        False if it is still inside a serial call (the port hangs) when time is up."""
        self._stop.set()
        if not self._thread.is_alive() and not self._done.is_set():
            return True              # never started: nothing to stop
        return self._done.wait(timeout)
