"""What a study computes for each variant, vectorised over a block of variants and the poses.

Each evaluation names its outputs (name, unit, extra dimensions).  A block of variants is
evaluated at once: the mass matrices of all variants at all elbow angles are assembled by
:mod:`scaralab.models.flexible_joint` from stacked lumped inertias, and their eigenvalues are
solved together (:func:`scaralab.vibration.eigen.eigh_batched`: the closed form for 2 DOF), so a
task does variants x poses of vectorised work.

Evaluations
-----------
``modes``
    ``first_frequency_hz`` (the lowest first elastic frequency over the poses: the worst pose of
    the grid), ``first_frequency_max_hz``, ``first_frequency_spread`` ((max - min) / min over the
    poses) — :func:`scaralab.vibration.pose_maps.pose_frequencies_hz`.
``worst_pose``
    ``worst_q2_deg`` (the grid pose of the lowest first frequency; the grid resolution bounds it)
    and ``natural_frequencies_hz`` (every mode there, dimension ``mode``).
``tip_compliance``
    ``tip_compliance_max_m_per_n``: the largest principal static tool-point compliance over the
    poses (:func:`scaralab.vibration.tip_response.pose_tip_compliance`), and its inverse
    ``tip_stiffness_min_n_per_m``.
``resonance``
    ``resonance_margin``: the smallest relative distance of an elastic natural frequency, at any
    pose, from the excitation band [f_lo, f_hi] and its harmonics h = 1..H, |f - h f_e| / f over
    f_e in the band (0 inside it; the separation margin of :mod:`scaralab.vibration.resonance`),
    and ``resonance_ok`` (margin >= the band, default ±20 %).

Every variant also gets ``reach_m`` (a + b), ``moving_mass_kg`` (links, quill, tool, payload) and
``valid`` (False where the combination of values makes no valid robot; its outputs are NaN).

``cycle_time``: the shortest unshaped standard cycle within the drives' limits
(:func:`scaralab.control.cycle_time.cycle_time`, a simulation search per variant on the coarser grid
:data:`STUDY_CYCLE_GRID`; NaN and not feasible where the variant has no motor data or no feasible cycle).
Coming: ``settled_residual`` (residual vibration after a move) and ``residual_map`` (statistics of the
residual over the workspace); a study file naming them is refused with that message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError, ScaraError
from scaralab.models import flexible_joint as fj
from scaralab.models.rigid_arm import lumped_arm, LumpedArm
from scaralab.studies.variables import variant_robots
from scaralab.vibration.eigen import eigh_batched, natural_frequencies_hz
from scaralab.vibration.pose_maps import rigid_body_modes
from scaralab.vibration.tip_response import pose_tip_compliance

__all__ = ["EVALUATIONS", "COMING_EVALUATIONS", "STUDY_CYCLE_GRID", "STUDY_CYCLE_REFINE_STEPS", "ALWAYS", "check_evaluations", "output_names", "EvalSettings",
           "evaluate_values", "evaluate_robots"]

#: Outputs of every study: name -> (unit, extra dimensions).
ALWAYS = {"valid": ("1", ()), "reach_m": ("m", ()), "moving_mass_kg": ("kg", ())}

#: Evaluation name -> its outputs, name -> (unit, extra dimensions).
EVALUATIONS = {
    "modes": {"first_frequency_hz": ("Hz", ()), "first_frequency_max_hz": ("Hz", ()),
              "first_frequency_spread": ("1", ())},
    "worst_pose": {"worst_q2_deg": ("deg", ()), "natural_frequencies_hz": ("Hz", ("mode",))},
    "tip_compliance": {"tip_compliance_max_m_per_n": ("m/N", ()), "tip_stiffness_min_n_per_m": ("N/m", ())},
    "resonance": {"resonance_margin": ("1", ()), "resonance_ok": ("1", ())},
    "cycle_time": {"cycle_time_s": ("s", ()), "cycle_time_feasible": ("1", ())},
}

#: the cycle-time search of a study: a coarser grid than ``scaralab cycle-time`` (each variant is a simulation
#: search; its resolution is a few per cent of the acceleration override)
STUDY_CYCLE_GRID = (0.1, 0.25, 0.5, 0.8, 1.2)
STUDY_CYCLE_REFINE_STEPS = 3

#: Evaluations of the issue whose analyses are not in scaralab yet.
COMING_EVALUATIONS = ("settled_residual", "residual_map")


def check_evaluations(names: tuple) -> tuple:
    """``names`` if every one is an evaluation, else a :class:`ConfigError` naming ``evaluations.list``.

    Parameters
    ----------
    names : tuple of str
        Evaluation names from the study file.

    Returns
    -------
    tuple of str

    Raises
    ------
    ConfigError
        For an unknown, not yet available or repeated evaluation.
    """
    for n in names:
        if n in COMING_EVALUATIONS:
            raise ConfigError(f"evaluations.list: {n!r} is not available yet (coming: {', '.join(COMING_EVALUATIONS)}; "
                              f"available: {', '.join(EVALUATIONS)})")
        if n not in EVALUATIONS:
            raise ConfigError(f"evaluations.list: unknown evaluation {n!r} (available: {', '.join(EVALUATIONS)})")
    if len(set(names)) != len(names):
        raise ConfigError("evaluations.list: an evaluation is named twice")
    return tuple(names)


def output_names(evaluations: tuple, model: str) -> dict:
    """Every output of the evaluations: name -> (unit, extra dimensions).

    Parameters
    ----------
    evaluations : tuple of str
        Evaluation names (:func:`check_evaluations`).
    model : str
        The study's model (the outputs do not depend on it at present).

    Returns
    -------
    dict
        Output name -> (unit, tuple of extra dimension names), the outputs every
        study has included.
    """
    out = dict(ALWAYS)
    for e in evaluations:
        out.update(EVALUATIONS[e])
    return out


def n_modes(model: str) -> int:
    """Modes of the model (2 or 4).

    Parameters
    ----------
    model : str
        ``"flexible-joint"`` (2 modes), else the 4-DOF model (4 modes).

    Returns
    -------
    int
    """
    return 2 if model == "flexible-joint" else 4


@dataclass(frozen=True)
class EvalSettings:
    """Everything a task needs besides its block of values (sent once to every worker).

    Attributes
    ----------
    robot : Scara
        The base robot.
    paths : tuple of str
        Variable paths, the columns of the values.
    model : str
    q2 : ndarray, shape (P,)
        Elbow angles [rad].
    evaluations : tuple of str
    excitation_hz : (float, float) or None
    harmonics : int
    band : float
    """

    robot: Any
    paths: tuple
    model: str
    q2: np.ndarray
    evaluations: tuple
    excitation_hz: tuple | None
    harmonics: int
    band: float

    @classmethod
    def from_spec(cls, spec: Any) -> "EvalSettings":
        """The settings of a :class:`~scaralab.studies.spec.StudySpec`.

        Parameters
        ----------
        spec : StudySpec
            A validated study.

        Returns
        -------
        EvalSettings
        """
        return cls(spec.robot, tuple(v.path for v in spec.variables), spec.model, np.asarray(spec.q2),
                   spec.evaluations, spec.excitation_hz, spec.harmonics, spec.band)


def _stacked_matrices(robots: list, q2: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """M (V, P, n, n) and K (V, 1, n, n) of checked variants (:func:`fj.check_robot`; one library call per variant for K)."""
    arms = [lumped_arm(r) for r in robots]
    fields = {f: np.array([getattr(a, f) for a in arms])[:, None] for f in ("a", "j1", "m2", "s2", "j2")}
    arm = LumpedArm(**fields)
    q2b = np.broadcast_to(q2, (len(robots), q2.size))
    build = fj.matrices_2dof if model == "flexible-joint" else fj.matrices_4dof
    m = build(robots[0], q2b, arm)[0]
    per = [build(r, 0.0) for r in robots]
    k = np.stack([p[1] for p in per])[:, None]
    if model != "flexible-joint":  # the motor block of each variant (rotor inertia, gear ratio)
        m = m.copy()
        m[..., 2:, 2:] = np.stack([p[0][2:, 2:] for p in per])[:, None]
    return m, k


def _resonance_margin(f: np.ndarray, band_hz: tuple, harmonics: int) -> np.ndarray:
    """Smallest |f - h f_e| / f over f_e in the band, harmonics h and the trailing axes; f shape (V, ...)."""
    lo, hi = band_hz
    h = np.arange(1, harmonics + 1, dtype=float)
    ff = f[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.maximum(np.maximum(h * lo - ff, ff - h * hi), 0.0) / ff
    return d.reshape(d.shape[0], -1).min(axis=1)


def evaluate_robots(settings: EvalSettings, robots: list) -> dict:
    """Outputs of every evaluation for a list of variants (``None`` = invalid variant).

    Parameters
    ----------
    settings : EvalSettings
    robots : list of Scara or None, length V

    Returns
    -------
    dict
        Output name -> ndarray with leading axis V (NaN / False for invalid variants).
    """
    v = len(robots)
    names = output_names(settings.evaluations, settings.model)
    nm = n_modes(settings.model)
    out: dict[str, np.ndarray] = {}
    for name, (_, dims) in names.items():
        shape = (v,) + tuple(nm for _ in dims)
        out[name] = (np.zeros(shape, dtype=bool) if name in ("valid", "resonance_ok", "cycle_time_feasible")
                     else np.full(shape, np.nan))
    ok = [i for i, r in enumerate(robots) if r is not None]
    # a variant whose mass matrix would be singular is invalid as well

    good = []
    for i in ok:
        try:
            fj.check_robot(robots[i])
        except ScaraError:
            continue
        good.append(i)
    if not good:
        return out
    rs = [robots[i] for i in good]
    idx = np.array(good)
    out["valid"][idx] = True
    out["reach_m"][idx] = [r.reach for r in rs]
    out["moving_mass_kg"][idx] = [r.link1.mass + r.link2.mass + r.tip_mass for r in rs]
    need_modes = any(e in settings.evaluations for e in ("modes", "worst_pose", "resonance"))
    if need_modes:
        q2 = np.asarray(settings.q2, dtype=float)
        m, k = _stacked_matrices(rs, q2, settings.model)
        lam, _ = eigh_batched(k, m, vectors=False)
        f = natural_frequencies_hz(lam)  # (V, P, n)
        rigid = np.array([rigid_body_modes(r, settings.model) for r in rs])
        f1 = np.take_along_axis(f, rigid[:, None, None], axis=2)[..., 0]  # (V, P) first elastic mode
        worst = np.argmin(f1, axis=1)
        lo = f1[np.arange(len(rs)), worst]
        hi = f1.max(axis=1)
        if "modes" in settings.evaluations:
            out["first_frequency_hz"][idx] = lo
            out["first_frequency_max_hz"][idx] = hi
            with np.errstate(divide="ignore", invalid="ignore"):
                out["first_frequency_spread"][idx] = (hi - lo) / lo
        if "worst_pose" in settings.evaluations:
            out["worst_q2_deg"][idx] = np.degrees(q2[worst])
            out["natural_frequencies_hz"][idx] = f[np.arange(len(rs)), worst]
        if "resonance" in settings.evaluations:
            elastic = np.arange(f.shape[-1])[None, :] >= rigid[:, None]  # (V, n)
            fe = np.where(elastic[:, None, :], f, np.inf)
            margin = _resonance_margin(fe, settings.excitation_hz, settings.harmonics)
            out["resonance_margin"][idx] = margin
            out["resonance_ok"][idx] = margin >= settings.band
    if "cycle_time" in settings.evaluations:
        from scaralab.control.cycle_time import cycle_time  # local: heavy (ruckig)

        for j, r in zip(idx, rs):
            try:  # the unshaped standard cycle, continuous duty, default band
                res = cycle_time(r, grid=STUDY_CYCLE_GRID, refine_steps=STUDY_CYCLE_REFINE_STEPS)
            except ScaraError:  # no motor data, the cycle does not fit the arm: no cycle time
                continue
            out["cycle_time_feasible"][j] = res.settled
            out["cycle_time_s"][j] = res.cycle_time_s
    if "tip_compliance" in settings.evaluations:
        q2 = np.asarray(settings.q2, dtype=float)
        for j, r in zip(idx, rs):
            try:
                g = pose_tip_compliance(r, 0.0, q2, settings.model)
            except ScaraError:  # a free motor (kp = 0): infinite compliance
                out["tip_compliance_max_m_per_n"][j] = math.inf
                out["tip_stiffness_min_n_per_m"][j] = 0.0
                continue
            gmax = float(g.principal.max())
            out["tip_compliance_max_m_per_n"][j] = gmax
            out["tip_stiffness_min_n_per_m"][j] = 1.0 / gmax if gmax > 0 else math.inf
    return out


def evaluate_values(settings: EvalSettings, values: np.ndarray) -> dict:
    """Outputs for a block of variable values, shape (V, d) (the task function of a study).

    Parameters
    ----------
    settings : EvalSettings
        Base robot, variable paths, model, poses and evaluations.
    values : ndarray, shape (V, d)
        Variable values [SI] per variant, columns in ``settings.paths`` order.

    Returns
    -------
    dict
        Output name -> ndarray with leading axis V, plus ``"_invalid"``: the reasons of the invalid
        variants (a list of str).
    """
    robots, reasons = variant_robots(settings.robot, settings.paths, np.asarray(values, dtype=float))
    out = evaluate_robots(settings, robots)
    out["_invalid"] = reasons
    return out
