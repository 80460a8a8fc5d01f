"""The attraction stage: the pull of each UAV toward its goal (eqs. 4-5, sign fixed).

Three laws (:data:`ATTRACTIONS`):

- ``"bounded"`` (default): the linear pull ``-2 k_att (p - p_goal)`` capped in size at
  ``max_attraction`` (:func:`wingfield.fields.bounded_attraction`). The paper's literal
  pull grows with the distance (about 16 at 1 km with ``k_att = 0.008``) and overwhelms
  every repulsion far from the goal;
- ``"linear"``: that literal pull (:func:`wingfield.fields.linear_attraction`);
- ``"path"``: Nelson's straight-line vector field from the path's start to the goal
  (:func:`wingfield.fields.straight_line_course`), of size ``max_attraction``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.fields.attraction import bounded_attraction, linear_attraction
from wingfield.fields.vector_field import (
    DEFAULT_COURSE_AT_INFINITY,
    DEFAULT_K_PATH,
    straight_line_course,
)
from wingfield.geometry import FloatArray, as_vectors, stack
from wingfield.validation import check_fields, choice, quantity

__all__ = ["ATTRACTIONS", "Attraction"]

#: Attraction laws: the linear pull capped in size, the literal linear pull of eq. 5, or
#: Nelson's straight-line vector field from the start to the goal.
ATTRACTIONS: tuple[str, ...] = ("bounded", "linear", "path")


@dataclass(frozen=True, kw_only=True)
class Attraction:
    """Parameters of the attraction stage.

    Parameters
    ----------
    attraction : {"bounded", "linear", "path"}
        Which pull (see the module docstring).
    k_att : float
        Gain of eq. 4 [1/m] (the paper's 0.008).
    max_attraction : float
        Cap on the pull's size for ``"bounded"``, and its size for ``"path"``.
    course_at_infinity : float
        ``chi_inf`` of the straight-line vector field [rad], in (0, pi/2].
    k_path : float
        ``k_path`` of the straight-line vector field [1/m].
    """

    attraction: str = choice("bounded", ATTRACTIONS)
    k_att: float = quantity(0.008, unit="1/m", low=0.0, low_open=True)
    max_attraction: float = quantity(1.0, low=0.0, low_open=True)
    course_at_infinity: float = quantity(
        DEFAULT_COURSE_AT_INFINITY, unit="rad", low=0.0, high=0.5 * math.pi, low_open=True
    )
    k_path: float = quantity(DEFAULT_K_PATH, unit="1/m", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self)

    def force(self, position: ArrayLike, goal: ArrayLike, path_start: ArrayLike) -> FloatArray:
        """The pull on each UAV.

        Parameters
        ----------
        position, goal, path_start : array_like, shape (..., 2)
            ENU positions [m]; ``path_start`` is where the desired straight path begins
            (used by ``"path"``).

        Returns
        -------
        ndarray, shape (..., 2)

        Examples
        --------
        >>> Attraction().force([0.0, 0.0], [800.0, 0.0], [0.0, 0.0])
        array([1., 0.])
        """
        if self.attraction == "linear":
            return linear_attraction(position, goal, k_att=self.k_att)
        if self.attraction == "bounded":
            return bounded_attraction(
                position, goal, k_att=self.k_att, max_force=self.max_attraction
            )
        start = as_vectors(path_start, "path_start")
        offset = as_vectors(goal, "goal") - start
        line_course = np.arctan2(offset[..., 1], offset[..., 0])
        course = straight_line_course(
            position,
            start,
            line_course,
            course_at_infinity=self.course_at_infinity,
            k_path=self.k_path,
        )
        return self.max_attraction * stack(np.cos(course), np.sin(course))
