"""Reusable test helpers: DDS isolation, subprocess control, spinning, message filling.

Imported by tests as ``import helpers`` (pytest puts ``tests/`` on ``sys.path`` because it
holds the rootdir conftest.py) and by helper scripts run as ``python tests/<script>.py``
(Python puts the script's folder on ``sys.path``). Nothing here imports project packages
at module level, so unit tests can import it without ROS.
"""

from __future__ import annotations

import fcntl
import importlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

REPO_ROOT = Path(__file__).resolve().parents[1]
TESTS_DIR = REPO_ROOT / 'tests'
SCRIPTS_DIR = REPO_ROOT / 'scripts'

# Domain IDs handed to test sessions. 1..101 stays clear of the default domain 0 used by
# interactive runs, and within the range whose UDP ports are valid on Linux.
DOMAIN_ID_MIN = 1
DOMAIN_ID_MAX = 101
_LOCK_DIR = Path(os.environ.get('TMPDIR', '/tmp'))

# --------------------------------------------------------------------------------------
# DDS isolation
# --------------------------------------------------------------------------------------


def allocate_domain_id(preferred: Optional[int] = None) -> tuple[int, Any]:
    """Reserve a ROS_DOMAIN_ID for this process among concurrent test sessions.

    Several developers and CI share one machine, so a PID-derived id alone can collide.
    Each id is guarded by an advisory lock file; the lock lives as long as the returned
    file object (keep it referenced for the whole session; the OS drops it at exit, even
    after SIGKILL, so no stale reservations).

    Returns (domain_id, lock_file).
    """
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    start = preferred if preferred is not None else os.getpid()
    for offset in range(span):
        domain_id = DOMAIN_ID_MIN + (start - DOMAIN_ID_MIN + offset) % span
        lock_file = open(_LOCK_DIR / f'swarm-ros-domain-{domain_id}.lock', 'w')
        try:
            fcntl.flock(lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock_file.close()
            continue
        return domain_id, lock_file
    raise RuntimeError(f'all ROS domain ids {DOMAIN_ID_MIN}..{DOMAIN_ID_MAX} are in use')


def ros_subprocess_env(base: Mapping[str, str], *, udp_only: bool = True,
                       extra: Optional[Mapping[str, str]] = None) -> dict[str, str]:
    """Environment for a ROS subprocess started by a test.

    ``udp_only`` sets FASTDDS_BUILTIN_TRANSPORTS=UDPv4: a process killed with SIGKILL
    would otherwise leave its Fast DDS shared-memory segments in /dev/shm (docs/architecture.md section 9).
    ``tests/`` is put on PYTHONPATH so helper scripts can ``import helpers``.
    """
    env = dict(base)
    if udp_only:
        env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    env['PYTHONPATH'] = os.pathsep.join(
        p for p in (str(TESTS_DIR), env.get('PYTHONPATH', '')) if p)
    env.setdefault('PYTHONUNBUFFERED', '1')   # so wait_for_output sees lines promptly
    if extra:
        env.update(extra)
    return env


# --------------------------------------------------------------------------------------
# Subprocesses
# --------------------------------------------------------------------------------------


class RosProcess:
    """A subprocess in its own process group, with output captured to a log file.

    Start it through the ``ros_process`` fixture, which stops it at teardown. The output
    goes to a file rather than a pipe so a chatty process can never block on a full pipe.
    """

    def __init__(self, argv: Sequence[str], env: Mapping[str, str], log_path: Path,
                 cwd: Optional[Path] = None) -> None:
        self.argv = [str(a) for a in argv]
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        # start_new_session: the process leads its own group, so stop() also reaches any
        # children it spawns, and a Ctrl-C in the terminal does not hit it twice.
        self.proc = subprocess.Popen(self.argv, env=dict(env), cwd=cwd, stdout=self._log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True)
        self.pid = self.proc.pid

    def poll(self) -> Optional[int]:
        return self.proc.poll()

    @property
    def returncode(self) -> Optional[int]:
        return self.proc.returncode

    def output(self) -> str:
        """Everything the process printed so far (stdout and stderr)."""
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def wait_for_output(self, pattern: str, timeout: float = 15.0) -> re.Match[str]:
        """Wait until the output matches regex ``pattern``; fail if it exits or times out."""
        regex = re.compile(pattern, re.MULTILINE)
        deadline = time.monotonic() + timeout
        while True:
            match = regex.search(self.output())
            if match:
                return match
            if self.poll() is not None:
                raise AssertionError(f'process {self.argv} exited with {self.returncode} '
                                     f'before printing {pattern!r}:\n{self.output()}')
            if time.monotonic() > deadline:
                raise AssertionError(f'process {self.argv} did not print {pattern!r} within '
                                     f'{timeout} s:\n{self.output()}')
            time.sleep(0.05)

    def send_signal(self, sig: int) -> None:
        """Signal the whole process group (no-op if it is gone)."""
        try:
            os.killpg(self.pid, sig)
        except ProcessLookupError:
            pass

    def kill(self) -> None:
        """SIGKILL the process group now (to test crash handling)."""
        self.send_signal(signal.SIGKILL)
        self.proc.wait()

    def stop(self, grace: float = 5.0) -> Optional[int]:
        """SIGINT (clean ROS shutdown), then SIGTERM, then SIGKILL; returns the exit code."""
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            self.send_signal(sig)
            try:
                self.proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        # Children left in the group after the leader exited still get killed.
        self.send_signal(signal.SIGKILL)
        self._log.close()
        return self.proc.returncode


def python_argv(script: str | Path, *args: str) -> list[str]:
    """argv running a Python script (e.g. ``tests/publisher.py``) with this interpreter."""
    return [sys.executable, str(script), *args]


# --------------------------------------------------------------------------------------
# Spinning
# --------------------------------------------------------------------------------------


def spin_until(executor: Any, predicate: Callable[[], bool], timeout: float = 10.0,
               step: float = 0.05) -> bool:
    """Spin ``executor`` until ``predicate()`` is true or ``timeout`` s pass.

    Returns the final value of the predicate, so tests can ``assert spin_until(...)`` and
    never depend on how fast the machine is (only on an upper bound).
    """
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        executor.spin_once(timeout_sec=step)
    return True


# --------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------


def import_message(type_name: str) -> type:
    """Message class for 'pkg/msg/Name' (or 'pkg/Name')."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    pkg, kind, name = parts
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def message_types(package: str) -> list[type]:
    """All message classes of an interface package, e.g. 'swarm_msgs'."""
    module = importlib.import_module(f'{package}.msg')
    return [getattr(module, n) for n in sorted(dir(module))
            if isinstance(getattr(module, n), type)
            and hasattr(getattr(module, n), 'get_fields_and_field_types')]


def _basic_value(typename: str, k: int) -> Any:
    """A non-default value of a primitive type, exact in its type (floats are k/4)."""
    if typename == 'boolean':
        return True
    if typename in ('float', 'double', 'long double'):
        return -1.25 + 0.75 * k
    if typename == 'octet':
        return bytes([(k % 250) + 1])
    if typename == 'char':
        return chr(ord('a') + k % 26)
    match = re.fullmatch(r'(u?)int(\d+)', typename)
    if match:
        bits = int(match.group(2))
        if bits >= 32:
            value = 1000 + k if bits == 32 else 2 ** 40 + k
        else:
            value = (k % 100) + 1
        return value if match.group(1) or k % 2 else -value
    raise ValueError(f'unsupported primitive type {typename!r}')


def fill_message(msg_cls: type, seed: int = 1) -> Any:
    """An instance of ``msg_cls`` with every field set to a deterministic non-default value.

    Sequences get 3 elements, nested messages are filled recursively, and the same
    (class, seed) always gives an equal message, so a receiver can rebuild what a
    publisher in another process sent.
    """
    from rosidl_parser import definition as d  # ROS import kept local: see module doc

    def value_of(slot: Any, k: int) -> Any:
        if isinstance(slot, d.BasicType):
            return _basic_value(slot.typename, k)
        if isinstance(slot, (d.AbstractString, d.AbstractWString)):
            text = f'v{k}_{seed}'
            limit = getattr(slot, 'maximum_size', None)
            return text[:limit] if isinstance(limit, int) else text
        if isinstance(slot, d.NamespacedType):
            return fill_message(import_message('/'.join([*slot.namespaces, slot.name])),
                                seed + k)
        if isinstance(slot, d.AbstractNestedType):
            if isinstance(slot, d.Array):
                size = slot.size
            elif isinstance(slot, d.BoundedSequence):
                size = min(3, slot.maximum_size)
            else:
                size = 3
            return [value_of(slot.value_type, k + j) for j in range(size)]
        raise ValueError(f'unsupported field type {slot!r}')

    msg = msg_cls()
    for index, (field, slot) in enumerate(zip(msg_cls.get_fields_and_field_types(),
                                              msg_cls.SLOT_TYPES)):
        setattr(msg, field, value_of(slot, seed * 10 + index))
    return msg


def lines_matching(text: str, needle: str) -> Iterable[str]:
    """Lines of ``text`` containing ``needle`` (for readable assertions on tool output)."""
    return [line for line in text.splitlines() if needle in line]


# --------------------------------------------------------------------------------------
# Unwritable folders
# --------------------------------------------------------------------------------------

class ReadOnlyDir:
    """``with ReadOnlyDir(path) as d``: an existing folder nobody can write into.

    For a normal user ``chmod 500`` is enough; root ignores permissions, so as root the
    folder becomes a read-only tmpfs mount (unmounted on exit). Skips the test when
    neither works (root without mount rights)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._mounted = False

    def __enter__(self) -> Path:
        import pytest
        self.path.mkdir(parents=True, exist_ok=True)
        if os.geteuid() != 0:
            os.chmod(self.path, 0o500)
        else:
            res = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'ro,size=64k', 'tmpfs',
                                  str(self.path)], capture_output=True, text=True)
            if res.returncode != 0:
                pytest.skip(f'root cannot mount a read-only tmpfs here: {res.stderr.strip()}')
            self._mounted = True
        if os.access(self.path, os.W_OK) and not self._mounted:
            pytest.skip('cannot make a folder unwritable here')
        return self.path

    def __exit__(self, *exc: object) -> None:
        if self._mounted:
            subprocess.run(['umount', str(self.path)], check=False)
        else:
            os.chmod(self.path, 0o700)


def drive_learners(learners: Sequence[Any], max_steps: int, period: float, seed: int = 0,
                   frozen: tuple[int, int, int] | None = None) -> dict[int, int]:
    """Step ROS-free RobotLearners together on random readings, every message delivered
    to all the others at once, until all have finished or ``max_steps``. ``frozen=(k,
    from_step, to_step)`` skips robot k in those steps (a SIGSTOP). Returns {robot index:
    the step at which it was first seen finished}."""
    import numpy as np
    rng = np.random.default_rng(seed)
    done: dict[int, int] = {}
    for step in range(max_steps):
        for lr in learners:
            if lr.finished:
                done.setdefault(lr.index, step)
                continue
            if frozen and lr.index == frozen[0] and frozen[1] <= step < frozen[2]:
                continue
            prox = rng.uniform(0, 0.3, 9)
            lr.on_reading(step, step * period, prox, prox)
            for msg in lr.outbox:
                for other in learners:
                    if other is not lr:
                        other.on_message(msg)
            lr.outbox.clear()
        if len(done) == len(learners):
            break
    return done
