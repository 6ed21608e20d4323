"""2D figures with matplotlib: curves, vectors in the plane, tables of numbers.

Each helper draws one figure and returns its ``Axes`` (the notebook shows the
figure when the cell ends).
"""

from __future__ import annotations

import numpy as np


def _axes(ax=None, figsize=(6, 3.5)):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def curves(x, ys, *, labels=None, xlabel="", ylabel="", title="", log=False, ax=None):
    """Several curves over the same x, one per column of ``ys``."""
    ax = _axes(ax)
    ys = np.asarray(ys)
    ys = ys[:, None] if ys.ndim == 1 else ys
    for i in range(ys.shape[1]):
        ax.plot(x, ys[:, i], label=None if labels is None else labels[i])
    if log:
        ax.set_yscale("log")
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    if labels is not None:
        ax.legend()
    ax.grid(alpha=0.3)
    return ax
