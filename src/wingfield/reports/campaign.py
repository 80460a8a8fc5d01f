"""``wingfield report DIR``: a Markdown report with plots of a campaign folder."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from wingfield.atomic import write_text_atomic
from wingfield.campaign.results import read_runs

__all__ = ["DEFAULT_WORST_ANIMATED", "format_interval", "worst_runs", "write_report"]

_SEPARATION_PNG = "min-separation.png"
_RATES_PNG = "violation-rates.png"
_HEAT_PNG = "violation-heat-maps.png"
_FAULTS_PNG = "risk-ratio-faults.png"
_DPI = 80
#: Worst encounters that ``wingfield report`` animates by default.
DEFAULT_WORST_ANIMATED = 3
#: Frames of each worst-encounter animation at most (the speed-up rises to keep to it).
_WORST_FRAMES = 120


def format_interval(values: Any, digits: int = 3) -> str:
    """``[lo, hi]`` to ``digits`` significant digits, or ``"undefined"`` for ``None``."""
    if values is None:
        return "undefined"
    return f"[{values[0]:.{digits}g}, {values[1]:.{digits}g}]"


def _ratio(value: Any) -> str:
    return "undefined" if value is None else f"{value:.3g}"


def worst_runs(runs: dict[str, Any], radius: float, count: int) -> list[int]:
    """Rows of the ``count`` runs with the smallest separation ratio (separation over the
    campaign's protected radius ``radius``, the same for every pair), smallest first; on
    a tie, the lower run id first."""
    ratio = np.asarray(runs["min_separation_m"], dtype=np.float64) / radius
    order = np.lexsort((np.asarray(runs["run_id"]), ratio))
    return [int(row) for row in order[:count]]


def _worst_section(folder: Path, runs: dict[str, Any], radius: float, count: int) -> list[str]:
    """Fly the worst runs again, animate them, and the report's lines about them."""
    from wingfield.campaign.replay import replay_run
    from wingfield.campaign.spec import spec_from_identity
    from wingfield.metrics import scenario_metrics
    from wingfield.viz.animation import (
        DEFAULT_FPS,
        DEFAULT_SPEED_UP,
        AnimationOptions,
        write_animations,
    )

    identity = json.loads((folder / "campaign.json").read_text(encoding="utf-8"))
    spec = spec_from_identity(identity)
    lines = [
        "## Worst encounters",
        "",
        f"The {count} runs with the smallest separation over the protected radius "
        f"(b = {radius:g} m), flown again from the campaign's seed and their run id (the "
        "same encounter, law and faults), and animated (the closest pair is named while "
        "within 2 b).",
        "",
        "| run | min sep [m] | min sep / b | flown again [m] | violated | animation |",
        "|---|---|---|---|---|---|",
    ]
    animations = []
    for rank, row in enumerate(worst_runs(runs, radius, count), start=1):
        run_id = int(runs["run_id"][row])
        trajectory = replay_run(spec, run_id)
        again = scenario_metrics(trajectory).min_separation
        duration = float(trajectory.time[-1])
        speed_up = max(DEFAULT_SPEED_UP, duration * DEFAULT_FPS / (_WORST_FRAMES - 1))
        name = f"worst-{rank}-run-{run_id}"
        write_animations(
            trajectory,
            folder / name,
            AnimationOptions(speed_up=speed_up),
            video=False,
            title=f"run {run_id}",
        )
        separation = float(runs["min_separation_m"][row])
        lines.append(
            f"| {run_id} | {separation:.1f} | {separation / radius:.2f} | {again:.1f} "
            f"| {'yes' if bool(runs['violated'][row]) else 'no'} | [{name}.gif]({name}.gif) |"
        )
        animations.append(f"![run {run_id}]({name}.gif)")
    return [*lines, "", *animations, ""]


def write_report(folder: Path, *, animate: int = DEFAULT_WORST_ANIMATED) -> Path:
    """Write ``folder/report.md`` and its PNGs from the runs and summary in ``folder``,
    and GIFs of the ``animate`` worst encounters (:func:`worst_runs`), flown again.

    Returns
    -------
    Path
        The report.

    Raises
    ------
    ValueError
        When the folder holds no campaign results.
    """
    from wingfield.viz.campaign_plots import (
        FAULT_LABELS,
        fault_risk_ratios,
        plot_fault_risk_ratios,
        plot_separation_histogram,
        plot_violation_heat_maps,
        plot_violation_rates,
    )
    from wingfield.viz.plots import save_figure

    summary_path = folder / "summary.json"
    runs = read_runs(folder) if (folder / "runs").is_dir() else {}
    if not runs or not summary_path.is_file():
        raise ValueError(f"{folder}: no campaign results (runs/ and summary.json) to report")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    volumes = {name: entry["radius_m"] for name, entry in summary["volumes"].items()}
    radius = summary["protected_radius_m"]
    n = summary["completed"]

    lines = [
        f"# Campaign report: {summary['name']}",
        "",
        f"{n} of {summary['runs']} runs completed; each run flown with the guidance law "
        'and unmitigated (`method = "none"`), on the same encounter.',
        "",
        "| | with avoidance | unmitigated |",
        "|---|---|---|",
        f"| violations (separation < {radius:g} m) | {summary['violations']} "
        f"| {summary['unmitigated_violations']} |",
        *(
            [
                f"| of which avoidable (an escape existed) "
                f"| {summary['avoidable_violations']} | |",
                f"| of which unavoidable (no escape found) "
                f"| {summary['unavoidable_violations']} | |",
            ]
            if "avoidable_violations" in summary
            else []
        ),
        f"| violation rate (95% Wilson) | {summary['violation_rate']:.4g} "
        f"{format_interval(summary['violation_rate_95'])} | "
        f"{summary['unmitigated_violation_rate']:.4g} "
        f"{format_interval(summary['unmitigated_violation_rate_95'])} |",
        f"| smallest separation [m] | {summary['min_separation_m']['min']:.1f} "
        f"| {summary['unmitigated_min_separation_m']['min']:.1f} |",
        f"| 1% quantile of separation [m] | {summary['min_separation_m']['q0.01']:.1f} "
        f"| {summary['unmitigated_min_separation_m']['q0.01']:.1f} |",
        f"| median separation [m] | {summary['min_separation_m']['q0.5']:.1f} "
        f"| {summary['unmitigated_min_separation_m']['q0.5']:.1f} |",
        f"| reached the goal | {summary['reached']} | {summary['unmitigated_reached']} |",
    ]
    for name, entry in summary["volumes"].items():
        lines.append(
            f"| {name} ({entry['radius_m']:g} m) breaches | {entry['count']} "
            f"| {entry['unmitigated_count']} |"
        )
    lines += [
        "",
        f"**Risk ratio** (violations with avoidance / unmitigated, same runs): "
        f"**{_ratio(summary['risk_ratio'])}**, 95% paired bootstrap interval "
        f"{format_interval(summary['risk_ratio_95'])}.",
        "",
    ]
    for name, entry in summary["volumes"].items():
        lines.append(
            f"- {name} risk ratio: {_ratio(entry['risk_ratio'])}, 95% "
            f"{format_interval(entry['risk_ratio_95'])}"
        )
    lines += [
        "",
        f"Mean extra path with avoidance: {summary['mean_extra_path_m']:.1f} m; largest bank "
        f"{summary['max_bank_deg']:.1f} deg; mean bank reversals per run "
        f"{summary['mean_bank_reversals']:.2f}.",
        "",
        "## Minimum separation",
        "",
        f"![minimum separation]({_SEPARATION_PNG})",
        "",
    ]
    save_figure(
        plot_separation_histogram(runs, radius, volumes), folder / _SEPARATION_PNG, dpi=_DPI
    )
    if "crossing_angle_deg" in runs:
        save_figure(plot_violation_rates(runs), folder / _RATES_PNG, dpi=_DPI)
        lines += [
            "## Violation rate against the encounter geometry",
            "",
            f"![violation rates]({_RATES_PNG})",
            "",
        ]
        save_figure(plot_violation_heat_maps(runs), folder / _HEAT_PNG, dpi=_DPI)
        lines += [f"![violation heat maps]({_HEAT_PNG})", ""]
        if "avoidable" in runs:
            lines += [
                "In each cell with violations, `a/k`: how many of its `k` violations were "
                "avoidable (an escape of `wingfield.metrics.avoidability` existed).",
                "",
            ]
    swept = [column for column in FAULT_LABELS if np.unique(runs[column]).size > 1]
    lines += ["## Risk ratio against the fault levels", ""]
    if swept:
        seed = int(json.loads((folder / "campaign.json").read_text())["seed"])
        tables = {column: fault_risk_ratios(runs, column, 1000, seed) for column in swept}
        save_figure(plot_fault_risk_ratios(tables), folder / _FAULTS_PNG, dpi=_DPI)
        lines += [f"![risk ratio against faults]({_FAULTS_PNG})", ""]
        for column, rows in tables.items():
            lines += [
                f"| {FAULT_LABELS[column]} | runs | violations | unmitigated | risk ratio (95%) |",
                "|---|---|---|---|---|",
            ]
            lines += [
                f"| {row['level']:g} | {row['runs']} | {row['violations']} "
                f"| {row['unmitigated_violations']} | {_ratio(row['risk_ratio'])} "
                f"{format_interval(row['risk_ratio_95'])} |"
                for row in rows
            ]
            lines.append("")
    else:
        lines += ["No fault was swept in this campaign (one level of each).", ""]
    if animate > 0:
        lines += _worst_section(folder, runs, radius, min(animate, len(runs["run_id"])))
    return write_text_atomic(folder / "report.md", "\n".join(lines))
