"""SIGINT and SIGTERM always end a cdadt process, with status 130 or 143, after its cleanup.

Python raises KeyboardInterrupt wherever the main thread is when SIGINT is handled. When that
is a garbage-collector callback (JAX registers one that runs at every collection) or a
``__del__``, the exception is printed as "ignored" and the run carries on to the end. SIGTERM's
default action ends the process without unwinding: no ``finally``, no ``atexit``, worker
processes and temporary files left behind.

:func:`stop_on_signals` closes both holes:

- SIGTERM raises :class:`Terminated` in the main thread, as SIGINT raises KeyboardInterrupt, so
  cleanup code runs;
- a signal handled inside a garbage-collector callback or a ``__del__`` raises at the first line
  the interrupted stack runs outside them (a line trace, active only until then);
- a stop exception swallowed as unraisable (``sys.unraisablehook``) is raised again;
- the signal's arrival is seen at once by a watcher thread (``signal.set_wakeup_fd``), even while
  the main thread is in native code; if the process still lives ``grace`` seconds later (native
  code that does not return, a hanging cleanup, an exception swallowed by a bare ``except``), the
  watcher ends it with ``os._exit(128 + signum)``, which runs no native destructors, after
  :attr:`StopState.last_words` (a command's one ``--json`` document, which must still be printed).
"""

from __future__ import annotations

import _thread
import contextlib
import gc
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from types import CodeType, FrameType
from typing import Any

__all__ = ["STOP_SIGNALS", "StopState", "Terminated", "exit_status", "stop_on_signals"]

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop a cdadt process."""


class Terminated(BaseException):
    """Raised in the main thread when the process receives SIGTERM (or its parent goes away).

    A BaseException, like KeyboardInterrupt, so that ``except Exception`` in a model or a check
    does not swallow it.
    """

    def __init__(self, signum: int = signal.SIGTERM) -> None:
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum


def exit_status(signum: int) -> int:
    """Return the shell's exit status for a process ended by ``signum`` (130 for SIGINT)."""
    return 128 + int(signum)


class StopState:
    """What :func:`stop_on_signals` yields: which stop signal arrived first, if any.

    Attributes
    ----------
    received : int or None
        The first stop signal's number.
    last_words : callable or None
        Called with that number from the watcher's thread just before the process is ended
        ``grace`` seconds after the signal; it must be quick and safe to run beside the main thread.
    """

    def __init__(self, grace: float, label: str) -> None:
        self.grace = grace
        self.label = label
        self.received: int | None = None
        self.last_words: Callable[[int], None] | None = None
        self._lock = threading.Lock()
        self._hook_code: CodeType | None = None

    def arm(self, signum: int) -> None:
        """Note that ``signum`` arrived and start the ``grace`` countdown to ``os._exit`` (once)."""
        with self._lock:
            if self.received is not None:
                return
            self.received = int(signum)
        timer = threading.Timer(self.grace, self._force_exit)
        timer.daemon = True
        timer.start()

    def request_stop(self, signum: int = signal.SIGTERM) -> None:
        """Stop the process as if it had received ``signum``; callable from any thread.

        The signal itself is sent to the main thread, so that a blocking call there (a sleep, a
        wait on a pipe) returns to run the handler, as it would for a signal from outside.
        """
        self.arm(signum)
        main = threading.main_thread().ident
        if hasattr(signal, "pthread_kill") and main is not None:
            signal.pthread_kill(main, signum)
        else:  # no POSIX threads' signals: the handler runs once the main thread is back in Python
            _thread.interrupt_main(signum)

    def _force_exit(self) -> None:
        assert self.received is not None
        name = signal.Signals(self.received).name
        os.write(2, f"{self.label}: {name}: still running {self.grace:g} s later, stopped\n".encode())
        if self.last_words is not None:
            try:
                self.last_words(self.received)
            except BaseException as exc:  # the process ends either way; say why its last words are missing
                os.write(2, f"{self.label}: {type(exc).__name__}: {exc}\n".encode())
        os._exit(exit_status(self.received))

    def _deliver_later(self, signum: int) -> None:
        # From another thread, so that the handler runs again after the current frames returned.
        again = threading.Timer(0.005, _thread.interrupt_main, args=(signum,))
        again.daemon = True
        again.start()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.arm(signum)  # already armed by the watcher unless interrupt_main delivered it
        if _cannot_propagate(frame, self._hook_code):
            self._raise_when_safe(signum, frame)
            return
        raise _stop_exception(signum)

    def _raise_when_safe(self, signum: int, frame: FrameType | None) -> None:
        # Trace the interrupted stack: the first line run outside the unsafe frames raises. This is
        # deterministic, where a timed re-delivery can land in the same callback again and again.
        def trace(current: FrameType, event: str, arg: Any) -> Any:
            if _cannot_propagate(current, self._hook_code):
                return trace
            sys.settrace(None)
            raise _stop_exception(signum)

        while frame is not None:
            frame.f_trace = trace
            frame = frame.f_back
        sys.settrace(trace)

    def _unraisable(self, previous: Any) -> Any:
        def hook(unraisable: Any) -> None:
            if isinstance(unraisable.exc_value, KeyboardInterrupt | Terminated) and self.received is not None:
                # Swallowed somewhere _cannot_propagate does not know (a weakref callback): again.
                self._deliver_later(self.received)
                return
            previous(unraisable)

        self._hook_code = hook.__code__
        return hook


def _stop_exception(signum: int) -> BaseException:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _cannot_propagate(frame: FrameType | None, hook_code: CodeType | None) -> bool:
    """Whether an exception raised in ``frame`` would be reported as unraisable and dropped.

    That is inside a garbage-collector callback (JAX's runs at every collection), a ``__del__``
    method, or the unraisable hook itself.
    """
    unsafe = {getattr(callback, "__code__", None) for callback in gc.callbacks} | {hook_code}
    while frame is not None:
        if frame.f_code in unsafe or frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _watch(read_fd: int, state: StopState) -> None:
    """Arm ``state`` as soon as the C-level handler writes a stop signal's number to the wakeup fd."""
    try:
        while data := os.read(read_fd, 64):
            for signum in data:
                if signum in STOP_SIGNALS:
                    state.arm(signum)
    finally:
        os.close(read_fd)


@contextlib.contextmanager
def stop_on_signals(grace: float = 5.0, label: str = "cdadt") -> Iterator[StopState]:
    """Make SIGINT and SIGTERM stop this process reliably while the block runs (main thread only).

    Parameters
    ----------
    grace : float
        Seconds the process may take, after a stop signal, to unwind and exit on its own.
    label : str
        Names the process in the one line printed if it has to be ended.

    Yields
    ------
    StopState
        ``received`` is the first stop signal's number, or None.

    Notes
    -----
    A signal the process inherited as ignored (``nohup``, a shell's background job) stays ignored.
    Outside the main thread this does nothing but yield the state.
    """
    state = StopState(grace, label)
    if threading.current_thread() is not threading.main_thread():
        yield state
        return
    previous = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    previous_wakeup = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    previous_hook = sys.unraisablehook
    watcher = threading.Thread(target=_watch, args=(read_fd, state), name="cdadt-stop-signals", daemon=True)
    watcher.start()
    try:
        for signum, handler in previous.items():
            if handler is not signal.SIG_IGN:
                signal.signal(signum, state._handle)
        sys.unraisablehook = state._unraisable(previous_hook)
        yield state
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
        sys.unraisablehook = previous_hook
        signal.set_wakeup_fd(previous_wakeup)
        os.close(write_fd)  # the watcher reads EOF and ends
