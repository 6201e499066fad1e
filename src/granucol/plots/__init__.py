"""Figures (matplotlib, Agg backend); one module per topic.

Every module gets pyplot from :func:`pyplot`, so the non-interactive backend is chosen in
one place and plotting never needs a display.
"""

from __future__ import annotations

from typing import Any


def pyplot():
    """matplotlib.pyplot on the Agg backend (a Jupyter kernel keeps its own, to show figures)."""
    import sys

    import matplotlib

    if "ipykernel" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure(figsize: tuple[float, float] = (6.0, 4.2), **kwargs: Any):
    """A (figure, axes) pair with a constrained layout."""
    return pyplot().subplots(figsize=figsize, constrained_layout=True, **kwargs)
