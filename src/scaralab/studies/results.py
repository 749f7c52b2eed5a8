"""Study results: the xarray Dataset, constraints, the Pareto set, uncertainty statistics.

The Dataset has one dimension per grid variable (named after its path, e.g. ``link1.length``),
then ``sample`` for the variables with a distribution (their values are coordinates along it),
and ``mode`` for per-mode outputs.  Every output carries its unit in ``attrs["units"]``.
:func:`finish` adds ``feasible`` (valid and inside every constraint), ``pareto`` (feasible and
not dominated in the objectives) and, for a study with a ``[uq]`` table, the variables
``uq_mean``, ``uq_std``, ``uq_q05``, ``uq_q95`` (dimensions ``uq_method``, ``output``) and
``sobol_first``, ``sobol_total`` (with ``parameter``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scaralab.studies.uq import fit_pce, mc_statistics, saltelli_sobol
from scaralab.outputs import html_table
from scaralab.outputs.html import human_header
from scaralab.outputs.plottable import Plottable

__all__ = ["StudyResult", "pareto_mask", "finish"]


def pareto_mask(objectives: np.ndarray, senses: tuple, eligible: np.ndarray | None = None) -> np.ndarray:
    """Non-dominated rows of ``objectives`` (shape (N, k)) under ``senses`` ("min"/"max" per column).

    A row is dominated if another eligible row is at least as good in every objective and better
    in one.  Rows that are not ``eligible`` (or have a NaN) are never in the set.

    Parameters
    ----------
    objectives : ndarray, shape (N, k)
        Objective values per row (each column in its output's unit).
    senses : tuple of str
        ``"min"`` or ``"max"`` per column.
    eligible : ndarray of bool, shape (N,), optional
        Rows that may be in the set (e.g. the feasible ones); default all.

    Returns
    -------
    ndarray of bool, shape (N,)
        True for the non-dominated eligible rows.

    Examples
    --------
    >>> pareto_mask(np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [4.0, 1.0]]), ("min", "min")).tolist()
    [True, True, False, True]
    """
    f = np.asarray(objectives, dtype=float)
    f = f * np.array([1.0 if s == "min" else -1.0 for s in senses])
    ok = np.all(np.isfinite(f), axis=1)
    if eligible is not None:
        ok &= np.asarray(eligible, dtype=bool)
    out = np.zeros(f.shape[0], dtype=bool)
    idx = np.flatnonzero(ok)
    cand = f[idx]
    keep = np.ones(idx.size, dtype=bool)
    step = max(1, 2_000_000 // max(1, idx.size * f.shape[1]))
    for lo in range(0, idx.size, step):
        blk = cand[lo : lo + step]
        le = np.all(cand[None, :, :] <= blk[:, None, :], axis=2)
        lt = np.any(cand[None, :, :] < blk[:, None, :], axis=2)
        keep[lo : lo + step] = ~np.any(le & lt, axis=1)
    out[idx[keep]] = True
    return out


def _uq(spec: Any, ds: Any) -> dict:
    import xarray as xr  # local: heavy (xarray)

    methods, outputs = spec.uq["methods"], spec.uq["outputs"]
    params = [v.path for v in spec.sampled_variables]
    dists = [v.distribution for v in spec.sampled_variables]
    shape = (len(methods), len(outputs))
    stats = {k: np.full(shape, np.nan) for k in ("uq_mean", "uq_std", "uq_q05", "uq_q95")}
    sob = {
        k: np.full(shape + (len(params),), np.nan)
        for k in ("sobol_first", "sobol_total", "sobol_first_conf", "sobol_total_conf")
    }
    loo = np.full(len(outputs), np.nan)
    u = ds["sample_u"].values
    for j, o in enumerate(outputs):
        y = ds[o].values.astype(float)
        for i, m in enumerate(methods):
            if m == "mc":
                st = mc_statistics(y)
                stats["uq_mean"][i, j], stats["uq_std"][i, j] = st.mean, st.std
                stats["uq_q05"][i, j], stats["uq_q95"][i, j] = st.quantiles["q05"], st.quantiles["q95"]
            elif m == "pce":
                p = fit_pce(dists, u, y, spec.uq["order"])
                stats["uq_mean"][i, j], stats["uq_std"][i, j] = p.mean, p.std
                sob["sobol_first"][i, j], sob["sobol_total"][i, j] = p.sobol_first, p.sobol_total
                loo[j] = p.loo_error
            else:
                s = saltelli_sobol(y, len(params), seed=spec.sampling["seed"])
                sob["sobol_first"][i, j], sob["sobol_total"][i, j] = s.first, s.total
                sob["sobol_first_conf"][i, j], sob["sobol_total_conf"][i, j] = s.first_conf, s.total_conf
    units = {o: ds[o].attrs.get("units", "1") for o in outputs}
    out = {k: (("uq_method", "output"), v, {"units": "of the output (see output_units)"}) for k, v in stats.items()}
    out.update({k: (("uq_method", "output", "parameter"), v, {"units": "1"}) for k, v in sob.items()})
    out["pce_loo_error"] = (("output",), loo, {"units": "1", "long_name": "relative leave-one-out error of the PCE"})
    out["output_units"] = (("output",), np.array([units[o] for o in outputs]), {})
    return xr.Dataset(out, coords={"uq_method": list(methods), "output": list(outputs), "parameter": params})


def finish(spec: Any, ds: Any) -> Any:
    """``ds`` with ``feasible``, ``pareto`` and (for ``[uq]``) the uncertainty statistics.

    Parameters
    ----------
    spec : StudySpec
        The study (constraints, objectives, ``uq``).
    ds : xarray.Dataset
        The evaluated outputs with their ``valid`` mask.

    Returns
    -------
    xarray.Dataset
        A copy with ``feasible`` and ``pareto`` masks (and the UQ variables).
    """
    import xarray as xr  # local: heavy (xarray)

    valid = ds["valid"].values
    feasible = valid.copy()
    for out, kind, bound in spec.constraints:
        v = ds[out].values
        with np.errstate(invalid="ignore"):
            feasible &= (v >= bound) if kind == "min" else (v <= bound)
    ds = ds.copy()
    ds["feasible"] = (ds["valid"].dims, feasible, {"units": "1", "long_name": "valid and inside every constraint"})
    pareto = np.zeros_like(feasible)
    if spec.objectives:
        f = np.column_stack([ds[o].values.ravel() for o, _ in spec.objectives])
        pareto = pareto_mask(f, tuple(s for _, s in spec.objectives), feasible.ravel()).reshape(feasible.shape)
    ds["pareto"] = (
        ds["valid"].dims,
        pareto,
        {"units": "1", "long_name": "feasible and not dominated in the objectives"},
    )
    if spec.uq:
        ds = xr.merge([ds, _uq(spec, ds)], combine_attrs="override")
    return ds


@dataclass(frozen=True)
class StudyResult(Plottable):
    """A finished study.

    Attributes
    ----------
    dataset : xarray.Dataset
        See the module docstring.
    spec : StudySpec
    computed_blocks, skipped_blocks : int
        Blocks computed by this run, and blocks found finished in a resumed store.
    n_invalid : int
        Variants whose combination of values makes no valid robot (NaN outputs).
    invalid_examples : tuple of str
        The first reasons.
    store : Path or None

    See Also
    --------
    scaralab.plotting.studies.plot_study
        ``plot(ax=None, kind="effects", output=None, variable=None)``: main effects or Sobol indices.
    """

    dataset: Any
    spec: Any
    computed_blocks: int
    skipped_blocks: int
    n_invalid: int = 0
    invalid_examples: tuple = field(default=())
    store: Path | None = None

    def pareto_table(self, limit: int = 50) -> list[dict]:
        """The Pareto set: variable values and objective values of each member (at most ``limit``).

        Parameters
        ----------
        limit : int
            Most members listed.

        Returns
        -------
        list of dict
            Variable path and objective name -> value [SI / the output's unit]; a label variable (the
            shaper type) gives its label.
        """
        ds = self.dataset
        mask = ds["pareto"].values
        idx = np.argwhere(mask)[:limit]
        rows = []
        dims = ds["pareto"].dims
        for ix in idx:
            sel = dict(zip(dims, (int(i) for i in ix)))
            row = {}
            for v in self.spec.variables:
                value = ds[v.path].isel({d: sel[d] for d in ds[v.path].dims}).values
                row[v.path] = str(value) if v.labels else float(value)
            for o, _ in self.spec.objectives:
                row[o] = float(ds[o].values[tuple(ix)])
            rows.append(row)
        return rows

    def pareto_csv(self) -> str:
        """The whole Pareto set as CSV text (:meth:`pareto_table`): a header of variable paths and objectives,
        one row per member; numbers to 10 significant digits, labels as they are.

        Returns
        -------
        str
            Empty when the set is empty (no objectives, or no feasible variant).
        """
        rows = self.pareto_table(limit=self.spec.n_variants)
        if not rows:
            return ""
        keys = list(rows[0])
        cell = {k: (lambda x: x) if isinstance(rows[0][k], str) else (lambda x: f"{x:.10g}") for k in keys}
        return ",".join(keys) + "\n" + "".join(",".join(cell[k](r[k]) for k in keys) + "\n" for r in rows)

    def _repr_html_(self) -> str:
        """Notebook view: the Pareto set (:meth:`pareto_table`; :func:`scaralab.outputs.html_table`)."""
        rows = self.pareto_table()
        head = list(rows[0]) if rows else [v.path for v in self.spec.variables]
        return html_table(
            [human_header(h) for h in head],
            [[r[h] for h in head] for r in rows],
            f"Pareto set of the study: {len(rows)} members shown; {self.n_invalid} invalid variants",
        )

    def to_dict(self) -> dict:
        """JSON-ready summary: counts, the range of every numeric output, the Pareto set, the UQ statistics."""
        ds = self.dataset
        outs = {}
        for name, var in ds.data_vars.items():
            if var.dtype == bool or name == "sample_u" or "uq_method" in var.dims or var.dims == ("output",):
                continue
            v = var.values.astype(float)
            fin = v[np.isfinite(v)]
            outs[name] = {
                "units": var.attrs.get("units", "1"),
                "min": float(fin.min()) if fin.size else None,
                "max": float(fin.max()) if fin.size else None,
            }
        d = {
            "study": self.spec.name,
            "model": self.spec.model,
            "robot": self.spec.robot_source,
            "dims": {k: int(n) for k, n in ds["valid"].sizes.items()},
            "variants": self.spec.n_variants,
            "poses_per_variant": int(self.spec.q2.size),
            "blocks_computed": self.computed_blocks,
            "blocks_skipped": self.skipped_blocks,
            "invalid_variants": self.n_invalid,
            "invalid_examples": list(self.invalid_examples),
            "feasible_variants": int(ds["feasible"].values.sum()),
            "pareto_variants": int(ds["pareto"].values.sum()),
            "outputs": outs,
            "objectives": [{"output": o, "sense": s} for o, s in self.spec.objectives],
            "constraints": [{"output": o, kind: b} for o, kind, b in self.spec.constraints],
            "pareto": self.pareto_table(),
            "notes": list(self.spec.notes),
            "store": str(self.store) if self.store else None,
        }
        if "uq_mean" in ds:
            uq = {}
            for o in ds["output"].values.tolist():
                entry = {"units": str(ds["output_units"].sel(output=o).values)}
                for m in ds["uq_method"].values.tolist():
                    s = {
                        k: float(ds[k].sel(uq_method=m, output=o).values)
                        for k in ("uq_mean", "uq_std", "uq_q05", "uq_q95")
                    }
                    s = {k[3:]: (v if math.isfinite(v) else None) for k, v in s.items()}
                    for k in ("sobol_first", "sobol_total"):
                        vals = ds[k].sel(uq_method=m, output=o).values
                        if np.all(np.isfinite(vals)):
                            s[k] = dict(zip(ds["parameter"].values.tolist(), vals.tolist()))
                    entry[m] = s
                if "pce" in ds["uq_method"].values.tolist():
                    entry["pce_loo_error"] = float(ds["pce_loo_error"].sel(output=o).values)
                uq[o] = entry
            d["uq"] = uq
        return d

    def main_effect(self, output: str, variable: str, bins: int = 10) -> tuple[np.ndarray, np.ndarray]:
        """Mean of ``output`` at each value of ``variable`` over all other variables (NaN ignored).

        A sampled variable is binned into ``bins`` quantile bins (bin centres returned).

        Parameters
        ----------
        output : str
            An output of the study (its first mode for a per-mode output).
        variable : str
            A variable path of the study.
        bins : int
            Quantile bins of a sampled variable.

        Returns
        -------
        x : ndarray
            Variable values [SI].
        y : ndarray
            Mean output [unit of the output].
        """
        ds = self.dataset
        var = ds[output]
        if variable in ds.dims:
            other = [d for d in var.dims if d not in (variable, "mode")]
            y = var.mean(dim=other, skipna=True) if other else var
            if "mode" in y.dims:
                y = y.isel(mode=0)
            return ds[variable].values, np.asarray(y.values, dtype=float)
        x = ds[variable].values
        yy = var
        if "mode" in yy.dims:
            yy = yy.isel(mode=0)
        other = [d for d in yy.dims if d != "sample"]
        yy = yy.mean(dim=other, skipna=True) if other else yy
        edges = np.quantile(x, np.linspace(0, 1, bins + 1))
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        yv = np.asarray(yy.values, dtype=float)
        centres, means = [], []
        for b in range(bins):
            sel = (which == b) & np.isfinite(yv)
            if sel.any():
                centres.append(float(x[sel].mean()))
                means.append(float(yv[sel].mean()))
        return np.array(centres), np.array(means)

    def default_output(self) -> str:
        """The output the figures show: the first objective, else the first frequency, else reach."""
        if self.spec.objectives:
            return self.spec.objectives[0][0]
        for o in ("first_frequency_hz", "tip_compliance_max_m_per_n", "resonance_margin"):
            if o in self.dataset:
                return o
        return "reach_m"
