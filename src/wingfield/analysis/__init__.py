"""Measurements behind the reproduction report: comparisons of guidance variants by scenario."""
