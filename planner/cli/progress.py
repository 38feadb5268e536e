"""What ``fourier-plan plan`` shows on stderr while it solves: ``--verbose`` lines, a progress line.

- ``--verbose``: a header, then one line per solver iteration (sqp): iteration, cost
  on the samples (a cost of several or weighted terms has no single unit: a first line
  says what it sums), worst row violation (relative to its bound's size), step (the largest
  change of a decision variable). Numbered across certification rounds and, with
  ``--terms auto``, across K.
- otherwise, unless ``--quiet``: nothing for a solve shorter than ``DELAY_S``; after
  that one line with the elapsed time and the last iteration, rewritten in place
  (``\\r``) every ``TTY_INTERVAL_S`` when stderr is a terminal, else printed at most
  once every ``LOG_INTERVAL_S`` (a log file gets a few lines, not thousands).

A daemon thread draws the line, so it also ticks while one iteration (or a worker
process of ``--starts``) takes long; it never touches the solve's numbers.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from typing import TextIO

from planner._checks import seconds
from planner.exceptions import InvalidInputError

DELAY_S = 2.0  # a solve shorter than this prints nothing
TTY_INTERVAL_S = 0.25  # redraw period on a terminal
LOG_INTERVAL_S = 5.0  # at most one line this often when stderr is a file or a pipe


def positive_seconds(text: str) -> float:
    """argparse type of --time-limit: a finite number of seconds > 0 (planner._checks.seconds)."""
    try:
        return seconds(text, "")
    except InvalidInputError as exc:  # argparse names the option itself: "argument --time-limit: ..."
        raise argparse.ArgumentTypeError(str(exc).strip()) from None


def add_progress_arguments(p: argparse.ArgumentParser) -> None:
    """--verbose, --quiet, --time-limit, --warm-start (options of ``plan``)."""
    g = p.add_argument_group("progress, time limit and warm start (sqp)")
    how = g.add_mutually_exclusive_group()
    how.add_argument(
        "--verbose", action="store_true",
        help="print one line per solver iteration to stderr: iteration, cost, worst violation, step",
    )  # fmt: skip
    how.add_argument(
        "--quiet", action="store_true",
        help=f"no progress line on stderr (one is shown for a solve longer than {DELAY_S:g} s)",
    )  # fmt: skip
    g.add_argument(
        "--time-limit", type=positive_seconds, metavar="S",
        help="stop after S seconds with status time_limit and the best point found; --out is still "
        "written (the file's status says time_limit)",
    )  # fmt: skip
    g.add_argument(
        "--warm-start", metavar="PLAN.json",
        help="start from this trajectory file (same robot, joints and number of terms)",
    )  # fmt: skip


def cost_unit(problem) -> str:
    """The unit of the solver's cost: that of its one term at weight 1; '' when it has no single unit."""
    from planner.nlp.assembly import problem_costs

    costs = problem_costs(problem)
    if len(costs) == 1 and float(costs[0].weight) == 1.0:
        return costs[0].unit
    return ""


def cost_sum(problem) -> str:
    """What a cost without a single unit adds up, e.g. '1 x effort [N^2 m^2 s] + 0.1 x accel [rad^2/s^3]'."""
    from planner.nlp.assembly import problem_costs

    if cost_unit(problem):
        return ""
    parts = []
    for term in problem_costs(problem):
        unit = f" [{term.unit}]" if term.unit else ""
        parts.append(f"{float(term.weight):g} x {term.name}{unit}")
    return " + ".join(parts)


class Progress:
    """The stderr reporter of one ``plan``: ``callback`` goes to ``solve``; use it as a context."""

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        verbose: bool = False,
        quiet: bool = False,
        label: str = "solving",
        unit: str = "",
        terms: str = "",
        delay_s: float = DELAY_S,
        tty_interval_s: float = TTY_INTERVAL_S,
        log_interval_s: float = LOG_INTERVAL_S,
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.verbose, self.label, self.unit, self.terms = verbose, label, unit, terms
        self.ticking = not (verbose or quiet)
        self.delay_s, self.tty_interval_s, self.log_interval_s = delay_s, tty_interval_s, log_interval_s
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.last: tuple[int, float, float, float] | None = None
        self.lines = 0  # progress lines drawn (tests read it)
        self._headed = False
        self._drawn = 0  # width of the line on a terminal, to clear it
        self._start = time.monotonic()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def callback(self, iteration: int, cost: float, violation: float, step: float) -> None:
        """solve()'s per-iteration callback: remember the state; --verbose prints it."""
        self.last = (iteration, cost, violation, step)
        if not self.verbose:
            return
        with self._lock:
            if not self._headed:
                if self.terms:  # several or weighted terms: no single unit, say what the cost sums
                    print(f"cost = {self.terms}", file=self.stream)
                unit = f" [{self.unit}]" if self.unit else ""
                print(f"{'iter':>5}  {'cost' + unit:>22}  {'worst violation [rel]':>21}  "
                      f"{'step [max |dx|]':>15}", file=self.stream)  # fmt: skip
                self._headed = True
            print(f"{iteration:5d}  {cost:22.10g}  {violation:21.3e}  {step:15.3e}", file=self.stream)
            self.stream.flush()

    def line(self) -> str:
        """The progress line now: elapsed time and, when known, the last iteration."""
        text = f"fourier-plan: {self.label}: {time.monotonic() - self._start:.0f} s"
        if self.last is not None:
            it, cost, violation, _ = self.last
            unit = f" {self.unit}" if self.unit else ""
            text += f", iteration {it}, cost {cost:.6g}{unit}, worst violation {violation:.1e}"
        return text

    def _draw(self) -> None:
        with self._lock:
            text = self.line()
            if self.tty:
                pad = " " * max(0, self._drawn - len(text))
                self.stream.write(f"\r{text}{pad}")
                self._drawn = len(text)
            else:
                self.stream.write(text + "\n")
            self.stream.flush()
            self.lines += 1

    def _run(self) -> None:
        if self._stop.wait(self.delay_s):
            return
        interval = self.tty_interval_s if self.tty else self.log_interval_s
        while True:
            self._draw()
            if self._stop.wait(interval):
                return

    def __enter__(self) -> Progress:
        self._start = time.monotonic()
        if self.ticking:
            self._thread = threading.Thread(target=self._run, name="fourier-plan-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._drawn:  # a terminal: clear the line, the summary follows
            self.stream.write("\r" + " " * self._drawn + "\r")
            self.stream.flush()
