"""Progress of long work: a tqdm bar on a terminal, a plain line every so often anywhere else.

When stderr is not a terminal (a log file, `nohup`, CI, a scheduler) a bar
would be noise or nothing; there a line such as
`sweep_line: 400/800 periods (50%), 12 s` goes to stderr every
`LOG_SECONDS` seconds and once at the end.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType

from tqdm import tqdm

LOG_SECONDS = 30.0


class Progress:
    """`update(done, total=None, note="")` as work advances; a context manager."""

    def __init__(self, desc: str, unit: str, total: int | None = None, quiet: bool = False,
                 every: float | None = None) -> None:
        self.desc, self.unit, self.total = desc, unit, total
        self.every = LOG_SECONDS if every is None else every
        self.terminal = sys.stderr.isatty()
        self.quiet = quiet
        self.started = self.last = time.monotonic()
        self.done = 0
        self.note = ""
        self.bar = (tqdm(total=total, unit=unit, desc=desc, delay=2.0, leave=False)
                    if self.terminal and not quiet else None)

    def update(self, done: int, total: int | None = None, note: str = "") -> None:
        """Record that `done` of `total` units are finished."""
        self.done, self.note = done, note
        if total is not None:
            self.total = total
        if self.bar is not None:
            self.bar.total = self.total
            if note:
                self.bar.set_postfix_str(note)
            self.bar.update(done - self.bar.n)
        elif not self.quiet and time.monotonic() - self.last >= self.every:
            self.last = time.monotonic()
            self._line()

    def _line(self) -> None:
        share = f" ({100 * self.done / self.total:.0f}%)" if self.total else ""
        of = f"/{self.total}" if self.total else ""
        note = f", {self.note}" if self.note else ""
        print(f"{self.desc}: {self.done}{of} {self.unit}s{share}{note}, "
              f"{time.monotonic() - self.started:.0f} s", file=sys.stderr, flush=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self.bar is not None:
            self.bar.close()
        elif not self.quiet and time.monotonic() - self.started >= self.every:
            self._line()
