"""What the subcommands share: argument types, JSON output, flying with a progress bar,
writing a flight's figures and data, the summary table, and compiling the kernels with a
word and a progress indication.

Only the standard library is imported at the top (``wingfield --help`` stays fast).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from wingfield.metrics import PairMetrics, ScenarioMetrics
    from wingfield.sim import Scenario, Trajectory

__all__ = [
    "EXIT_BAD_INPUT",
    "InputError",
    "Progress",
    "check_output_file",
    "check_output_folder",
    "file_stem",
    "finite_float",
    "fly",
    "number_option",
    "pair_label",
    "positive_float",
    "prepare_kernels",
    "print_json",
    "require_extra",
    "summary_rows",
    "worker_count",
    "write_outputs",
]

#: Exit code for bad input.
EXIT_BAD_INPUT = 2
#: How long preparing the kernels may take before it is announced as compiling: loading
#: the cached step takes about 1.5 s (more under load), compiling it half a minute or more.
ANNOUNCE_AFTER_S = 5.0


#: How often a wait reports itself in plain lines when standard error is no terminal [s].
PLAIN_PROGRESS_INTERVAL_S = 10.0


class InputError(Exception):
    """A problem with what the user asked for; printed as one line, exit code 2."""


class Progress:
    """How far one long wait has come, on standard error.

    On a terminal, a progress bar (tqdm) that clears itself when done. Otherwise (a log
    file, a pipe, CI) plain lines, ``reproduce: 12/76 flights (16%), 31 s``, at most
    every ``interval`` seconds and once at the end if any was printed or the wait took
    longer than ``interval``: no carriage returns, no flood.

    Parameters
    ----------
    total : int
        Units of work; may be given later, with :meth:`update_to`.
    description : str
        What is waited for, the start of each line.
    unit : str
        The unit counted (``"step"``, ``"family"``), in the singular.
    enabled : bool
        ``False``: report nothing.
    interval : float
        Least time between two plain lines [s].
    final_line : bool
        End with a plain line however short the wait (one already announced).
    stream : text stream, optional
        Where to report (default: standard error).
    """

    def __init__(
        self,
        total: int,
        description: str,
        unit: str,
        *,
        enabled: bool = True,
        interval: float = PLAIN_PROGRESS_INTERVAL_S,
        final_line: bool = False,
        stream: TextIO | None = None,
    ) -> None:
        self.total = total
        self.description = description
        self.unit = unit
        self.enabled = enabled
        self.interval = interval
        self.final_line = final_line
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self._start = time.monotonic()
        self._last_line = self._start
        self._lines = 0
        self._finished = False
        self._bar: Any = None

    def __enter__(self) -> Progress:
        self._start = self._last_line = time.monotonic()
        if self.enabled and _is_terminal(self.stream):
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total or None,
                desc=self.description,
                unit=self.unit,
                file=self.stream,
                leave=False,
                smoothing=0.1,
            )
        return self

    def update_to(self, done: int, total: int | None = None) -> None:
        """``done`` units of ``total`` (default: the total given before) are finished."""
        if total is not None and total != self.total:
            self.total = total
            if self._bar is not None:
                self._bar.reset(total=total)
                self._bar.update(self.done)
        if self._bar is not None:
            self._bar.update(done - self.done)
        self.done = done
        now = time.monotonic()
        if self.total and done >= self.total:
            self._finish()
        elif self._bar is None and self.enabled and now - self._last_line >= self.interval:
            self._line(now)

    def _line(self, now: float) -> None:
        share = f" ({100.0 * self.done / self.total:.0f}%)" if self.total else ""
        total = f"/{self.total}" if self.total else ""
        units = self.unit[:-1] + "ies" if self.unit.endswith("y") else self.unit + "s"
        print(
            f"{self.description}: {self.done}{total} {units}{share}, {now - self._start:.0f} s",
            file=self.stream,
            flush=True,
        )
        self._last_line = now
        self._lines += 1

    def _finish(self) -> None:
        """Clear the bar, or print the last plain line, once."""
        if self._finished:
            return
        self._finished = True
        if self._bar is not None:
            self._bar.close()
            return
        now = time.monotonic()
        if self.enabled and (self.final_line or self._lines or now - self._start >= self.interval):
            self._line(now)

    def __exit__(self, *exception: object) -> None:
        self._finish()


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def check_output_folder(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check, before any work, that ``path`` can be an output folder: an existing folder
    or a path that can be created, below a writable folder.

    Raises
    ------
    InputError
        Naming the option and the path: an existing file, or no permission to write.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{option} {folder}: exists and is not a folder")
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"{option} {folder}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"{option} {folder}: no permission to write in {existing}")
    return folder


def check_output_file(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check, before any work, that ``path`` can be written as a file: not a folder, in a
    folder that exists or can be created (:func:`check_output_folder`).

    Raises
    ------
    InputError
        Naming the option and the path.
    """
    file = Path(path)
    if file.is_dir():
        raise InputError(f"{option} {file}: is a folder; give a file name, such as field.png")
    check_output_folder(file.parent, option)
    return file


def require_extra(modules: tuple[str, ...], extra: str, what: str) -> None:
    """Check, before any work, that the optional ``modules`` are importable.

    Raises
    ------
    InputError
        Naming what needs them and the extra that installs them, e.g.
        ``wingfield campaign needs pyarrow: pip install 'wingfield[campaign]'``.
    """
    import importlib.util

    missing = [name for name in modules if importlib.util.find_spec(name) is None]
    if missing:
        raise InputError(f"{what} needs {' and '.join(missing)}: pip install 'wingfield[{extra}]'")


def print_json(value: Any) -> None:
    """``value`` as indented JSON on standard output (no NaN or infinity)."""
    json.dump(value, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def worker_count(text: str) -> int:
    """``argparse`` type of a ``--workers`` option: a whole number, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
    return value


def _float_argument(text: str, *, positive: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or (positive and value <= 0.0):
        kind = "a positive finite number" if positive else "finite"
        raise argparse.ArgumentTypeError(f"must be {kind}, got {text!r}")
    return value


def number_option(
    option: str, text: str, *, maximum: float | None = None, whole: bool = False
) -> float:
    """A positive finite number given as ``option`` (at most ``maximum``; with ``whole``,
    a whole number), checked in the handler so that a bad one is refused in one line.

    Raises
    ------
    InputError
        ``--fps 0: must be a positive number``, naming the option and the value.
    """
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{option} {text}: not a number") from None
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"{option} {text}: must be a positive number")
    if whole and value != int(value):
        raise InputError(f"{option} {text}: must be a whole number")
    if maximum is not None and value > maximum:
        raise InputError(f"{option} {text}: must be at most {maximum:g}")
    return value


def positive_float(text: str) -> float:
    """``argparse`` type: a positive finite number."""
    return _float_argument(text, positive=True)


def finite_float(text: str) -> float:
    """``argparse`` type: a finite number."""
    return _float_argument(text, positive=False)


def _announce(pending: Any, total: int, finished: Any) -> None:
    """Wait for ``pending()`` to turn false; if that takes longer than
    :data:`ANNOUNCE_AFTER_S`, say so and show how many of ``total`` are ``finished()``."""
    deadline = time.monotonic() + ANNOUNCE_AFTER_S
    while pending() and time.monotonic() < deadline:
        time.sleep(0.05)
    if not pending():
        return
    families = f"{total} famil{'y' if total == 1 else 'ies'}"
    print(f"compiling kernels, first run only ({families})", file=sys.stderr, flush=True)
    with Progress(total, "compiling kernels", "family", final_line=True) as progress:
        while pending():
            time.sleep(0.5)
            progress.update_to(finished())
        progress.update_to(finished())


def prepare_kernels(families: Sequence[str] = ("step",), *, parallel: bool = False) -> None:
    """Compile (or load from numba's cache) kernel families before they are used.

    Loading takes a moment; compiling takes a minute or two, once: if the families are
    not ready after :data:`ANNOUNCE_AFTER_S`, one line says so on standard error
    (``compiling kernels, first run only``) and a progress bar counts the families done,
    with the time elapsed, until they are. With ``parallel``, the two-phase step and the
    other families compile in two processes at once.
    """
    from wingfield.sim.compilation import warm

    if parallel and len(families) > 1:
        _prepare_in_processes(families)
        return
    finished: list[str] = []
    failure: list[BaseException] = []

    def work() -> None:
        try:
            warm(families, done=finished.append)
        except BaseException as error:  # reported in the calling thread
            failure.append(error)

    worker = threading.Thread(target=work, name="wingfield-compile", daemon=True)
    worker.start()
    _announce(worker.is_alive, len(families), lambda: len(finished))
    worker.join()
    if failure:
        raise failure[0]


def _prepare_in_processes(families: Sequence[str]) -> None:
    import subprocess

    groups = [[name for name in families if name == "step"]]
    groups.append([name for name in families if name != "step"])
    processes = [
        subprocess.Popen(
            [sys.executable, "-c", f"from wingfield.sim.compilation import warm; warm({group!r})"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        for group in groups
        if group
    ]
    sizes = [len(group) for group in groups if group]

    def finished() -> int:
        return sum(
            size
            for size, process in zip(sizes, processes, strict=True)
            if process.poll() is not None
        )

    _announce(
        lambda: any(process.poll() is None for process in processes), len(families), finished
    )
    for process in processes:
        _, errors = process.communicate()
        if process.returncode != 0:
            raise RuntimeError(f"compiling the kernels failed: {errors.strip().splitlines()[-1:]}")


def fly(scenario: Scenario, show_progress: bool, engine: str = "auto") -> Trajectory:
    """Fly a scenario with a progress bar on standard error (when ``show_progress``),
    compiling the kernels first when the compiled engine flies it."""
    from wingfield.sim import World, choose_engine, simulate
    from wingfield.sim.simulate import check_recordable

    check_recordable(scenario)  # before compiling or allocating anything
    if choose_engine(engine, World.from_scenario(scenario)) == "compiled":
        prepare_kernels(("step",))
    with Progress(scenario.n_steps, scenario.name, "step", enabled=show_progress) as progress:
        return simulate(scenario, engine=engine, progress=progress.update_to)


def file_stem(name: str) -> str:
    """A scenario name made safe as the start of a file name inside the output folder."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).lstrip(".")
    return stem or "scenario"


def write_outputs(
    trajectory: Trajectory, metrics: ScenarioMetrics, out: Path, file_format: str
) -> list[Path]:
    """A flight's map, roll response, trajectory data and JSON summary, written into
    ``out``."""
    from wingfield.atomic import write_text_atomic
    from wingfield.io.results import metrics_to_dict, write_trajectory
    from wingfield.viz import plot_roll, plot_trajectories, save_figure

    name = file_stem(trajectory.scenario.name)
    return [
        save_figure(
            plot_trajectories(trajectory, metrics=metrics), out / f"{name}-trajectories.png"
        ),
        save_figure(plot_roll(trajectory), out / f"{name}-roll.png"),
        write_trajectory(
            trajectory, out / f"{name}-trajectory.{file_format}", file_format=file_format
        ),
        write_text_atomic(
            out / f"{name}-summary.json", json.dumps(metrics_to_dict(metrics), indent=2) + "\n"
        ),
    ]


def summary_rows(results: Sequence[ScenarioMetrics]) -> str:
    """The summary table: one row per flown scenario.

    ``min sep [m]`` is the smallest closest approach over all pairs and ``min sep / b``
    the smallest closest approach over the pair's protected radius, each followed by its
    own pair (they need not be the same); ``reversals/min`` comes as the fleet figure and
    the worst agent's. A figure that does not exist (no pair) is ``-``, never ``inf``.
    """
    header = (
        "scenario",
        "method",
        "reached",
        "violations",
        "min sep [m]",
        "pair",
        "min sep / b",
        "pair",
        "max bank [deg]",
        "reversals/min fleet",
        "worst agent",
    )
    rows = [header]
    for metrics in results:
        closest, tightest = metrics.min_separation_pair, metrics.min_separation_ratio_pair
        rows.append(
            (
                metrics.scenario,
                metrics.method,
                f"{sum(a.reached_goal for a in metrics.agents)}/{len(metrics.agents)}",
                str(metrics.violations),
                _figure(metrics.min_separation, 1),
                pair_label(closest),
                _figure(metrics.min_separation_ratio, 2),
                pair_label(tightest),
                f"{max(math.degrees(a.max_bank) for a in metrics.agents):.1f}",
                _figure(metrics.fleet_reversals_per_min, 1),
                f"{_figure(metrics.worst_agent_reversals_per_min, 1)} "
                f"({metrics.worst_agent_reversals_id})",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def _figure(value: float, digits: int) -> str:
    """A figure of the table: ``-`` where it does not exist (infinite or NaN)."""
    return f"{value:.{digits}f}" if math.isfinite(value) else "-"


def pair_label(pair: PairMetrics | None) -> str:
    """``first-second`` of a :class:`~wingfield.metrics.PairMetrics`, ``-`` for ``None``."""
    return "-" if pair is None else f"{pair.first}-{pair.second}"


def elapsed_reporter() -> Any:
    """A function that prints a message on standard error with the seconds elapsed."""
    start = time.perf_counter()

    def say(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.1f} s] {message}", file=sys.stderr, flush=True)

    return say
