"""The benchmark figures' layout: one panel a scene, two panels a row."""

from __future__ import annotations

__all__ = ["scene_panels"]


def scene_panels(names, panel_height: float):
    """``(figure, axes)``: a constrained-layout figure 13 in wide with a panel for each of
    ``names`` (in order, two a row, ``panel_height`` in high), the spare panel of an odd count
    hidden; ``axes`` holds the visible panels only."""
    from matplotlib.figure import Figure

    n_rows = (len(names) + 1) // 2
    fig = Figure(figsize=(13, panel_height * n_rows), layout="constrained")
    axes = fig.subplots(n_rows, 2, squeeze=False).ravel()
    for ax in axes[len(names) :]:
        ax.set_visible(False)
    return fig, axes[: len(names)]
