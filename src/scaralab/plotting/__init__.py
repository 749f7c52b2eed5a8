"""Figures for design reviews. The only place that imports matplotlib.

Each topic has its own module (``plotting.kinematics``, ``plotting.vibration``,
...); every public function takes a result object and an optional ``ax`` and
returns the :class:`matplotlib.figure.Figure`: a new one when ``ax`` is None,
else ``ax.figure`` with the drawing in ``ax`` (a figure of several panels draws
only its main panel into a single given ``ax``).

Figures are plain :class:`matplotlib.figure.Figure` objects, never pyplot
figures: importing scaralab or plotting a result selects no backend, registers
no figure with pyplot and leaves the caller's matplotlib state (a Jupyter or GUI
session's backend, pyplot's current figure) exactly as it was.  A Figure saves
itself with ``fig.savefig`` (matplotlib picks the canvas for the file format)
and is freed by the garbage collector like any object, so there is nothing to
close.  To show one in a GUI session, draw into pyplot axes:
``fig, ax = plt.subplots(); result.plot(ax=ax)``.

A result's ``plot`` (:class:`scaralab.outputs.plottable.Plottable`) calls the function registered for its
class with :func:`draws` (:mod:`scaralab.plotting.registry`); :func:`plotter_for` finds it.  The plotters
only draw: what a figure shows is computed by the library and carried by the result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from scaralab.plotting.registry import draws, plotter_for
from scaralab.plotting.render import figure_bytes

__all__ = ["draws", "plotter_for", "save_figure"]


def save_figure(fig: Any, path_stem: Any, formats: tuple[str, ...] = ("png", "svg")) -> list[Any]:
    """Save a figure in several formats next to each other.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to save.
    path_stem : str or os.PathLike
        Path without suffix; each format replaces or adds the suffix
        (``path_stem.png``, ``path_stem.svg``).
    formats : tuple of str
        File formats matplotlib knows (``"png"`` at 130 dpi, ``"svg"``, ``"pdf"``...).

    Returns
    -------
    list of pathlib.Path
        The paths written, in the order of ``formats``.
    """
    stem = Path(path_stem)
    written = []
    for fmt in formats:
        p = stem.with_suffix(f".{fmt}")
        p.write_bytes(figure_bytes(fig, fmt, 130 if fmt == "png" else None))  # a PNG drawn once
        written.append(p)
    return written
