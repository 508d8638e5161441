"""Ctrl-C and SIGTERM on the command line: one exception for both, and blocks that must not be cut.

SIGTERM (what `timeout`, schedulers and `kill` send) is handled as Ctrl-C
is: `Terminated` is a `KeyboardInterrupt`. Work that would lose what is
already computed if it stopped half-way (building a run before its first
period, writing a run folder, starting a Dask cluster) runs inside
`held()`: a signal that arrives meanwhile waits until the block ends and is
raised there, and a second one raises at once (docs/reliability.md,
"Signals"). Standard library only: the command's entry point installs it
before anything heavy is imported.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM: handled as Ctrl-C is, results kept."""


def interruption(signum: int) -> KeyboardInterrupt:
    """The exception a signal stands for: `Terminated` for SIGTERM, `KeyboardInterrupt` for Ctrl-C."""
    return Terminated("terminated by SIGTERM") if signum == signal.SIGTERM else KeyboardInterrupt()


def _raise(signum: int, frame: FrameType | None) -> None:
    raise interruption(signum)


def install() -> None:
    """SIGTERM raises `Terminated` (Ctrl-C raises KeyboardInterrupt, as Python's default does)."""
    signal.signal(signal.SIGTERM, _raise)


class held:
    """A block Ctrl-C and SIGTERM do not cut: the first one to arrive is raised when it ends (unless
    the block raised), or at the block's own `check()`, a second one at once. Outside the main
    thread it holds nothing.

    Long work that may stop part-way (drawing) runs inside it and calls `check()` where stopping is
    safe: Python raises a plain Ctrl-C wherever the interpreter is, and one raised inside a weakref
    callback or a `__del__` (which drawing with matplotlib runs often) is printed and dropped."""

    def __init__(self) -> None:
        self.caught: int | None = None
        self.previous: dict[int, object] = {}

    def _catch(self, signum: int, frame: FrameType | None) -> None:
        if self.caught is not None:
            raise interruption(signum)
        self.caught = signum

    def __enter__(self) -> held:
        if threading.current_thread() is threading.main_thread():
            self.previous = {s: signal.signal(s, self._catch) for s in SIGNALS}
        return self

    def check(self) -> None:
        """Raise, here, the signal that arrived so far in the block (nothing if none did)."""
        if self.caught is not None:
            signum, self.caught = self.caught, None
            raise interruption(signum)

    def __exit__(self, kind: type | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)
        if self.caught is not None and kind is None:
            raise interruption(self.caught)
