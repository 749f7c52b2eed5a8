"""Results as data: read-only arrays, the one CSV format, strict JSON.

:func:`frozen_arrays` (the results' arrays read-only once built), :func:`csv_text` and
:func:`csv_records` (every result table's ``to_csv()``), :func:`to_jsonable` and :func:`strict_dumps`
(every ``--json`` output and JSON data file: no NaN or Infinity, the values replaced listed under
:data:`_NON_FINITE_KEY`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["frozen_arrays", "csv_text", "csv_records", "to_jsonable", "strict_dumps"]


# -- strict JSON: what every --json output and JSON data file is written with ---------------------------------------
# JSON has no NaN or Infinity (Python's json writes the tokens NaN and Infinity, which a strict parser rejects):
# to_jsonable turns numpy values into plain Python, replaces every non-finite number by None and records where;
# strict_dumps writes the result with allow_nan=False and, when something was replaced, a top-level key
# non_finite listing the key paths (list indices collapsed to []), so that null is never silent.

#: Top-level key listing the key paths whose values were not finite (written as null).
_NON_FINITE_KEY = "non_finite"


def _freeze_arrays(result: Any) -> None:
    """Replace every ndarray field of a frozen dataclass by a read-only view (the caller's array stays writable).

    Arrays inside a tuple, list or dict field are frozen too (the container is rebuilt as it was).

    Parameters
    ----------
    result : dataclass instance
        A result; its fields are set with ``object.__setattr__`` (the dataclass is frozen).
    """
    import numpy as np  # local: heavy (numpy: this module is imported when the command line starts)

    def ro(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            if not v.flags.writeable:
                return v
            w = v.view()
            w.flags.writeable = False
            return w
        if type(v) in (tuple, list):
            items = [ro(x) for x in v]
            return items if isinstance(v, list) else tuple(items)
        if type(v) is dict:
            return {k: ro(x) for k, x in v.items()}
        return v

    for f in dataclasses.fields(result):
        v = getattr(result, f.name)
        w = ro(v)
        if w is not v:
            object.__setattr__(result, f.name, w)


def frozen_arrays(cls: type) -> type:
    """Class decorator (under ``@dataclass(frozen=True)``): the result's arrays are read-only once built.

    It adds :func:`_freeze_arrays` after the class's own ``__post_init__`` (if any), so ``@dataclass``
    generates an ``__init__`` that calls it.

    Parameters
    ----------
    cls : type
        The class, before ``@dataclass`` processes it.

    Returns
    -------
    type
        The same class.
    """
    own = cls.__dict__.get("__post_init__")

    def __post_init__(self: Any) -> None:
        if own is not None:
            own(self)
        _freeze_arrays(self)

    __post_init__.__doc__ = (own.__doc__ if own is not None and own.__doc__ else "") + " The arrays are then frozen."
    cls.__post_init__ = __post_init__
    return cls


def csv_text(header: list, rows: Any) -> str:
    """A table as CSV text: the header line, then one line per row; floats to 10 significant digits.

    The one CSV format of the result tables (``to_csv()``): a float is written ``f"{v:.10g}"``, anything
    else (an int, a label) as ``str(v)``.

    Parameters
    ----------
    header : list of str
        Column names (with units).
    rows : iterable of sequence
        The rows, each as long as ``header``.

    Returns
    -------
    str
        Lines joined by newlines, with a final newline.
    """
    lines = [",".join(header)] + [",".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in r) for r in rows]
    return "\n".join(lines) + "\n"


def csv_records(records: list[dict]) -> str:
    """Records (dicts with the same keys) as CSV text: the keys of the first as the header, values as ``str(v)``.

    Parameters
    ----------
    records : list of dict
        One dict per row, keys unit-suffixed (``x_m``, ``q1_deg``).

    Returns
    -------
    str
        The header line and one line per record, with a final newline.
    """
    keys = list(records[0])
    return ",".join(keys) + "\n" + "".join(",".join(str(r[k]) for k in keys) + "\n" for r in records)


def to_jsonable(obj: Any, path: str = "", found: list[str] | None = None) -> Any:
    """Plain-Python copy of ``obj`` with every non-finite float replaced by ``None``.

    Parameters
    ----------
    obj : Any
        Nested dicts, lists, tuples, numpy arrays and scalars, paths, strings.
    path : str
        Key path of ``obj`` (used in ``found``).
    found : list of str, optional
        Receives the key path of every replaced value (each path once).

    Returns
    -------
    Any
        An object ``json.dumps(..., allow_nan=False)`` accepts.
    """
    import numpy as np  # local: heavy (numpy: this module is imported when the command line starts)

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v, f"{path}.{k}" if path else str(k), found) for k, v in obj.items()}
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "biuf":
        if obj.dtype.kind == "f":
            ok = np.isfinite(obj)
            if not ok.all():
                child = path + "[]" * obj.ndim
                if found is not None and child not in found:
                    found.append(child)
                out = obj.astype(object)
                out[~ok] = None
                return out.tolist()
        return obj.tolist()
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, (list, tuple)):
        child = f"{path}[]"
        if all(type(v) is float for v in obj):  # the common flat list of numbers: one pass
            if all(map(math.isfinite, obj)):
                return list(obj)
        return [to_jsonable(v, child, found) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if math.isfinite(v):
            return v
        if found is not None and path not in found:
            found.append(path)
        return None
    if isinstance(obj, (complex, np.complexfloating)):
        return to_jsonable([obj.real, obj.imag], path, found)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def strict_dumps(data: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``data`` (no NaN/Infinity; replaced values listed under ``non_finite``).

    Parameters
    ----------
    data : Any
        Usually a dict of results (unit-suffixed keys).
    indent : int or None
        As for :func:`json.dumps`.

    Returns
    -------
    str
    """
    found: list[str] = []
    plain = to_jsonable(data, "", found)
    if found and isinstance(plain, dict):
        plain[_NON_FINITE_KEY] = sorted(set(found) | set(plain.get(_NON_FINITE_KEY) or []))
    return json.dumps(plain, indent=indent, allow_nan=False)
