"""How a result reaches its figure: the one ``plot`` every drawable result inherits.

A result class that can be drawn derives from :class:`Plottable`; the function that draws it lives in
:mod:`scaralab.plotting`, which registers it for the class (:func:`scaralab.plotting.registry.draws`).
``result.plot(ax=None, **options)`` looks the plotter up when it is called, importing the plotting package by
name at that moment, so no module below plotting imports it (plotting draws the results; the results do not
know how) and importing a numeric wing never loads matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["Plottable", "PLOTTING"]

#: the package that registers the plotters (imported by name when a result is drawn: it is a layer above)
PLOTTING = "scaralab.plotting"


class Plottable:
    """Mixin of the results that can be drawn: ``plot`` calls the plotter registered for the result's type.

    The plotter's keywords (a ``kind`` of figure, a ``quantity``, overlays...) are those of the function
    :func:`scaralab.plotting.plotter_for` returns for the class; its docstring describes them.
    """

    __slots__ = ()

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw this result with the plotter :mod:`scaralab.plotting` registers for its type.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw into (a figure of several panels draws its main panel into a single ``ax``);
            None: a new figure.
        **options
            Keywords of the registered plotter (``plotter_for(type(result))``; e.g. ``kind`` of a
            trajectory, ``quantity`` of a kinematics comparison).

        Returns
        -------
        matplotlib.figure.Figure
            A new figure (unknown to pyplot), or ``ax.figure``.

        Raises
        ------
        ConfigError
            For an option value the plotter does not know (an unknown ``kind``).
        """
        plotter = importlib.import_module(PLOTTING).plotter_for(type(self))
        return plotter(self, ax=ax, **options)
