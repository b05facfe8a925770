"""Line-oriented serial transport with deadlines and resynchronisation (ROS-free).

Robots answer one line per command, terminated by CR, LF or CRLF. A Bluetooth or USB
serial link may deliver a line in several pieces, late, twice, or not at all, so:

* bytes are accumulated in a buffer and split at CR/LF (empty lines are skipped);
* every read has an absolute deadline (``time.monotonic()``); missing it raises
  :class:`AnswerTimeout`, never blocks the control loop longer;
* before a command the input is flushed (after a timeout, the input is first drained
  until quiet, so a late answer is not taken for the next one), and while waiting for an answer every line
  that does not start with the expected answer letter (a stale answer to an earlier
  command, boot banner, noise) is discarded and counted: this resynchronises the
  stream after a dropped or late answer;
* any I/O failure (port vanished, EIO on a closed pty, write timeout) raises
  :class:`LinkError` so the caller can close and reconnect.

``port`` is a device path (``/dev/rfcomm0``, ``/dev/ttyUSB0``, a pty) or any pyserial
URL (``socket://host:port``, ``rfc2217://...``, ``loop://``).
"""
from __future__ import annotations

import time

import serial

from .errors import AnswerTimeout, LinkError, ProtocolError

try:      # pyserial's flush() calls tcdrain, whose error is not an OSError
    import termios
    _TTY_ERRORS: tuple[type[BaseException], ...] = (termios.error,)
except ImportError:          # not POSIX
    _TTY_ERRORS = ()

_TERMINATORS = b'\r\n'


class SerialLink:
    """A serial port spoken to one line at a time."""

    def __init__(self, port: str, baud: int = 115200, *, write_timeout: float = 0.5,
                 max_line: int = 512) -> None:
        if not isinstance(port, str) or not port.strip():
            raise ValueError('serial port must be a non-empty device path or pyserial URL')
        if int(baud) <= 0:
            raise ValueError(f'baud must be > 0, got {baud!r}')
        self.port = port
        self.baud = int(baud)
        self.write_timeout = float(write_timeout)
        self.max_line = int(max_line)
        self._serial: serial.SerialBase | None = None
        self._buffer = bytearray()
        self._late_answer_possible = False
        self.discarded_lines = 0
        self.bytes_written = 0
        self.bytes_read = 0

    # ----- life cycle ----------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._serial is not None and self._serial.is_open

    def open(self) -> None:
        """Open the port; LinkError if it is absent or busy, ValueError for a bad URL."""
        self.close()
        kwargs = dict(baudrate=self.baud, timeout=0, write_timeout=self.write_timeout)
        if '://' not in self.port:
            # A second driver on the same device would interleave commands: refuse it.
            kwargs['exclusive'] = True
        try:
            self._serial = serial.serial_for_url(self.port, **kwargs)
        except ValueError:
            raise
        except (serial.SerialException, OSError) as exc:
            self._serial = None
            raise LinkError(f'cannot open {self.port}: {exc}') from exc
        self._buffer.clear()
        self._late_answer_possible = False

    def close(self) -> None:
        port, self._serial = self._serial, None
        self._buffer.clear()
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError):
                pass  # already gone: nothing more to release

    def __enter__(self) -> 'SerialLink':
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _require(self) -> serial.SerialBase:
        if self._serial is None or not self._serial.is_open:
            raise LinkError(f'{self.port} is not open')
        return self._serial

    # ----- bytes ---------------------------------------------------------------------
    def write(self, data: bytes) -> None:
        port = self._require()
        try:
            written = port.write(data)
            port.flush()
        except (serial.SerialException, OSError, *_TTY_ERRORS) as exc:
            raise LinkError(f'write to {self.port} failed: {exc}') from exc
        if written is not None and written != len(data):
            raise LinkError(f'short write to {self.port}: {written} of {len(data)} bytes')
        self.bytes_written += len(data)

    def discard_input(self) -> None:
        """Drop whatever is buffered (stale answers) before a new command."""
        port = self._require()
        self._buffer.clear()
        try:
            waiting = port.in_waiting
            if waiting:
                self.bytes_read += len(port.read(waiting))
            port.reset_input_buffer()
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f'read from {self.port} failed: {exc}') from exc

    def _pop_line(self) -> bytes | None:
        while True:
            cut = -1
            for i, byte in enumerate(self._buffer):
                if byte in _TERMINATORS:
                    cut = i
                    break
            if cut < 0:
                if len(self._buffer) > self.max_line:
                    self._buffer.clear()
                    raise ProtocolError(f'answer longer than {self.max_line} bytes '
                                        'without a line end')
                return None
            line = bytes(self._buffer[:cut])
            del self._buffer[:cut + 1]
            if line:
                return line
            # an empty line is the LF of a CRLF pair: keep looking

    def read_line(self, deadline: float) -> bytes:
        """Next non-empty line (without terminator) before ``deadline`` (monotonic s)."""
        port = self._require()
        while True:
            line = self._pop_line()
            if line is not None:
                return line
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise AnswerTimeout(f'no complete answer from {self.port} before the deadline'
                                    + (f' (partial {bytes(self._buffer)!r})'
                                       if self._buffer else ''))
            try:
                port.timeout = min(remaining, 0.05)
                chunk = port.read(max(1, port.in_waiting))
            except (serial.SerialException, OSError) as exc:
                raise LinkError(f'read from {self.port} failed: {exc}') from exc
            if chunk:
                self.bytes_read += len(chunk)
                self._buffer += chunk

    def transact(self, command: bytes, answer_letter: str, timeout: float) -> bytes:
        """Send ``command`` and return the first answer line starting with the letter.

        Lines starting with anything else are discarded and counted (resync); a line
        starting with the right letter is returned as is, for the codec to validate.
        """
        if self._late_answer_possible:
            # The previous answer timed out and may still be on its way: let it arrive
            # and drop it, so it is not taken for the answer to this command.
            self.drain(quiet_s=timeout, max_s=2.0 * timeout)
            self._late_answer_possible = False
        self.discard_input()
        self.write(command)
        deadline = time.monotonic() + timeout
        code = ord(answer_letter)
        try:
            while True:
                line = self.read_line(deadline)
                if line[0] == code:
                    return line
                self.discarded_lines += 1
        except AnswerTimeout:
            self._late_answer_possible = True
            raise

    def drain(self, quiet_s: float, max_s: float) -> int:
        """Discard input until nothing arrived for ``quiet_s`` (at most ``max_s``)."""
        port = self._require()
        self._buffer.clear()
        dropped = 0
        start = last = time.monotonic()
        while True:
            now = time.monotonic()
            if now - last >= quiet_s or now - start >= max_s:
                return dropped
            try:
                port.timeout = min(0.02, quiet_s)
                chunk = port.read(max(1, port.in_waiting))
            except (serial.SerialException, OSError) as exc:
                raise LinkError(f'read from {self.port} failed: {exc}') from exc
            if chunk:
                dropped += len(chunk)
                self.bytes_read += len(chunk)
                last = time.monotonic()
