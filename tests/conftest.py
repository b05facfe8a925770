"""Shared pytest fixtures for unit, node and system tests.

Run the tests with ``bash scripts/test.sh`` (sets up the env); plain ``python -m pytest``
works too after ``source scripts/env.sh``.

Isolation (docs/architecture.md section 9), applied for the whole session at start-up:
  * ``ROS_DOMAIN_ID``: a domain of our own in 1..101, reserved with a lock file so
    concurrent sessions (other developers, CI, pytest-xdist workers) never share one.
    It prefers the id inherited from scripts/test.sh; ``SWARM_TEST_DOMAIN_ID=<n>`` forces
    an id (no reservation).
  * ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: discovery never leaves this machine.
Both are written to ``os.environ``, so in-process rclpy contexts and every subprocess
inherit them.

Fixtures:
  * ``ros_env`` (session): dict, the full environment for ROS subprocesses (the above
    included); read the domain with ``int(ros_env['ROS_DOMAIN_ID'])``.
  * ``rclpy_context`` (function): a private, initialised ``rclpy.Context``, shut down
    after the test. Pass it everywhere: ``Node('n', context=rclpy_context)``,
    ``SingleThreadedExecutor(context=rclpy_context)``. No global ``rclpy.init`` needed.
  * ``ros_process`` (function): factory ``ros_process(argv, *, udp_only=True, env=None,
    name=None, cwd=None) -> helpers.RosProcess``; starts a process in its own group with
    ``ros_env`` (+ FASTDDS_BUILTIN_TRANSPORTS=UDPv4 unless ``udp_only=False``, so a
    SIGKILL leaves nothing in /dev/shm) and stops it by PID at teardown (SIGINT, SIGTERM,
    SIGKILL). Output is in ``proc.output()``; ``proc.wait_for_output(regex)`` waits for a
    line.

Markers: ``@pytest.mark.slow`` tests are skipped unless ``--run-slow`` is given
(``scripts/test.sh --full``) or selected with ``-m slow``.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Optional, Sequence

import pytest

import helpers

_domain_lock: Any = None   # keeps the domain-id reservation alive for the session
# Every process started by ``ros_process`` that has not been stopped yet: the safety net
# for teardowns that never run (SIGTERM to pytest, an interrupted session).
_live_processes: list[helpers.RosProcess] = []


def _stop_live_processes() -> None:
    while _live_processes:
        _live_processes.pop().stop(grace=1.0)


def _on_sigterm(signum: int, frame: Any) -> None:
    # Python would die at once on SIGTERM and leak our subprocesses: stop them, then
    # end the session like Ctrl-C.
    _stop_live_processes()
    raise KeyboardInterrupt


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption('--run-slow', action='store_true', default=False,
                     help='also run tests marked slow (scripts/test.sh --full)')


def pytest_configure(config: pytest.Config) -> None:
    global _domain_lock
    # Done here rather than in a fixture so that it holds before any test module (or
    # anything it imports) creates a DDS participant.
    forced = os.environ.get('SWARM_TEST_DOMAIN_ID')
    if forced:
        if not forced.isdigit() or not 0 <= int(forced) <= 232:
            raise pytest.UsageError(f'SWARM_TEST_DOMAIN_ID={forced!r}: expected 0..232')
        domain_id = int(forced)
    else:
        inherited = os.environ.get('ROS_DOMAIN_ID', '')
        preferred = int(inherited) if inherited.isdigit() else None
        domain_id, _domain_lock = helpers.allocate_domain_id(preferred)
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    signal.signal(signal.SIGTERM, _on_sigterm)


def pytest_unconfigure(config: pytest.Config) -> None:
    _stop_live_processes()


def pytest_report_header(config: pytest.Config) -> str:
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption('--run-slow') or 'slow' in (config.getoption('markexpr') or ''):
        return
    skip_slow = pytest.mark.skip(reason='slow test: run with scripts/test.sh --full')
    for item in items:
        if 'slow' in item.keywords:
            item.add_marker(skip_slow)


@pytest.fixture(scope='session')
def ros_env() -> dict[str, str]:
    """Environment (a fresh dict) for ROS subprocesses of this session."""
    return dict(os.environ)


@pytest.fixture
def rclpy_context() -> Iterator[Any]:
    """A private rclpy context, initialised for one test and shut down after it."""
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    context = Context()
    # No rclpy signal handlers: Ctrl-C must stop pytest, not just shut this context down.
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def ros_process(ros_env: dict[str, str],
                tmp_path: Path) -> Iterator[Callable[..., helpers.RosProcess]]:
    """Factory starting ROS subprocesses that are stopped (by PID) at teardown."""
    started: list[helpers.RosProcess] = []

    def start(argv: Sequence[str], *, udp_only: bool = True,
              env: Optional[Mapping[str, str]] = None, name: Optional[str] = None,
              cwd: Optional[Path] = None) -> helpers.RosProcess:
        label = name or f'proc{len(started)}'
        proc = helpers.RosProcess(
            argv, helpers.ros_subprocess_env(ros_env, udp_only=udp_only, extra=env),
            tmp_path / f'{label}.log', cwd=cwd)
        started.append(proc)
        _live_processes.append(proc)
        return proc

    yield start
    for proc in reversed(started):
        proc.stop()
        if proc in _live_processes:
            _live_processes.remove(proc)
