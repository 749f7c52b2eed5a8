"""Figures for design reviews. The only place that imports matplotlib.

Each topic has its own module (``plotting.kinematics``, ``plotting.vibration``,
...); every public function takes a result object and an optional ``ax`` and
returns the :class:`matplotlib.figure.Figure`.  matplotlib is imported lazily
with the non-interactive Agg backend; nothing here calls ``plt.show()``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["pyplot", "new_axes", "save_figure", "figure_to_svg", "figure_to_png_base64"]


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def new_axes(ax: Any = None, *, nrows: int = 1, ncols: int = 1, figsize: tuple[float, float] = (6.4, 4.4), **kw: Any) -> tuple[Any, Any]:
    """Return ``(fig, ax)``: the figure of ``ax`` if given, else a new figure with a grid of axes."""
    if ax is not None:
        return ax.figure, ax
    plt = pyplot()
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, layout="constrained", **kw)
    return fig, axes


def save_figure(fig: Any, path_stem: Any, formats: tuple[str, ...] = ("png", "svg")) -> list[Any]:
    """Save ``fig`` as ``path_stem.png`` and ``path_stem.svg``; returns the paths written."""
    from pathlib import Path

    stem = Path(path_stem)
    written = []
    for fmt in formats:
        p = stem.with_suffix(f".{fmt}")
        fig.savefig(p, dpi=130 if fmt == "png" else None)
        written.append(p)
    return written


def figure_to_png_base64(fig: Any) -> str:
    """The figure as a base64 PNG (for embedding in the HTML report)."""
    import base64
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def figure_to_svg(fig: Any) -> str:
    """The figure as SVG text."""
    import io

    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    return buf.getvalue()


def close(fig: Any) -> None:
    """Release a figure's memory."""
    pyplot().close(fig)
