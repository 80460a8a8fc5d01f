"""``wingfield reproduce``: regenerate every figure of the paper and the reproduction report.

The report (``reproduction.md``) is built from measurements only: every number in it
comes from flying the built-in scenarios in this run. It holds the claims table (one row
per promise of the paper), the measurements that settle the paper's ambiguities (force
form, attraction, Gamma, the head-on tie-break, circular against elliptical contours),
the classic-APF baseline, the jitter measurement and the gain sensitivity grid.

Flights are spread over worker processes; the report is the same for any number of
workers, so it can be compared with the committed ``docs/reproduction.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wingfield import __version__
from wingfield.atomic import write_text_atomic
from wingfield.fields.cauchy import DEFAULT_GAMMA
from wingfield.guidance import Attraction, CauchyRepulsion, KhatibRepulsion
from wingfield.io import builtin_scenario_names, load_scenario
from wingfield.metrics import scenario_metrics
from wingfield.reports.comparisons import Flight, Variant, fly, fly_all, force_peak_distance
from wingfield.sim import Scenario, Trajectory
from wingfield.viz import plot_field, plot_roll, plot_trajectories, save_figure
from wingfield.viz.paper_figures import plot_compared_bank, plot_compared_tracks, plot_gain_curve

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURES", "ReproductionResult", "reproduce"]

#: The figure files, by prefix, and what they show.
FIGURES: Mapping[str, str] = {
    "fig1a": "Cauchy potential surface, fixed ellipse a = 14 m, b = 34 m",
    "fig1b": "its contours and force directions",
    "fig2": "the field rotated by pi/6, a = 8 m, b = 6 m",
    "fig3": "k_rep and a against eta from -pi to pi (eq. 10)",
    "fig4a": "head-on: classic APF (Khatib) against the Cauchy field",
    "fig4b": "narrow gap: classic APF (Khatib) against the Cauchy field",
    "fig5": "four UAVs swapping corners (Table 1)",
    "fig6a": "three buildings and an intruder (Table 2)",
    "fig6b": "roll angle response in the buildings-and-intruder scenario",
    "jitter": "bank commands in dense traffic, without and with jitter suppression",
    "sensitivity": "success rate and separation over a grid of k_rep0 and b",
}

PAPER_SCENARIOS = ("head-on", "narrow-gap", "four-uav-crossing", "buildings-and-intruder")
HEAD_ON_SCENARIOS = ("head-on", "head-on-uavs", "head-on-intruder")
JITTER_SCENARIO = "dense-traffic"
GAMMAS: tuple[tuple[str, float], ...] = (("0.34", DEFAULT_GAMMA), ("1/3", 1.0 / 3.0), ("1", 1.0))
KHATIB_GAINS = (1.0, 3.0, 10.0)
KHATIB_INFLUENCES = (2.0, 3.0)
#: The grid of the gain sensitivity section (a subset of the library's default grid).
SENSITIVITY_K_REP0 = (10.0, 20.0, 30.0, 60.0, 90.0)
SENSITIVITY_RADII = (10.0, 30.0, 50.0, 80.0)

#: Resolution of the figures [dots per inch]: small files, to be committed.
FIGURE_DPI = 72
#: Grid points per side of the field figures.
FIELD_RESOLUTION = 121

DEFAULT: Variant = ("default", {})
PAPER_FORM: Variant = ("form = paper", {"form": "paper"})
LINEAR: Variant = ("linear attraction", {"attraction": "linear"})
NO_TIE_BREAK: Variant = ("no tie-break", {"head_on_tie_break": False})
CIRCULAR: Variant = ("circle of radius b", {"contours": "circular"})
WIDE_CIRCULAR: Variant = ("circle of radius a", {"contours": "circular-major"})
KHATIB: Variant = ("classic APF", {"method": "khatib"})
KHATIB_PLAIN: Variant = (
    "classic APF, no jitter suppression",
    {"method": "khatib", "jitter_suppression": False},
)
UNMITIGATED: Variant = ("unmitigated", {"method": "none"})
NO_SUPPRESSION: Variant = ("no jitter suppression", {"jitter_suppression": False})


def _gamma_variant(label: str, gamma: float) -> Variant:
    return (f"Gamma = {label}", {"gamma": gamma})


def _khatib_variant(gain: float, influence: float) -> Variant:
    return (
        f"classic APF, gain {gain:g}, rho0 {influence:g} b",
        {"method": "khatib", "khatib_gain": gain, "khatib_influence": influence},
    )


@dataclass(frozen=True)
class ReproductionResult:
    """What :func:`reproduce` wrote.

    Parameters
    ----------
    report : pathlib.Path
        ``reproduction.md``.
    figures : tuple of pathlib.Path
        The figure files.
    flights : tuple of Flight
        Every flight the report quotes.
    """

    report: Path
    figures: tuple[Path, ...]
    flights: tuple[Flight, ...]


def _jobs(scenarios: Mapping[str, Scenario]) -> list[tuple[Scenario, Variant]]:
    names = list(scenarios)
    jobs: list[tuple[Scenario, Variant]] = []

    def add(selection: Iterable[str], *variants: Variant) -> None:
        jobs.extend((scenarios[name], variant) for name in selection for variant in variants)

    add(names, DEFAULT, UNMITIGATED, NO_SUPPRESSION)
    add(_light(names), PAPER_FORM, LINEAR, KHATIB, CIRCULAR, WIDE_CIRCULAR)
    add(PAPER_SCENARIOS, *(_gamma_variant(label, gamma) for label, gamma in GAMMAS[1:]))
    add(HEAD_ON_SCENARIOS, NO_TIE_BREAK)
    add(("head-on", "narrow-gap"), KHATIB_PLAIN)
    add(
        ("head-on", "narrow-gap"),
        *(_khatib_variant(g, r) for g in KHATIB_GAINS for r in KHATIB_INFLUENCES),
    )
    return jobs


def _light(names: Sequence[str]) -> list[str]:
    """The scenarios of the variant tables: all but the expensive dense-traffic one."""
    return [name for name in names if name != JITTER_SCENARIO]


class _Table:
    """The flights, found by scenario and variant label."""

    def __init__(self, flights: Sequence[Flight]) -> None:
        self._by_key = {(flight.scenario, flight.variant): flight for flight in flights}

    def __call__(self, scenario: str, variant: Variant | str) -> Flight:
        label = variant if isinstance(variant, str) else variant[0]
        return self._by_key[(scenario, label)]


# ------------------------------------------------------------------------- formatting


def _number(value: float, digits: int = 2) -> str:
    if math.isnan(value):
        return "-"
    if math.isinf(value):
        return "-"  # a figure that does not exist (no pair), never printed as inf
    return f"{value:.{digits}f}"


def _arrivals(flight: Flight) -> str:
    return ", ".join(_number(time, 1) for time in flight.time_to_goal)


def _verdict(flight: Flight) -> str:
    if flight.kept:
        return "kept"
    if flight.violations:
        return f"**{flight.violations} violation(s)**"
    return f"**{flight.agents - flight.reached} not arrived**"


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines.extend("| " + " | ".join(row) + " |" for row in rows)
    return "\n".join(lines)


def _flight_row(flight: Flight, *first: str) -> list[str]:
    return [
        *first,
        f"{flight.reached}/{flight.agents}",
        str(flight.violations),
        _number(flight.min_separation_ratio),
        _arrivals(flight),
        _number(flight.extra_path_length, 1),
        _number(flight.max_cross_track, 1),
        _number(flight.max_bank, 1),
        _number(flight.reversals_per_min, 1),
    ]


FLIGHT_HEADER = (
    "reached",
    "violations",
    "min sep / b",
    "time to goal [s]",
    "extra path [m]",
    "max cross-track [m]",
    "max bank [deg]",
    "reversals/min (fleet)",
)


def _variant_table(
    table: _Table, names: Sequence[str], variants: Sequence[Variant], *, label: str = "variant"
) -> str:
    rows = [
        _flight_row(table(name, variant), name, variant[0])
        for name in names
        for variant in variants
    ]
    return _table(("scenario", label, *FLIGHT_HEADER), rows)


# ----------------------------------------------------------------------------- report


def _claims(table: _Table) -> str:
    promises = (
        (
            "1. Head-on, static and moving obstacle",
            "no local minimum; the UAV passes, stays more than b away and returns toward its path",
            HEAD_ON_SCENARIOS,
        ),
        (
            "2. Narrow gap",
            "the Cauchy field passes where classic APF gets stuck or oscillates",
            ("narrow-gap",),
        ),
        (
            "3. Four UAVs (Table 1)",
            "all arrive, every pair more than b apart",
            ("four-uav-crossing",),
        ),
        (
            "4. Buildings and intruder (Table 2)",
            "the UAV arrives, clears every obstacle by more than its b, roll within limits",
            ("buildings-and-intruder",),
        ),
    )
    rows = []
    for promise, claim, names in promises:
        for name in names:
            flight = table(name, DEFAULT)
            rows.append([promise, claim, *_flight_row(flight, name)[:], _verdict(flight)])
            promise, claim = "", ""
    for name in ("head-on", "narrow-gap", "four-uav-crossing", "buildings-and-intruder"):
        ellipse = table(name, DEFAULT)
        circles = [table(name, CIRCULAR), table(name, WIDE_CIRCULAR)]
        safe = [circle for circle in circles if circle.kept]
        if all(ellipse.max_cross_track < circle.max_cross_track for circle in safe) and safe:
            verdict = "kept: every safe circle deviates more"
        elif not safe:
            verdict = "no circle is safe here; the ellipse is"
        else:
            verdict = "**not kept**: a safe circle deviates less"
        described = "; ".join(
            f"{label}: {_number(circle.max_cross_track, 1)} m, "
            f"min sep / b {_number(circle.min_separation_ratio)}"
            for label, circle in zip(("radius b", "radius a"), circles, strict=True)
        )
        rows.append(
            [
                "5. Path deviation, ellipse vs circle" if name == "head-on" else "",
                "smaller deviation from the desired path than circular contours"
                if name == "head-on"
                else "",
                *_flight_row(ellipse, name),
                f"{verdict} (max cross-track of circles {described})",
            ]
        )
    on, off = table(JITTER_SCENARIO, DEFAULT), table(JITTER_SCENARIO, NO_SUPPRESSION)
    ratio = off.reversals_per_min / on.reversals_per_min if on.reversals_per_min else math.inf
    rows.append(
        [
            "6. Jitter in dense traffic",
            "the paper's stated limit: commands jitter with 100-200 moving obstacles",
            *_flight_row(on, JITTER_SCENARIO),
            f"limit confirmed without suppression ({_number(off.reversals_per_min, 1)} "
            f"reversals/min, RMS roll rate {_number(off.rms_roll_rate, 1)} deg/s); "
            f"with it {ratio:.1f}x fewer reversals, RMS roll rate "
            f"{_number(on.rms_roll_rate, 1)} deg/s",
        ]
    )
    return _table(("promise", "paper's claim", "scenario", *FLIGHT_HEADER, "verdict"), rows)


def _gamma_section(table: _Table) -> str:
    peaks = []
    for label, gamma in GAMMAS:
        minor, minor_peak = force_peak_distance(gamma, axis="minor")
        major, major_peak = force_peak_distance(gamma, axis="major", a_over_b=2.734)
        peaks.append(
            [
                label,
                _number(minor, 3),
                _number(1.0 / math.sqrt(3.0 * gamma), 3),
                _number(minor_peak, 3),
                _number(major / 2.734, 3),
                _number(major_peak, 3),
            ]
        )
    peak_table = _table(
        (
            "Gamma",
            "minor-axis peak at [b]",
            "b / sqrt(3 Gamma)",
            "peak force [k_rep / b]",
            "major-axis peak at [a]",
            "peak force [k_rep / b]",
        ),
        peaks,
    )
    variants = [DEFAULT, *(_gamma_variant(label, gamma) for label, gamma in GAMMAS[1:])]
    return peak_table + "\n\n" + _variant_table(table, PAPER_SCENARIOS, variants)


def _khatib_section(table: _Table) -> str:
    rows = []
    for name in ("head-on", "narrow-gap"):
        for gain in KHATIB_GAINS:
            for influence in KHATIB_INFLUENCES:
                flight = table(name, _khatib_variant(gain, influence))
                rows.append(
                    [
                        name,
                        f"{gain:g}",
                        f"{influence:g}",
                        f"{flight.reached}/{flight.agents}",
                        str(flight.violations),
                        _number(flight.min_separation_ratio),
                        _arrivals(flight),
                        _number(flight.reversals_per_min, 1),
                        _verdict(flight),
                    ]
                )
    return _table(
        (
            "scenario",
            "gain [b^3]",
            "rho0 [b]",
            "reached",
            "violations",
            "min sep / b",
            "time to goal [s]",
            "reversals/min (fleet)",
            "verdict",
        ),
        rows,
    )


def _report(table: _Table, names: Sequence[str], sensitivity: str) -> str:
    attraction, cauchy, khatib = Attraction(), CauchyRepulsion(), KhatibRepulsion()
    khatib_head_on, khatib_gap = table("head-on", KHATIB), table("narrow-gap", KHATIB)
    cauchy_head_on, cauchy_gap = table("head-on", DEFAULT), table("narrow-gap", DEFAULT)
    khatib_failures = [f.scenario for f in (khatib_head_on, khatib_gap) if not f.kept]
    on, off = table(JITTER_SCENARIO, DEFAULT), table(JITTER_SCENARIO, NO_SUPPRESSION)
    figures = "\n".join(
        f"- `{prefix}.png`: {text}\n\n  ![{prefix}]({prefix}.png)"
        for prefix, text in FIGURES.items()
    )
    sections = [
        "# Reproduction of the paper",
        "",
        f"Generated by `wingfield reproduce` (wingfield {__version__}). Every number below "
        "was measured in that run, by flying the built-in scenarios with the default "
        "guidance law and the variants named; nothing is typed in by hand. Separation is "
        "the closest approach within each step; `min sep / b` divides it by the pair's "
        "protected radius; `reversals/min (fleet)` is the fleet figure (all bank-command "
        "sign reversals of all agents, with a 0.5 deg dead band, over all their flight "
        "minutes), and the worst agent's figure is named so where it is quoted; extra path, "
        "cross-track and bank are the largest over the agents.",
        "",
        "## Claims",
        "",
        _claims(table),
        "",
        "## Figures",
        "",
        figures,
        "",
        "## The force form: as printed, or the gradient",
        "",
        'Eq. 8 as printed (`form = "paper"`) is not the gradient of eq. 7: its x term has '
        "the sign of `+dU/dx`, so along the major axis (the relative velocity) it attracts. "
        'The default `form = "gradient"` is minus the gradient of the Gamma-shifted '
        "potential with the gains held fixed; it always points away from the body.",
        "",
        _variant_table(table, _light(names), [DEFAULT, PAPER_FORM], label="form"),
        "",
        "## Attraction: the printed linear pull, or bounded",
        "",
        f"The printed attraction `F = k_att (p_goal - p)` with `k_att = {attraction.k_att:g}` "
        "grows with the distance to the goal: 8 at 1 km, against a repulsion that peaks "
        f"near `1.125 k_rep / b` (about {1.125 * cauchy.k_rep0 / 30.0:.2f} for the paper's "
        "`b = 30 m`). The default `bounded` attraction is the same pull capped at "
        f"{attraction.max_attraction:g}, so that repulsion wins near a body at any range from "
        "the goal.",
        "",
        _variant_table(table, _light(names), [DEFAULT, LINEAR], label="attraction"),
        "",
        "## Gamma: 0.34, 1/3 or 1",
        "",
        "Gamma sets where the force of eq. 9 peaks: on the minor axis at "
        "`b / sqrt(3 Gamma)`, so with the paper's 0.34 almost exactly at `b` (the protected "
        "radius) and with Gamma = 1 at 0.58 b, inside it. A larger Gamma also lowers the "
        "peak. The tables measure both, and what Gamma changes in flight.",
        "",
        _gamma_section(table),
        "",
        "## The exact head-on case: with and without the tie-break",
        "",
        "Exactly head-on, the field has no lateral part and the paper's law flies straight "
        "at the body until the repulsion stops it. The tie-break (rules of the air, pass "
        "with the body on the left) is on by default.",
        "",
        _variant_table(table, HEAD_ON_SCENARIOS, [DEFAULT, NO_TIE_BREAK], label="tie-break"),
        "",
        "## Circular contours (a = b) against the adaptive ellipse",
        "",
        "The paper's main selling point is a smaller deviation from the desired path than "
        "circular contours give. Two circles keep the adaptive amplitude: "
        '`contours = "circular"` has radius `b` (the ellipse\'s minor axis), '
        '`"circular-major"` radius `a` (its reach ahead). A circle\'s force peaks near '
        "`1.125 k_rep / radius`, so the wide circle is weak everywhere, and the narrow one "
        "reaches no further ahead than the protected radius; the ellipse pushes sideways "
        "from far ahead (its `Y / b^2` term) while staying strong near the body.",
        "",
        _variant_table(table, _light(names), [DEFAULT, CIRCULAR, WIDE_CIRCULAR], label="contours"),
        "",
        "## Classic APF (Khatib) as the baseline of Figs. 4a-b",
        "",
        f"Khatib's `U = 0.5 eta (1/rho - 1/rho0)^2` inside `rho0`, with the same bounded "
        f"attraction; the defaults are `eta = {khatib.khatib_gain:g} b^3` (so the force at "
        f"distance `b` is `{khatib.khatib_gain:g} (1 - b/rho0)`) and "
        f"`rho0 = {khatib.khatib_influence:g} b`. "
        + (
            f"It fails on {' and '.join(khatib_failures)}: "
            if khatib_failures
            else "It does not fail on head-on or narrow-gap: "
        )
        + f"head-on min sep / b {_number(khatib_head_on.min_separation_ratio)} "
        f"({_verdict(khatib_head_on)}; Cauchy {_number(cauchy_head_on.min_separation_ratio)}, "
        f"{_verdict(cauchy_head_on)}); narrow gap {_number(khatib_gap.min_separation_ratio)} "
        f"({_verdict(khatib_gap)}; Cauchy {_number(cauchy_gap.min_separation_ratio)}, "
        f"{_verdict(cauchy_gap)}). Exactly head-on, Khatib's force is along the line of "
        "centres, so it can only slow the approach, never turn it; the UAV, which cannot "
        "slow down, flies on toward the body until the force points straight back, and "
        "only the bank law's choice of a turn there (below) takes it off the line. The "
        "narrow-gap geometry (the paper does not "
        "print it) leaves the straight path 35 m from the nearer body, outside its "
        "b = 20 m, so it does not trap either law. "
        + (
            "The gain sweep shows that no choice of gain or influence radius below rescues "
            "the head-on case:"
            if not any(
                table("head-on", _khatib_variant(gain, influence)).kept
                for gain in KHATIB_GAINS
                for influence in KHATIB_INFLUENCES
            )
            else "Some choices of gain and influence radius do pass the head-on case:"
        ),
        "",
        _khatib_section(table),
        "",
        "The default bank law tapers the command toward zero when the force points "
        "straight back (jitter suppression, with the taper's zero a little past half a "
        "turn on the far side of the turn in progress); the paper's law turns right "
        "there instead. Either way classic APF is measured:",
        "",
        _variant_table(table, ("head-on", "narrow-gap"), [KHATIB, KHATIB_PLAIN], label="method"),
        "",
        "Every method on every scenario:",
        "",
        _variant_table(table, _light(names), [DEFAULT, KHATIB, UNMITIGATED], label="method"),
        "",
        "## Jitter in dense traffic",
        "",
        f"`{JITTER_SCENARIO}`: the paper's stated limit, measured. Without suppression "
        f"(`--set guidance.jitter_suppression=false`) the fleet makes "
        f"{_number(off.reversals_per_min, 1)} bank reversals per minute, the worst UAV "
        f"{_number(off.max_reversals_per_min, 1)}, with an RMS roll rate up to "
        f"{_number(off.rms_roll_rate, 1)} deg/s; with it (the default) "
        f"{_number(on.reversals_per_min, 1)} and {_number(on.max_reversals_per_min, 1)} per "
        f"minute and {_number(on.rms_roll_rate, 1)} deg/s. See "
        "`wingfield.guidance.confidence` and `wingfield.models.autopilot` for the design and "
        "the figure `jitter.png`.",
        "",
        _variant_table(table, names, [DEFAULT, NO_SUPPRESSION], label="jitter suppression"),
        "",
        "## Gain sensitivity",
        "",
        sensitivity,
        "",
    ]
    return "\n".join(sections)


# ---------------------------------------------------------------------------- figures


def _figures(out: Path, scenarios: Mapping[str, Scenario], table: _Table) -> list[Path]:
    flown: dict[str, Trajectory] = {}

    def trajectory(name: str, variant: Variant) -> Trajectory:
        key = f"{name}/{variant[0]}"
        if key not in flown:
            flown[key] = fly(scenarios[name], variant)[1]
        return flown[key]

    def save(figure: Figure, prefix: str) -> Path:
        return save_figure(figure, out / f"{prefix}.png", dpi=FIGURE_DPI)

    grid = FIELD_RESOLUTION
    written = [
        save(plot_field(14.0, 34.0, panels="surface", resolution=grid), "fig1a"),
        save(plot_field(14.0, 34.0, panels="map", resolution=grid), "fig1b"),
        save(plot_field(8.0, 6.0, theta=math.pi / 6.0, resolution=grid), "fig2"),
        save(plot_gain_curve(), "fig3"),
    ]
    for prefix, name in (("fig4a", "head-on"), ("fig4b", "narrow-gap")):
        pair = [trajectory(name, KHATIB), trajectory(name, DEFAULT)]
        labels = [
            f"{label} (min sep / b {_number(table(name, variant).min_separation_ratio)})"
            for label, variant in (("classic APF", KHATIB), ("Cauchy field", DEFAULT))
        ]
        written.append(save(plot_compared_tracks(pair, labels, title=FIGURES[prefix]), prefix))
    for prefix, name in (("fig5", "four-uav-crossing"), ("fig6a", "buildings-and-intruder")):
        flight = trajectory(name, DEFAULT)
        written.append(save(plot_trajectories(flight, metrics=scenario_metrics(flight)), prefix))
    written.append(save(plot_roll(trajectory("buildings-and-intruder", DEFAULT)), "fig6b"))
    off, on = trajectory(JITTER_SCENARIO, NO_SUPPRESSION), trajectory(JITTER_SCENARIO, DEFAULT)
    agent_id = scenario_metrics(off).worst_agent_reversals_id
    worst = [agent.id for agent in scenarios[JITTER_SCENARIO].agents].index(agent_id)
    written.append(
        save(
            plot_compared_bank(
                [off, on],
                [
                    f"{label}: {_number(table(JITTER_SCENARIO, variant).reversals_per_min, 1)} "
                    "reversals/min (fleet)"
                    for label, variant in (
                        ("without suppression", NO_SUPPRESSION),
                        ("with suppression (the default)", DEFAULT),
                    )
                ],
                agent=worst,
                title=f"{JITTER_SCENARIO}: bank command of {agent_id}",
            ),
            "jitter",
        )
    )
    return written


SensitivityHook = Callable[[Path, int], tuple[str, list[Path]]]


def reproduce(
    out: str | Path,
    *,
    workers: int = 1,
    sensitivity: SensitivityHook | None = None,
    progress: Callable[[str], None] | None = None,
    flights_progress: Callable[[int, int], None] | None = None,
) -> ReproductionResult:
    """Fly everything the report needs, draw the figures, write ``reproduction.md``.

    Parameters
    ----------
    out : str or path-like
        Output folder (created).
    workers : int
        Worker processes for the flights; the report does not depend on it.
    sensitivity : callable, optional
        ``sensitivity(out, workers) -> (markdown, figure paths)`` for the gain sensitivity
        section (default: :func:`sensitivity_section`).
    progress : callable, optional
        Called with a short message before each stage.
    flights_progress : callable, optional
        ``flights_progress(done, total)`` as the scenario variants are flown.

    Returns
    -------
    ReproductionResult
    """
    folder = Path(out)
    say = progress or (lambda message: None)
    names = builtin_scenario_names()
    scenarios = {name: load_scenario(name) for name in names}
    jobs = _jobs(scenarios)
    say(f"flying {len(jobs)} scenario variants")
    flights = fly_all(jobs, workers=workers, progress=flights_progress)
    table = _Table(flights)
    say("drawing the figures")
    figures = _figures(folder, scenarios, table)
    say("gain sensitivity grid")
    section, extra = (sensitivity or sensitivity_section)(folder, workers)
    report = write_text_atomic(folder / "reproduction.md", _report(table, names, section))
    return ReproductionResult(report, tuple(figures + extra), tuple(flights))


def sensitivity_section(out: Path, workers: int) -> tuple[str, list[Path]]:
    """The gain sensitivity section and its figure ``sensitivity.png``.

    The grid of :func:`~wingfield.reports.sensitivity.sensitivity_grid` with its
    defaults: ``k_rep0`` against ``b`` on a family of crossing encounters.
    """
    from wingfield.reports.sensitivity import (
        PAPER_K_REP0,
        PAPER_PROTECTED_RADIUS,
        sensitivity_grid,
    )
    from wingfield.viz.sensitivity_plot import plot_sensitivity

    result = sensitivity_grid(SENSITIVITY_K_REP0, SENSITIVITY_RADII, workers=workers)
    plotted = plot_sensitivity(result, marked=(PAPER_K_REP0, PAPER_PROTECTED_RADIUS))
    figure = save_figure(plotted, out / "sensitivity.png", dpi=FIGURE_DPI)
    radii = [f"{radius:g}" for radius in result.radius_values]

    def grid(values: Any, digits: int) -> str:
        rows = [
            [f"{k_rep0:g}", *(_number(float(value), digits) for value in row)]
            for k_rep0, row in zip(result.k_rep0_values, values, strict=True)
        ]
        return _table(("k_rep0 \\ b [m]", *radii), rows)

    encounters = "; ".join(encounter.name for encounter in result.encounters)
    text = "\n".join(
        [
            f"Each cell flies {len(result.encounters)} crossing encounters ({encounters}) "
            "with the default law and that `k_rep0`, the intruder and the UAV both of "
            "protected radius `b` (`wingfield.reports.sensitivity`). A success is an "
            "arrival with the separation never below `b`. The paper's choice is "
            "`k_rep0 = 30` for `b = 30 m`.",
            "",
            "![sensitivity](sensitivity.png)",
            "",
            "Success rate:",
            "",
            grid(result.success_rate, 2),
            "",
            "Smallest separation over `b`:",
            "",
            grid(result.min_separation_ratio, 2),
            "",
            "Mean extra path length [m]:",
            "",
            grid(result.mean_extra_path_length, 0),
        ]
    )
    return text, [figure]
