"""Small array helpers shared by the field modules."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def as_vectors(value: ArrayLike, name: str) -> FloatArray:
    """Return ``value`` as a float64 array whose trailing axis has length 2.

    Raises
    ------
    ValueError
        If the trailing axis is not of length 2.
    """
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != 2:
        raise ValueError(f"{name} must have a trailing axis of length 2, got shape {array.shape}")
    return array


def norm(vectors: FloatArray) -> FloatArray:
    """Euclidean length over the trailing axis, without overflow for large components."""
    return np.hypot(vectors[..., 0], vectors[..., 1])


def stack(x: FloatArray, y: FloatArray) -> FloatArray:
    """Stack two arrays of equal shape into vectors ``(..., 2)``."""
    return np.stack(np.broadcast_arrays(x, y), axis=-1)
