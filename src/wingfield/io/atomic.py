"""Atomic file writes (re-exported from :mod:`wingfield._atomic`, which every layer may use)."""

from wingfield._atomic import atomic_path, write_text_atomic

__all__ = ["atomic_path", "write_text_atomic"]
