"""The signals a terminal sends (hang-up, interrupt, terminate) end a command
cleanly: within `stop_on_signals()` each raises `Stopped`, so every `finally`
runs (temporary outputs removed, child processes ended) and the command
exits with 128 + the signal's number and one line, no traceback. A pool
worker cannot unwind that way (the pool would report the exception and hand
it the next task): `exit_at_once(cleanup)` makes it run `cleanup` and exit."""
from __future__ import annotations

import contextlib
import os
import signal
import threading

#: what a terminal sends: its hang-up (closed window, ssh drop), Ctrl-C, kill
SIGNALS = tuple(getattr(signal, n) for n in ("SIGHUP", "SIGINT", "SIGTERM") if hasattr(signal, n))

_AT_ONCE = False     # this process is a pool worker: exit_at_once's handlers stay in place


class Stopped(SystemExit):
    """Raised in the main thread by a signal of SIGNALS; `code` is 128 + its
    number (the shell's convention), `signum` the signal, `name` its name.

    Parameters
    ----------
    signum : int
        The signal received.

    Examples
    --------
    >>> Stopped(2).code, Stopped(2).name
    (130, 'SIGINT')
    """

    def __init__(self, signum: int):
        super().__init__(128 + signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


@contextlib.contextmanager
def stop_on_signals():
    """Within (main thread): SIGHUP, SIGINT and SIGTERM raise Stopped; the
    former handlers come back on leaving. Elsewhere (another thread, a pool
    worker with exit_at_once) it changes nothing.

    Raises
    ------
    Stopped
        From the code within, when a signal arrives.

    Examples
    --------
    >>> with stop_on_signals():          # doctest: +SKIP
    ...     long_work()                  # Ctrl-C: Stopped(130), its finally blocks run
    """
    if _AT_ONCE or threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_signal(signum, _frame):
        raise Stopped(signum)

    old = {s: signal.signal(s, on_signal) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def signals_deferred():
    """Within (main thread): a signal of SIGNALS is held back, then, on
    leaving, handled as it would have been (Stopped within stop_on_signals):
    for a step that must not be cut in two (the renames of a set of outputs).

    Raises
    ------
    Stopped
        On leaving, if a signal came within stop_on_signals.

    Examples
    --------
    >>> with signals_deferred():         # doctest: +SKIP
    ...     rename_all()                 # a Ctrl-C here is handled after the last rename
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    old = {s: signal.signal(s, lambda signum, _frame: got.append(signum)) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if got:
            h = old[got[0]]
            if callable(h):
                h(got[0], None)
            elif h == signal.SIG_DFL:
                signal.raise_signal(got[0])


def exit_at_once(cleanup) -> None:
    """In a pool worker (its initializer): each signal of SIGNALS runs
    `cleanup()` and ends the process (exit code 128 + the signal's number)
    instead of raising, so the worker never starts another task.

    Parameters
    ----------
    cleanup : callable
        Called with no argument before the exit (ends the worker's own children).

    Examples
    --------
    >>> ProcessPoolExecutor(2, initializer=own_worker)   # doctest: +SKIP
    """
    global _AT_ONCE  # noqa: PLW0603  (one flag per process, read by the signal handlers: no object to hold it)
    _AT_ONCE = True

    def on_signal(signum, _frame):
        for s in SIGNALS:                        # a second signal must not cut the cleanup short
            signal.signal(s, signal.SIG_IGN)
        try:
            cleanup()
        finally:
            os._exit(128 + signum)

    for s in SIGNALS:
        signal.signal(s, on_signal)
