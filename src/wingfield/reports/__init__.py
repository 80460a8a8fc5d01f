"""Applications on top of the library: the reports wingfield writes.

- :mod:`~wingfield.reports.reproduction`: ``wingfield reproduce``, the paper's figures and
  the claims table of ``docs/reproduction.md``;
- :mod:`~wingfield.reports.comparisons`: flying scenarios under variants of the law, and
  the figures the report quotes;
- :mod:`~wingfield.reports.sensitivity`: the gain sensitivity grid (``k_rep0`` against
  ``b``);
- :mod:`~wingfield.reports.campaign`: ``wingfield report``, the Markdown report of a
  campaign folder.
"""
