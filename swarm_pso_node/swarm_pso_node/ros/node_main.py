"""The common ``main()`` of every node: exit codes, signals and a bounded teardown.

Exit 0 on SIGINT/SIGTERM or a normal end, 2 with one line on stderr (``<prog>: error:
...``) for bad arguments or parameters, never a traceback; a node may end itself with
``NodeExit(code, message)`` (one line on stderr, that exit code; the learner uses 3 for
"lost the bridge" and 4 for "cannot write its output"). Fast DDS 2.14 (the PyPI Jazzy wheels) can busy-spin
forever inside ``DomainParticipant::set_listener`` while ``rmw_destroy_node`` tears a
participant down (seen here when many learners finish together; eProsima/Fast-DDS#6513).
rclpy holds the GIL in that call, so a Python timer cannot help: faulthandler's watchdog
is a C thread that fires anyway, prints where the process is stuck and exits with code 1.
It is armed only after the node's ``cleanup`` has put its results on disk, and the
launcher judges a learner by its final record, not by a teardown exit code.
"""
from __future__ import annotations

import faulthandler
import signal
import sys
from typing import Callable, TypeVar

import rclpy
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import waitloop

TEARDOWN_S = 5.0
PARAMETER_ERRORS = (InvalidParameterValueException, InvalidParameterTypeException,
                    ParameterException)

N = TypeVar('N', bound=Node)


class NodeExit(Exception):
    """End the node with ``code`` and one line ``<prog>: <message>`` on stderr."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


def run_node(prog: str, make: Callable[[], N], run: Callable[[N], int | None], *,
             cleanup: Callable[[N], None] | None = None,
             config_errors: tuple[type[BaseException], ...] = (),
             args: list[str] | None = None, own_signals: bool = False) -> int:
    """Create the node with ``make``, call ``run(node)``, always clean up and destroy it.

    ``own_signals`` (nodes whose ``run`` is a ``WaitLoop`` with bounded waits): SIGINT and
    SIGTERM only ask the wait loop to stop (``waitloop.request_stop``), and this thread
    then tears down alone. With rclpy's handlers, rclpy's signal thread shuts the
    context down while this one destroys the node: the learner died of SIGSEGV in
    ``destroy_publisher`` or ``_logging_fini`` in 1-3 of 100 signals under a CPU hog."""
    try:
        rclpy.init(args=args, signal_handler_options=(
            SignalHandlerOptions.NO if own_signals else SignalHandlerOptions.ALL))
    except Exception as exc:  # noqa: BLE001 - rcl reports bad --ros-args / params files this way
        print(f'{prog}: error: invalid arguments or parameters file: {exc}'.splitlines()[0],
              file=sys.stderr)
        return 2
    if own_signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda _sig, _frame: waitloop.request_stop())
    node: N | None = None
    code = 0
    try:
        node = make()
        code = run(node) or 0
    except config_errors + PARAMETER_ERRORS as exc:
        print(f'{prog}: error: invalid configuration: {exc}'.replace('\n', ' '), file=sys.stderr)
        code = 2
    except NodeExit as exc:
        print(f'{prog}: {exc}'.replace('\n', ' '), file=sys.stderr, flush=True)
        code = exc.code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT shut the context down while the node was publishing or waiting (rcl then
        # raises RCLError "context is invalid"): a normal stop, not a failure.
        code = 0
    finally:
        if node is not None and cleanup is not None:
            cleanup(node)
        faulthandler.dump_traceback_later(TEARDOWN_S, exit=True)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
