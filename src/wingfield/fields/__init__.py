"""Pure, vectorised potential fields and vector fields.

Every function takes arrays whose trailing axis is the (x, y) vector in the local ENU
frame [m] and broadcasts over all leading axes. Nothing here loops over obstacles in
Python, prints, or touches files.
"""

from wingfield.fields.attraction import (
    bounded_attraction,
    linear_attraction,
    linear_attraction_potential,
)
from wingfield.fields.cauchy import (
    FORCE_FORMS,
    adaptive_gains,
    cauchy_force,
    cauchy_potential,
    closing_cosine,
    ellipse_force,
    ellipse_potential,
    relative_velocity_angle,
)
from wingfield.fields.khatib import khatib_force, khatib_potential
from wingfield.fields.vector_field import orbit_course, straight_line_course

__all__ = [
    "FORCE_FORMS",
    "adaptive_gains",
    "bounded_attraction",
    "cauchy_force",
    "cauchy_potential",
    "closing_cosine",
    "ellipse_force",
    "ellipse_potential",
    "khatib_force",
    "khatib_potential",
    "linear_attraction",
    "linear_attraction_potential",
    "orbit_course",
    "relative_velocity_angle",
    "straight_line_course",
]
