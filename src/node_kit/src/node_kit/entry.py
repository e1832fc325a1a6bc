"""Entry points that end quietly on Ctrl-C from their first moment.

A node or tool spends most of a second importing rospy, numpy and the
model before its own ``main`` can install a handler; a Ctrl-C (or SIGTERM)
then would print a KeyboardInterrupt traceback from deep inside an import.
:func:`run` imports the entry point's module with SIGINT and SIGTERM ending
the process at once, with status 128 + signal and no traceback (nothing has
been started yet that would need a clean stop), then calls its ``main``
with Python's handlers back (the node's and tool's own Ctrl-C handling
applies from there on); a KeyboardInterrupt ``main`` does not catch itself
ends the process with 130, quietly.

Light on purpose: it imports nothing but the standard library, so that the
window before its handler is Python's own start-up. A package's console
scripts (``entry_points.py`` beside its modules) and node scripts call
:func:`run` with their module's name; a node script catches a Ctrl-C that
lands while it imports this module itself (its first lines, in a ``try``).
"""
from __future__ import annotations

import importlib
import os
import signal
import sys
from typing import NoReturn

EXIT_INTERRUPTED = 130  # 128 + SIGINT


def _end_now(signum: int, frame: object) -> None:
    os._exit(128 + signum)


def run(module: str, function: str = "main") -> NoReturn:
    """Exit with the status of `module`.`function`(), imported quietly.

    Args:
        module: the entry point's module (``as_sim.engine_sim_node``).
        function: its main, called without arguments; returns the exit status.
    """
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, _end_now)
    main = getattr(importlib.import_module(module), function)
    # Python's own handlers (the script may have set SIG_DFL before it got here)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        status = main()
    except KeyboardInterrupt:
        status = EXIT_INTERRUPTED
    except Exception as error:
        if not _interrupted(error):
            raise
        # a Ctrl-C that a library turned into its own error (rospy.init_node
        # raises ROSInitException from the KeyboardInterrupt): a Ctrl-C all the same
        status = EXIT_INTERRUPTED
    # ending now: a second Ctrl-C must not print a traceback from the way out
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(status)


def _interrupted(error: BaseException) -> bool:
    """Whether `error` came from a KeyboardInterrupt (its cause or context)."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False
