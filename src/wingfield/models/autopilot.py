"""The heading-to-bank autopilot of a fixed-wing UAV: from a course command to a bank command.

Fixed-wing UAVs turn by banking. The paper's law is

    phi_cmd = atan(V k_psi wrap(psi_cmd - psi) / g),  saturated at max_bank,

and every fixed-wing vehicle model of :mod:`wingfield.models` flies it through
:class:`HeadingAutopilot`, which also holds the shaping that suppresses the paper's
jitter (``jitter_suppression``, on by default):

* the net force points behind the UAV, where ``wrap`` jumps from ``+pi`` to ``-pi`` and the
  command flips between full left and full right bank (a sliding mode that a finer time
  step only makes faster). The bank is multiplied by the taper
  ``clip((pi - |e_h|) / reversal_taper, 0, 1)`` and takes the sign of ``e_h``, so that it
  is continuous in the error. Ahead of a quarter turn (``|e| <= pi/2``) ``e_h = e``; behind
  it, ``e_h = wrap(e - sigma h)``, with ``h = reversal_hysteresis`` and ``sigma`` the sign
  of the last command (of ``e`` when there is none, or it was zero): the taper's zero lies
  ``h`` past half a turn, on the far side of the turn the UAV is making. A UAV whose force
  swings across its tail keeps turning the way it was, with ``h / w`` of the bank at
  exactly half a turn, and reverses only once the force lies ``h`` past the tail;
* the guidance law's authority (its turn confidence, :mod:`wingfield.guidance.confidence`)
  multiplies the heading error, so that a weak, swinging net force commands a weak turn;
* small, slow swings of the course command (distant bodies, a field that is discontinuous
  where a relative velocity passes through zero): the error first loses a dead zone,
  ``e_d = sign(e) max(|e| - course_dead_zone, 0)``, and the bank a second one before the
  taper.

So the bank command is (``s`` the authority, ``w = reversal_taper``, ``d = bank_dead_zone``,
``M = max_bank``)

    phi_0 = clip(atan(V k_psi s e_d / g), -M, M)
    phi   = sign(e_h) max(|phi_0| - d, 0) M / (M - d) clip((pi - |e_h|) / w, 0, 1)

The bank dead zone is stretched so that the largest bank is still ``max_bank``: the
default arrival radius is the turn radius at ``max_bank``, and a UAV that could bank only
``max_bank - d`` could circle its goal just outside it for ever (measured: two of 1000
UAVs of random traffic did, with a variant of this law). The taper comes last so that
the bank is zero only at one error near half a turn, an unstable point that a UAV leaves
(were the dead zone last, the taper would bring the bank into it over a band of errors
near half a turn, and a UAV flying straight away from its goal would stay in that band).

Every stage is continuous in the error for a given last command, so none adds a
discontinuity for the loop to chatter on; only the hysteresis has memory, and it moves the
taper's zero by ``h`` at most. Why a shift and not a hold: with the plain taper a UAV
catching up with another on a converging course (its force 150-178 degrees off its
course, from the body ahead) is left 1-12 degrees of bank and flies nearly straight into
it. Holding the last turn direction at full bank wherever ``|e| > pi - w`` halves the
violations in random traffic but (measured with the law before the hysteresis) raises the
bank reversals in dense traffic from 5.8 to 9.4 per minute (a force swinging across the
tail flips the held full bank); holding it over a band of ``pi / 2`` makes UAVs loop
(eight times the violations, flights 21 % longer). The shift keeps the taper's continuity
and gives back part of the follower's bank, not all of it. An optional first-order lag of
time constant ``command_filter_time`` (off by default: its phase lag makes a UAV weave)
can follow. The last command, which the hysteresis and the lag read, is part of the
vehicle's state (``bank_command``).

Signs: course is measured from east, counter-clockwise, and ``psi' = (g/V) tan(phi)``, so
a positive bank turns the UAV counter-clockwise (to its left). A heading error of half a
turn (within :data:`~wingfield.geometry.REVERSAL_TIE`, so that rounding never picks the
side) is ``-pi``: a right turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import GRAVITY, FloatArray, turn_error, wrap_angle
from wingfield.validation import FieldError, Interval, check_fields, flag, quantity

__all__ = ["HeadingAutopilot"]


@dataclass(frozen=True, kw_only=True)
class HeadingAutopilot:
    """Parameters of the heading-to-bank autopilot (see the module docstring).

    Parameters
    ----------
    max_bank : float
        Bank limit [rad], in (0, pi/2) (default 35 degrees; small UAVs commonly allow
        30-45 degrees).
    heading_gain : float
        ``k_psi`` of the heading-to-bank law [1/s].
    jitter_suppression : bool
        The shaping of the module docstring; off gives the paper's law exactly.
    reversal_taper : float
        [rad] Width ``w`` of the taper of the bank to zero near half a turn (0: none).
    reversal_hysteresis : float
        [rad] ``h``: where the course command points behind the UAV, the taper's zero
        lies ``h`` past half a turn, on the far side of the last command's turn (0: at
        half a turn). ``h + w`` must not exceed ``pi / 2``.
    course_dead_zone : float
        [rad] Dead zone taken off the heading error, in [0, pi/2).
    bank_dead_zone : float
        [rad] Dead zone taken off the bank command before the taper, the rest stretched
        so that the largest bank is still ``max_bank``; below ``max_bank``.
    command_filter_time : float
        [s] Time constant of the optional lag on the bank command (0: none).
    """

    max_bank: float = quantity(
        math.radians(35.0), unit="rad", low=0.0, high=0.5 * math.pi, low_open=True, high_open=True
    )
    heading_gain: float = quantity(0.8, unit="1/s", low=0.0, low_open=True)
    jitter_suppression: bool = flag(True)
    reversal_taper: float = quantity(0.6, unit="rad", low=0.0, high=math.pi)
    reversal_hysteresis: float = quantity(0.3, unit="rad", low=0.0, high=0.5 * math.pi)
    course_dead_zone: float = quantity(
        math.radians(2.5), unit="rad", low=0.0, high=0.5 * math.pi, high_open=True
    )
    bank_dead_zone: float = quantity(math.radians(2.0), unit="rad", low=0.0)
    command_filter_time: float = quantity(0.0, unit="s", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)
        hysteresis = Interval(0.0, 0.5 * math.pi - self.reversal_taper)
        if not hysteresis.contains(self.reversal_hysteresis):
            raise FieldError(
                "reversal_hysteresis",
                self.reversal_hysteresis,
                hysteresis.describe("rad"),
                interval=hysteresis,
                unit="rad",
                related={"reversal_taper": self.reversal_taper},
            )
        dead_zone = Interval(0.0, self.max_bank, high_open=True)
        if self.jitter_suppression and not dead_zone.contains(self.bank_dead_zone):
            raise FieldError(
                "bank_dead_zone",
                self.bank_dead_zone,
                dead_zone.describe("rad"),
                interval=dead_zone,
                unit="rad",
                related={"max_bank": self.max_bank, "jitter_suppression": True},
            )

    def turn_radius(self, airspeed: ArrayLike, gravity: float = GRAVITY) -> FloatArray:
        """Radius of the tightest coordinated turn, ``V^2 / (g tan(max_bank))`` [m].

        Examples
        --------
        >>> round(float(HeadingAutopilot().turn_radius(15.0)), 2)
        32.77
        """
        result: FloatArray = np.asarray(airspeed, dtype=np.float64) ** 2 / (
            gravity * math.tan(self.max_bank)
        )
        return result

    def bank_command(
        self,
        course_cmd: ArrayLike,
        course: ArrayLike,
        airspeed: ArrayLike,
        *,
        authority: ArrayLike = 1.0,
        previous: ArrayLike = np.nan,
        gravity: float = GRAVITY,
    ) -> FloatArray:
        """Heading to bank, before the lag (see the module docstring).

        Parameters
        ----------
        course_cmd, course : array_like, shape (...)
            Commanded and current course [rad].
        airspeed : array_like, shape (...)
            [m/s]
        authority : array_like, shape (...)
            The guidance law's factor on the heading error; ignored without
            ``jitter_suppression``.
        previous : array_like, shape (...)
            The last bank command [rad] (NaN: none yet): its sign says on which side of
            half a turn the taper's zero lies; ignored without ``jitter_suppression``.
        gravity : float
            [m/s^2]

        Returns
        -------
        ndarray, shape (...)
            Bank command [rad]; positive turns counter-clockwise.

        Examples
        --------
        Without jitter suppression, a course error of exactly half a turn is resolved as a
        right turn; with it, the command is continuous there, and zero ``h`` past half a
        turn on the far side of the last command's turn (here a left one); and zero for a
        course error within the dead zone:

        >>> paper = HeadingAutopilot(jitter_suppression=False)
        >>> float(paper.bank_command(np.pi, 0.0, 15.0)) == -paper.max_bank
        True
        >>> shaped = HeadingAutopilot()
        >>> error = -np.pi + shaped.reversal_hysteresis
        >>> float(shaped.bank_command(error, 0.0, 15.0, previous=0.1))
        0.0
        >>> float(shaped.bank_command(np.radians(3.0), 0.0, 15.0))
        0.0
        """
        error = turn_error(course_cmd, course)
        speed = np.asarray(airspeed, dtype=np.float64)
        if not self.jitter_suppression:
            bank = np.arctan(speed * self.heading_gain * error / gravity)
            paper: FloatArray = np.clip(bank, -self.max_bank, self.max_bank)
            return paper
        size = np.abs(error)
        effective = (
            np.sign(error)
            * np.maximum(size - self.course_dead_zone, 0.0)
            * np.asarray(authority, dtype=np.float64)
        )
        bank = np.clip(
            np.arctan(speed * self.heading_gain * effective / gravity),
            -self.max_bank,
            self.max_bank,
        )
        # the dead zone before the taper: the other way round, the taper brings the bank
        # into the dead zone near half a turn, and a UAV flying straight away from its goal
        # would stay there; stretched so that the bank limit stays where it is, or a UAV
        # turns wider than the arrival radius assumes and can circle its goal for ever
        stretch = self.max_bank / (self.max_bank - self.bank_dead_zone)
        bank = np.sign(bank) * np.maximum(np.abs(bank) - self.bank_dead_zone, 0.0) * stretch
        if self.reversal_taper > 0.0:
            width = self.reversal_taper
            shifted = error
            if self.reversal_hysteresis > 0.0:
                # behind the UAV the taper is centred past half a turn, on the far side of
                # the last command's turn: the error as seen from there
                last = np.asarray(previous, dtype=np.float64)
                held = np.where(np.isnan(last), 0.0, last)
                side = np.where(held != 0.0, np.sign(held), np.where(error > 0.0, 1.0, -1.0))
                behind = size > 0.5 * np.pi
                shifted = np.where(
                    behind, wrap_angle(error - side * self.reversal_hysteresis), error
                )
            factor = np.clip((np.pi - np.abs(shifted)) / width, 0.0, 1.0)
            bank = np.sign(shifted) * np.abs(bank) * factor
        result: FloatArray = bank
        return result

    def filtered(self, bank_cmd: ArrayLike, previous: ArrayLike, dt: float) -> FloatArray:
        """The first-order lag on the bank command (with ``jitter_suppression`` and a
        positive ``command_filter_time``; otherwise the command passes unchanged).

        Parameters
        ----------
        bank_cmd : array_like, shape (...)
            This step's command from :meth:`bank_command` [rad].
        previous : array_like, shape (...)
            The last command (NaN: none yet, the raw command passes).
        dt : float
            [s] How long the command is held.

        Returns
        -------
        ndarray, shape (...)
            ``c_prev + (1 - exp(-dt / tau)) (bank_cmd - c_prev)`` [rad]: the lag's output
            for a command held over the step.

        Examples
        --------
        >>> lagged = HeadingAutopilot(command_filter_time=0.3)
        >>> first = lagged.filtered([0.5], [np.nan], 0.05)
        >>> second = lagged.filtered([-0.5], first, 0.05)
        >>> first.tolist(), round(float(second[0]), 4)
        ([0.5], 0.3465)
        """
        raw = np.asarray(bank_cmd, dtype=np.float64)
        if not self.jitter_suppression or self.command_filter_time == 0.0:
            return raw
        last = np.broadcast_to(np.asarray(previous, dtype=np.float64), raw.shape)
        weight = -math.expm1(-dt / self.command_filter_time)
        result: FloatArray = np.where(np.isnan(last), raw, last + weight * (raw - last))
        return result

    def command(
        self,
        course_cmd: ArrayLike,
        authority: ArrayLike,
        course: ArrayLike,
        airspeed: ArrayLike,
        previous: ArrayLike,
        dt: float,
        gravity: float = GRAVITY,
    ) -> FloatArray:
        """The bank command to hold over the next ``dt``: :meth:`bank_command`, then
        :meth:`filtered` (``previous``: the last command held, NaN before the first)."""
        raw = self.bank_command(
            course_cmd, course, airspeed, authority=authority, previous=previous, gravity=gravity
        )
        return self.filtered(raw, previous, dt)
