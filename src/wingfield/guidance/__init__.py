"""Guidance laws: from what a UAV sees to the course it should fly.

- :mod:`~wingfield.guidance.protocol`: the :class:`GuidanceLaw` protocol, its
  :class:`Observation` and :class:`GuidanceCommand`, and :func:`check_guidance_law`;
- the stages of the potential-field laws, each a small frozen parameter class:
  :class:`Attraction`, :class:`CauchyRepulsion`, :class:`KhatibRepulsion`,
  :class:`NoRepulsion`, :class:`TurnConfidence`;
- :class:`PotentialFieldLaw`, which composes them;
- :mod:`~wingfield.guidance.registry`: the laws by name (:data:`LAWS`), built from flat
  parameter values (:func:`build_law`).

Everything here is a pure function of arrays. A law outputs a course command; the
heading-to-bank stage is the vehicle's (:mod:`wingfield.models`).
"""

from wingfield.guidance.attraction import ATTRACTIONS, Attraction
from wingfield.guidance.confidence import ForceDirection, TurnConfidence
from wingfield.guidance.potential_field import PotentialFieldLaw, course_command
from wingfield.guidance.protocol import (
    GuidanceCommand,
    GuidanceLaw,
    Observation,
    check_guidance_law,
)
from wingfield.guidance.registry import (
    DEFAULT_METHOD,
    LAWS,
    METHODS,
    LawEntry,
    build_law,
    law_entry,
    law_values,
    with_changes,
)
from wingfield.guidance.repulsion import (
    CONTOURS,
    CauchyRepulsion,
    KhatibRepulsion,
    NoRepulsion,
    near_lift,
    right_of_way_position,
)

__all__ = [
    "ATTRACTIONS",
    "CONTOURS",
    "DEFAULT_METHOD",
    "LAWS",
    "METHODS",
    "Attraction",
    "CauchyRepulsion",
    "ForceDirection",
    "GuidanceCommand",
    "GuidanceLaw",
    "KhatibRepulsion",
    "LawEntry",
    "NoRepulsion",
    "Observation",
    "PotentialFieldLaw",
    "TurnConfidence",
    "build_law",
    "check_guidance_law",
    "course_command",
    "law_entry",
    "law_values",
    "near_lift",
    "right_of_way_position",
    "with_changes",
]
