"""Progress of a counted job: a tqdm bar on a terminal, plain lines in a log or a notebook."""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


def interactive() -> bool:
    """Whether stdout and stderr are both terminals (a bar can redraw itself there)."""
    return all(getattr(stream, "isatty", lambda: False)() for stream in (sys.stdout, sys.stderr))


class Progress:
    """Count ``total`` units of work and show how far it got.

    On a terminal this is a tqdm bar (on stderr); elsewhere (output redirected to a file, a
    notebook, a CI log) it prints a plain line to ``stream`` each time another ``1 / lines`` of
    the work is done, with the time spent and an estimate of the time left.

    Parameters
    ----------
    total
        Units of work in all.
    desc
        What is counted, e.g. ``"[evaluate] scenarios"``.
    unit
        Name of one unit in the bar (``"scenario"``, ``"timestep"``).
    bar
        ``True``: a tqdm bar, ``False``: plain lines, ``None``: a bar only on a terminal.
    lines
        Plain lines per job (at most; one more at the end if the last was not at 100 %).
    stream
        Where plain lines go (default: stdout, so that ``> log.txt`` keeps them).
    """

    def __init__(self, total: int, desc: str, unit: str = "it", bar: bool | None = None,
                 lines: int = 10, stream: TextIO | None = None) -> None:
        self.total = max(int(total), 0)
        self.desc = desc
        self.count = 0
        self.note = ""
        self.start = time.perf_counter()
        self.stream = stream
        self._lines = max(int(lines), 1)
        self._next_line = 1
        self._printed_at = -1
        self._bar: Any = None
        if interactive() if bar is None else bar:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=desc, unit=unit, dynamic_ncols=True)

    def update(self, n: int = 1, note: str | None = None) -> None:
        """Count ``n`` more units; ``note`` (e.g. the latest score) is shown beside them."""
        self.count = min(self.count + int(n), self.total) if self.total else self.count + int(n)
        if note is not None:
            self.note = note
        if self._bar is not None:
            if note is not None:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.update(n)
            return
        while self.total and self.count * self._lines >= self._next_line * self.total:
            self._next_line += 1
            self._print()

    def _print(self) -> None:
        if self._printed_at == self.count:
            return
        self._printed_at = self.count
        elapsed = time.perf_counter() - self.start
        share = self.count / self.total if self.total else 1.0
        left = f", about {elapsed * (1 - share) / share:.0f} s left" if 0 < share < 1 else ""
        note = f"; {self.note}" if self.note else ""
        print(f"{self.desc} {self.count}/{self.total} ({100 * share:.0f} %), {elapsed:.0f} s"
              f"{left}{note}", file=self.stream or sys.stdout, flush=True)

    def close(self) -> None:
        """End the bar, or print the last line if the job stopped between two lines."""
        if self._bar is not None:
            self._bar.close()
        elif self.count != self._printed_at:
            self._print()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
