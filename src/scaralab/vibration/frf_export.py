"""The complex FRF matrix of a model, and its export to the tools engineers already use.

:func:`frf_matrix` evaluates the receptance matrix of a
:class:`~scaralab.models.linear_system.LinearSystem` -- at the tool point,
H(w) = T (K - w^2 M + i w C)^-1 T^T [m/N] with rows and columns (x, y) (H_xx,
H_xy, H_yx, H_yy), or in joint space, (K - w^2 M + i w C)^-1 with one row and
column per coordinate -- and returns an :class:`FRFMatrix`, which writes:

* **CSV**: ``freq_hz`` and, per output/input pair, the real and imaginary parts
  (``form="real-imag"``) or the magnitude and phase (``form="magnitude-phase"``),
  the unit in every column name;
* **JSON**: the same numbers with units in the keys (strict JSON);
* **UFF 58** (``.uff``/``.unv``, written by ``pyuff``; binary 58b by default, every number in double
  precision, or ASCII 58 on request): one record per pair, the
  conventions of :mod:`scaralab.vibration.identify.measurement` (function type 4,
  displacement 8 over force 13, SI).  Tool point: node 1, directions 1 = +X,
  2 = +Y -- exactly what ``scaralab identify`` reads; joint space: node i for
  coordinate i, direction 6 (+RZ, rotation about the coordinate's axis) for an
  angle, 1 for a length.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Fig. 12 (the FRF).
.. [2] UFF dataset 58, "Function at nodal DOF" (SDRC/Siemens universal file format).
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.outputs import html_table, write_file
from scaralab.outputs.serialize import strict_dumps
from scaralab.models.eigen import eigh_batched, natural_frequencies_hz
from scaralab.vibration.frf import receptance
from scaralab.vibration.tip_response import tip_frf

__all__ = ["FRF_SPACES", "FRF_FORMS", "FRF_SUFFIXES", "FRFMatrix", "frf_matrix"]

#: Where the FRF matrix is taken: at the tool point (x, y) or between the model's coordinates.
FRF_SPACES = ("tool", "joint")
#: CSV column pairs: real and imaginary part, or magnitude and phase [deg].
FRF_FORMS = ("real-imag", "magnitude-phase")
#: File suffix -> format of :meth:`FRFMatrix.file_bytes`.
FRF_SUFFIXES = {".csv": "csv", ".json": "json", ".uff": "uff", ".unv": "uff"}
_UFF_FRF, _UFF_DISPLACEMENT, _UFF_FORCE, _UFF_FREQUENCY = 4, 8, 13, 18
_FORCE_OF = {"rad": "N m", "m": "N"}


def _unit_key(unit: str) -> str:
    """A unit as it goes into a key or column name: ``"rad/(N m)"`` -> ``"rad_per_n_m"``.

    Parameters
    ----------
    unit : str
        A unit of the form ``"A/B"`` or ``"A/(B C)"`` (or without a slash).

    Returns
    -------
    str
        Lower case, ``/`` as ``_per_``, spaces and brackets as ``_``.

    Examples
    --------
    >>> _unit_key("m/N"), _unit_key("rad/(N m)")
    ('m_per_n', 'rad_per_n_m')
    """
    s = unit.lower().replace("/", " per ").replace("(", " ").replace(")", " ")
    return "_".join(s.split())


@dataclass(frozen=True)
class FRFMatrix:
    """A complex FRF (receptance) matrix against frequency, with named, unit-carrying outputs and inputs.

    Attributes
    ----------
    freq_hz : ndarray, shape (F,)
        Frequencies [Hz], >= 0 and increasing.
    matrix : ndarray of complex, shape (F, p, r)
        H[f, i, j]: output i per unit input j at ``freq_hz[f]``, in ``units[i][j]``.
    outputs, inputs : tuple of str
        Names of the outputs (rows) and inputs (columns): ``("x", "y")`` at the tool
        point, the coordinate names (``dof_names``) in joint space.
    output_units, input_units : tuple of str
        Units of each output (``m``, ``rad``) and input (``N``, ``N m``).
    space : {"tool", "joint"}
        Where the matrix is taken (module docstring).
    natural_frequencies_hz : ndarray, shape (n,)
        Undamped natural frequencies of the system [Hz].
    name : str
        Name of the system.
    """

    freq_hz: np.ndarray
    matrix: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    output_units: tuple[str, ...]
    input_units: tuple[str, ...]
    space: str
    natural_frequencies_hz: np.ndarray
    name: str

    def unit(self, i: int, j: int) -> str:
        """Unit of H[:, i, j], e.g. ``"m/N"`` or ``"rad/(N m)"``.

        Parameters
        ----------
        i, j : int
            Output (row) and input (column) index.

        Returns
        -------
        str
        """
        den = self.input_units[j]
        return f"{self.output_units[i]}/({den})" if " " in den else f"{self.output_units[i]}/{den}"

    def pairs(self) -> list[tuple[int, int, str]]:
        """Every (output, input) index pair with its label ``H_<output>_<input>``, row-major.

        Returns
        -------
        list of (int, int, str)
            ``(i, j, "H_x_y")``: output i per input j.
        """
        return [(i, j, f"H_{o}_{r}") for i, o in enumerate(self.outputs) for j, r in enumerate(self.inputs)]

    def _finite(self) -> None:
        bad = ~np.isfinite(self.matrix)
        if bad.any():
            f = self.freq_hz[np.argwhere(bad)[0][0]]
            raise ConfigError(
                f"frf: infinite at {f:.6g} Hz (an undamped resonance or a rigid-body mode); "
                "add damping or choose other frequencies before exporting"
            )

    def table(self, form: str = "real-imag") -> tuple[list[str], np.ndarray]:
        """The CSV table: ``freq_hz`` then two columns per pair, unit in every name.

        Parameters
        ----------
        form : {"real-imag", "magnitude-phase"}
            ``H_x_y_re_m_per_n, H_x_y_im_m_per_n`` or ``H_x_y_mag_m_per_n, H_x_y_phase_deg``
            (phase in (-180, 180] deg, the argument of H).

        Returns
        -------
        header : list of str
        rows : ndarray, shape (F, 1 + 2 p r)

        Raises
        ------
        ConfigError
            For an unknown ``form``.
        """
        if form not in FRF_FORMS:
            raise ConfigError(f"form: must be one of {', '.join(FRF_FORMS)} (got {form!r})")
        header, cols = ["freq_hz"], [self.freq_hz]
        for i, j, label in self.pairs():
            h, u = self.matrix[:, i, j], _unit_key(self.unit(i, j))
            if form == "real-imag":
                header += [f"{label}_re_{u}", f"{label}_im_{u}"]
                cols += [h.real, h.imag]
            else:
                header += [f"{label}_mag_{u}", f"{label}_phase_deg"]
                cols += [np.abs(h), np.degrees(np.angle(h))]
        return header, np.column_stack(cols)

    def to_csv(self, form: str = "real-imag") -> str:
        """CSV text of :meth:`table` (every number with 17 significant digits, so it reads back exactly).

        Parameters
        ----------
        form : {"real-imag", "magnitude-phase"}
            The column pairs (see :meth:`table`).

        Returns
        -------
        str
            A header line and one line per frequency.

        Raises
        ------
        ConfigError
            For an unknown ``form`` or a non-finite value (an undamped resonance).
        """
        self._finite()
        header, rows = self.table(form)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        w.writerows([[repr(float(v)) for v in r] for r in rows])
        return buf.getvalue()

    def to_dict(self) -> dict:
        """JSON-ready FRF: per pair ``H_<out>_<in>_<unit>``: ``{"real": [...], "imag": [...]}``.

        Returns
        -------
        dict
            ``name``, ``space``, ``quantity`` (receptance), ``freq_hz``, the outputs and inputs with
            their units, ``natural_frequencies_hz`` and ``frf`` (one entry per pair, unit in the key).
        """
        frf = {}
        for i, j, label in self.pairs():
            h = self.matrix[:, i, j]
            frf[f"{label}_{_unit_key(self.unit(i, j))}"] = {
                "output": self.outputs[i],
                "input": self.inputs[j],
                "real": h.real.tolist(),
                "imag": h.imag.tolist(),
            }
        return {
            "name": self.name,
            "space": self.space,
            "quantity": "receptance",
            "freq_hz": self.freq_hz.tolist(),
            "outputs": list(self.outputs),
            "output_units": list(self.output_units),
            "inputs": list(self.inputs),
            "input_units": list(self.input_units),
            "natural_frequencies_hz": np.asarray(self.natural_frequencies_hz).tolist(),
            "frf": frf,
        }

    def to_json(self) -> str:
        """Strict JSON text of :meth:`to_dict` (a non-finite value is null and listed under ``non_finite``).

        Returns
        -------
        str
        """
        return strict_dumps(self.to_dict()) + "\n"

    def _uff_address(self, k: int, names: tuple[str, ...], units: tuple[str, ...]) -> tuple[int, int]:
        """(node, direction) of output/input k in UFF 58 (module docstring)."""
        if self.space == "tool":
            return 1, (1, 2)[k]
        return k + 1, 6 if units[k] in ("rad", "N m") else 1

    def uff_bytes(self, binary: bool = True) -> bytes:
        """The matrix as UFF 58 records, one per pair, written by pyuff.

        Tool point: node 1, directions 1 = +X, 2 = +Y, the records ``scaralab identify``
        reads.  Joint space: node i + 1 for coordinate i, direction 6 (rotation) for an
        angle, 1 for a length.  Displacement (8) over force (13), SI units, the
        frequencies given explicitly (uneven abscissa).

        Parameters
        ----------
        binary : bool
            Dataset 58b (the default): every frequency and value in double precision.
            False: ASCII 58, whose abscissa field holds 6 significant digits (values 12);
            refused when that rounding would merge or reorder frequencies (the refined
            grid around a resonance of :func:`scaralab.vibration.frf.frequency_grid`).

        Returns
        -------
        bytes
            The file content.

        Raises
        ------
        ConfigError
            For a non-finite value (an undamped resonance), or ASCII frequencies that
            6 significant digits cannot keep apart.
        """
        import pyuff  # local: heavy (pyuff)

        self._finite()
        if not binary:
            rounded = np.array([float(f"{v:13.5e}") for v in self.freq_hz])
            if np.any(np.diff(rounded) <= 0):
                raise ConfigError(
                    "binary: ASCII UFF 58 keeps 6 significant digits of each frequency, which merges "
                    "frequencies of this grid; write dataset 58b (binary=True)"
                )
        sets = []
        for i, j, label in self.pairs():
            rn, rd = self._uff_address(i, self.outputs, self.output_units)
            fn, fd = self._uff_address(j, self.inputs, self.input_units)
            sets.append(
                pyuff.prepare_58(
                    binary=int(binary),
                    func_type=_UFF_FRF,
                    rsp_node=rn,
                    rsp_dir=rd,
                    ref_node=fn,
                    ref_dir=fd,
                    data=np.asarray(self.matrix[:, i, j], dtype=complex),
                    x=np.asarray(self.freq_hz, dtype=float),
                    id1=f"scaralab {label} [{self.unit(i, j)}]"[:80],
                    id2=self.name[:80],
                    id4=f"{self.space} receptance, outputs {','.join(self.outputs)}"[:80],
                    rsp_ent_name=self.outputs[i][:10],
                    ref_ent_name=self.inputs[j][:10],
                    abscissa_spacing=0,
                    abscissa_spec_data_type=_UFF_FREQUENCY,
                    ordinate_spec_data_type=_UFF_DISPLACEMENT,
                    orddenom_spec_data_type=_UFF_FORCE,
                )
            )
        with tempfile.TemporaryDirectory(prefix="scaralab-uff-") as folder:
            path = os.path.join(folder, "frf.uff")
            with warnings.catch_warnings():
                # pyuff 2.5's binary 58b writer reopens the file in a local handle it never closes (the
                # handle is released, with a ResourceWarning, when that function returns); the content
                # is complete: the caller's handle writes the rest and is closed by pyuff
                warnings.simplefilter("ignore", ResourceWarning)
                pyuff.UFF(path).write_sets(sets, mode="add")
            with open(path, "rb") as fh:
                return fh.read()

    def file_bytes(self, suffix: str, form: str = "real-imag") -> bytes:
        """The file content for a suffix of :data:`FRF_SUFFIXES` (``.csv``, ``.json``, ``.uff``, ``.unv``).

        Parameters
        ----------
        suffix : str
            File suffix (case-insensitive), with its dot.
        form : {"real-imag", "magnitude-phase"}
            The CSV column pairs (ignored by JSON and UFF, which hold the complex values).

        Returns
        -------
        bytes

        Raises
        ------
        ConfigError
            For an unknown suffix or form, or a non-finite value.
        """
        kind = FRF_SUFFIXES.get(suffix.lower())
        if kind is None:
            raise ConfigError(f"path: unknown FRF file suffix {suffix!r} (use {', '.join(FRF_SUFFIXES)})")
        if form not in FRF_FORMS:
            raise ConfigError(f"form: must be one of {', '.join(FRF_FORMS)} (got {form!r})")
        if kind == "csv":
            return self.to_csv(form).encode("utf-8")
        if kind == "json":
            self._finite()
            return self.to_json().encode("utf-8")
        return self.uff_bytes()

    def write(self, path: str | Path, form: str = "real-imag") -> Path:
        """Write the FRF to ``path``, the format by its suffix, atomically and never over a file scaralab did not write.

        Parameters
        ----------
        path : str or Path
            ``.csv``, ``.json``, ``.uff`` or ``.unv``; its folder must exist.
        form : {"real-imag", "magnitude-phase"}
            The CSV column pairs.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ConfigError
            For an unknown suffix or form, or a non-finite value.
        OutputError
            If the folder is missing or ``path`` is a file scaralab did not write
            (:func:`scaralab.outputs.write_file`).
        """
        p = Path(path)
        return write_file(p, self.file_bytes(p.suffix, form), "path")

    def to_uff(self, path: str | Path) -> Path:
        """Write the UFF 58 file (:meth:`uff_bytes`) to ``path`` (see :meth:`write`).

        Parameters
        ----------
        path : str or Path
            The file (``.uff`` or ``.unv``); its folder must exist.

        Returns
        -------
        Path
        """
        return write_file(path, self.uff_bytes(), "path")

    def _repr_html_(self) -> str:
        """Notebook view: the pairs with their units and peak magnitudes (:func:`scaralab.outputs.html_table`)."""
        rows = []
        for i, j, label in self.pairs():
            mag = np.abs(self.matrix[:, i, j])
            k = int(np.nanargmax(np.where(np.isfinite(mag), mag, -1.0))) if mag.size else 0
            rows.append([label, self.unit(i, j), float(mag[k]), float(self.freq_hz[k]), float(mag[0])])
        return html_table(
            ["pair", "unit", "peak |H|", "at f [Hz]", "|H| at first f"],
            rows,
            f"FRF matrix ({self.space}) of {self.name}: {self.freq_hz.size} frequencies "
            f"{self.freq_hz[0]:.4g}-{self.freq_hz[-1]:.4g} Hz",
        )


def frf_matrix(system: Any, freq_hz: Any, space: str = "tool") -> FRFMatrix:
    """The receptance matrix of ``system`` at ``freq_hz``, at the tool point or in joint space.

    Tool point: H = T (K - w^2 M + i w C)^-1 T^T [m/N], outputs and inputs (x, y)
    (:func:`scaralab.vibration.tip_response.tip_frf`).  Joint space: the receptance
    (K - w^2 M + i w C)^-1 (:func:`scaralab.vibration.frf.receptance`), one row and
    column per coordinate, in [unit of q_i per unit generalized force Q_j]: rad/(N m)
    between angles, m/N between lengths.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2], K [N m/rad], C [N m s/rad] (and the tip matrix T [m/rad] for ``space="tool"``).
    freq_hz : array_like [Hz], shape (F,)
        Frequencies, finite, >= 0 and strictly increasing.
    space : {"tool", "joint"}
        Where the matrix is taken.

    Returns
    -------
    FRFMatrix
        H, shape (F, 2, 2) at the tool point, (F, n, n) in joint space.

    Raises
    ------
    ConfigError
        For an unknown space or frequencies that are not finite, >= 0 and increasing.
    InvalidSystemError
        For ``space="tool"`` on a system without a 2-row tip matrix.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions, build_system
    >>> s = build_system(Scara.paper(), "flexible-joint", ModelOptions(q2=1.0))
    >>> frf_matrix(s, [0.0, 1.0, 2.0]).matrix.shape, frf_matrix(s, [1.0], "joint").unit(0, 1)
    ((3, 2, 2), 'rad/(N m)')
    """
    if space not in FRF_SPACES:
        raise ConfigError(f"space: must be one of {', '.join(FRF_SPACES)} (got {space!r})")
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0) or np.any(np.diff(f) <= 0):
        raise ConfigError("freq_hz: frequencies must be finite, >= 0 Hz and strictly increasing")
    if space == "tool":
        if system.tip_matrix is None or system.tip_matrix.shape[0] != 2:
            raise InvalidSystemError(f"space: {system.name} has no tool point (tip_matrix); use space='joint'")
        t = tip_frf(system, f)
        h = np.array(t.receptance)
        outs, units, ins, iunits = ("x", "y"), ("m", "m"), ("x", "y"), ("N", "N")
        fn = t.natural_frequencies_hz
    else:
        with np.errstate(invalid="ignore"):
            h = np.array(receptance(system, 2.0 * np.pi * f))
        outs, units = tuple(system.dof_names), tuple(system.dof_units)
        ins, iunits = outs, tuple(_FORCE_OF.get(u, f"force on {u}") for u in units)
        lam, _ = eigh_batched(system.stiffness_matrix, system.mass_matrix, vectors=False)
        fn = natural_frequencies_hz(lam)
    for arr in (f, h):
        arr.setflags(write=False)
    return FRFMatrix(f, h, outs, ins, units, iunits, space, np.asarray(fn), system.name)
