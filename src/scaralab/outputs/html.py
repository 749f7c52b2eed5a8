"""Rich tables for notebooks: every result's ``_repr_html_`` table is built here.

:func:`html_table` (units in the headings, text left, numbers right), :func:`human_header` (a
unit-suffixed key as a heading) and :func:`csv_html` (a result's CSV text as a table).
"""

from __future__ import annotations

import csv
import html
import io
import numbers
from typing import Any, Iterable

__all__ = ["html_table", "human_header", "csv_html"]


# -- rich tables for notebooks: every result's _repr_html_ is built here ------------------------------------------


def html_table(
    header: list[str], rows: Iterable[Iterable[Any]], caption: str | None = None, digits: int = 6, max_rows: int = 40
) -> str:
    """An HTML table for a notebook (``_repr_html_``): units in the headers, text left, numbers right.

    A column's heading is aligned like its cells (right when every cell is a number).

    Every result that holds a table shows it through this one function, so the
    tables of :class:`~scaralab.vibration.modal.ModalResult`, the FRF matrix, the
    pose maps, the cycle time and the studies look alike.  Text is escaped; a
    number is printed with ``digits`` significant digits (a non-finite one as
    ``nan``/``inf``), a boolean as yes/no, ``None`` as an empty cell.

    Parameters
    ----------
    header : list of str
        Column headings with their units, e.g. ``"f [Hz]"``.
    rows : iterable of iterable
        One sequence of cell values per row, as long as ``header``.
    caption : str, optional
        The table's caption.
    digits : int
        Significant digits of numbers, >= 1.
    max_rows : int
        Longest table shown in full; a longer one shows its first and last ``max_rows // 2``
        rows around a row saying how many are left out (the data itself: ``to_csv``/``to_dict``).

    Returns
    -------
    str
        A ``<table>`` fragment with inline styles (no stylesheet needed).

    Examples
    --------
    >>> t = html_table(["mode", "f [Hz]"], [[1, 1.0 / 3.0]])
    >>> '<th style="text-align:right">f [Hz]</th>' in t, '<td style="text-align:right">0.333333</td>' in t
    (True, True)
    """

    def cell(v: Any) -> str:
        if v is None:
            return "<td></td>"
        if isinstance(v, (bool,)) or type(v).__name__ == "bool_":
            return f'<td style="text-align:left">{"yes" if v else "no"}</td>'
        if isinstance(v, numbers.Integral):
            return f'<td style="text-align:right">{int(v)}</td>'
        if isinstance(v, numbers.Real):
            return f'<td style="text-align:right">{float(v):.{digits}g}</td>'
        return f'<td style="text-align:left">{html.escape(str(v))}</td>'

    rows = [list(r) for r in rows]

    def numeric(j: int) -> bool:
        vals = [r[j] for r in rows if j < len(r) and r[j] is not None]
        return bool(vals) and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in vals)

    head = "".join(
        f'<th style="text-align:{"right" if numeric(j) else "left"}">{html.escape(str(h))}</th>'
        for j, h in enumerate(header)
    )
    lines = ["<tr>" + "".join(cell(v) for v in row) + "</tr>" for row in rows]
    if len(lines) > max_rows:
        half = max(max_rows // 2, 1)
        gap = (
            f'<tr><td colspan="{len(header)}" style="text-align:left">... {len(lines) - 2 * half} rows '
            "left out ...</td></tr>"
        )
        lines = lines[:half] + [gap] + lines[-half:]
    body = "".join(lines)
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f'<table class="scaralab">{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


_UNIT_SUFFIXES = (
    ("_n2_per_hz", "N²/Hz"),
    ("_m2_per_hz", "m²/Hz"),
    ("_rad2_per_hz", "rad²/Hz"),
    ("_m_per_n", "m/N"),
    ("_n_m_rad", "N m/rad"),
    ("_n_per_m", "N/m"),
    ("_percent", "%"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_m", "m"),
    ("_s", "s"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_kg", "kg"),
    ("_n_m", "N m"),
    ("_n", "N"),
)


def human_header(key: str) -> str:
    """A unit-suffixed key as a column heading: ``"freq_hz"`` -> ``"freq [Hz]"``, ``"x_m"`` -> ``"x [m]"``.

    Parameters
    ----------
    key : str
        A key or CSV column name ending in a unit suffix (``_hz``, ``_m``, ``_mm``, ``_s``, ``_deg``, ...).

    Returns
    -------
    str
        The name with underscores as spaces and the unit in brackets; a key without a known
        suffix comes back with its underscores as spaces.

    Examples
    --------
    >>> human_header("end_freq_hz"), human_header("residual_mm"), human_header("method")
    ('end freq [Hz]', 'residual [mm]', 'method')
    """
    for suffix, unit in _UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return f"{key[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return key.replace("_", " ")


def csv_html(text: str, caption: str | None = None, max_rows: int = 40) -> str:
    """:func:`html_table` of a result's CSV text (its ``to_csv()``), headings through :func:`human_header`.

    Parameters
    ----------
    text : str
        CSV with a header line; numeric cells become numbers (right-aligned).
    caption : str, optional
        The table's caption.
    max_rows : int
        As for :func:`html_table`.

    Returns
    -------
    str
        The ``<table>`` fragment.
    """
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return html_table([], [], caption)

    def value(v: str) -> Any:
        try:
            return int(v) if v.strip().lstrip("-").isdigit() else float(v)
        except ValueError:
            return v

    return html_table(
        [human_header(h) for h in rows[0]], [[value(v) for v in r] for r in rows[1:]], caption, max_rows=max_rows
    )
