"""Progress on long runs: a tqdm bar (rate, ETA) on a terminal, quiet lines otherwise.

Shared by every long command (``simulate``, ``paper``, ``stability``, ``montecarlo``).
Not on a terminal (a pipe, a log file, CI), a run prints a line when each tenth of a stage
is done; ``--quiet`` prints nothing.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

DEFAULT_OUT = Path("stewart-pin-out")
"""Parent of the default output folders (under the current directory)."""


def add_set_option(parser) -> None:
    """``--set SECTION.KEY=VALUE`` (repeatable): a study-file setting given on the command
    line, validated exactly as in the file and recorded with the outputs."""
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="SECTION.KEY=VALUE",
                        help="override a study-file setting, e.g. --set "
                             "varying_stiffness.gp_times_fd=300 or --set case.eq13.Gp=0.5 "
                             "(repeatable; checked like the file)")


def integer_at_least(minimum: int):
    """An argparse ``type``: an integer of at least ``minimum``, else a usage error saying so."""
    def parse(text: str) -> int:
        import argparse

        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value
    return parse


_point = integer_at_least(0)


def add_point_option(parser) -> None:
    """``--point N``: one point of a sweep file (a study file with ``[sweep]``), read as an
    ordinary study: the file with the point's settings after ``--set``."""
    parser.add_argument("--point", type=_point, default=None, metavar="N",
                        help="a sweep file's point N (from 0) alone, as an ordinary study: the "
                             "file with the point's settings applied after --set")


class Progress:
    """Progress of one stage at a time: :meth:`stage` starts one, :meth:`update` counts."""

    def __init__(self, quiet: bool = False, stream=None):
        self.quiet = quiet
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self.bar = None
        self.name, self.unit = "", "item"
        self.total = self.done = self.first = self.next_line = 0
        self.started = 0.0

    def stage(self, name: str, total: int, unit: str = "item", initial: int = 0) -> None:
        """Start a stage of ``total`` units, ``initial`` of them already done (a resumed
        run), closing the previous stage."""
        self.close()
        self.name, self.unit = name, unit
        self.total, self.done, self.first = int(total), int(initial), int(initial)
        self.started = time.perf_counter()
        step = max(1, self.total // 10)
        self.next_line = (self.done // step + 1) * step
        if self.quiet or self.total == 0:
            return
        if not self.tty:
            if initial:
                print(f"{name}: {initial}/{self.total} {unit}s already done, resuming",
                      file=self.stream, flush=True)
            return
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, initial=self.done, unit=unit, desc=name,
                        file=self.stream, dynamic_ncols=True, unit_scale=self.total > 10000,
                        smoothing=0.1)

    def retotal(self, total: int) -> None:
        """The stage under way has ``total`` units after all (a stage whose size is known
        only as it runs): the count done so far is kept, nothing is said about resuming."""
        self.total = int(total)
        step = max(1, self.total // 10)
        self.next_line = (self.done // step + 1) * step
        if self.bar is not None:
            self.bar.total = self.total
            self.bar.refresh()

    def describe(self, text: str) -> None:
        """Name what is running now (shown on the bar)."""
        if self.bar is not None:
            self.bar.set_description(text)

    def update(self, n: int = 1) -> None:
        """``n`` more units done."""
        self.done += n
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(n)
            return
        if self.done < self.next_line and self.done != self.total:
            return
        while self.next_line <= self.done:
            self.next_line += max(1, self.total // 10)
        elapsed = time.perf_counter() - self.started
        rate = (self.done - self.first) / elapsed if elapsed > 0 else float("nan")
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        print(f"{self.name}: {self.done}/{self.total} {self.unit}s "
              f"({100.0 * self.done / max(self.total, 1):.0f} %), {elapsed:.1f} s, "
              f"{rate:.3g} {self.unit}s/s, ETA {eta:.0f} s", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
