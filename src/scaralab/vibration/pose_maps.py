"""Pose-dependent modal analysis of the flexible-joint SCARA arm, vectorised over poses.

In the horizontal plane the mass matrix depends on the elbow angle only, and only
through cos q2 (:mod:`scaralab.models.rigid_arm`): the natural frequencies are functions
of q2 (and of the payload), equal on the elbow-down and elbow-up branches of the
same tool point, and independent of q1.  This module gives

* :func:`frequencies_vs_q2` — frequencies, damping ratios and MAC-tracked mode
  shapes over a range of q2 (a Campbell-like diagram with optional excitation
  lines), and the worst-case (lowest-frequency) elbow angle;
* :func:`first_frequency_map` — the first natural frequency over an X-Y grid of
  the reachable workspace (through inverse kinematics, either or both branches)
  and its worst point;
* :func:`frequencies_vs_payload` — frequencies against payload mass;
* :func:`worst_pose` — the lowest first frequency over the q2 range, refined by
  a bounded scalar minimisation.

Everything is computed from batched matrices by :mod:`scaralab.models.eigen`
(closed form for 2 DOF, batched Cholesky + ``eigh`` for 4 DOF), without Python
loops over poses.  The flexible-link models (:mod:`scaralab.models.flexible_link`)
are batched the same way: their M(q2) is a fixed quadratic in (cos q2, sin q2) on
one mesh converged at q2 = 0, 90, 180 deg, with the quill at z = 0 (its shortest
free length); poses go in blocks sized to the number of coordinates.  Tip-point quantities (tool-point mode shapes, compliance and
FRF) are in :mod:`scaralab.vibration.tip_response`.

Why one module: its four analyses (the q2 sweep, the worst pose, the X-Y map, the payload sweep) are one
job, the modes as a function of the pose, and all run on its batched pose systems (:func:`pose_matrices`,
:func:`pose_frequencies_hz` and the blocking of poses); about half of its lines are the numpydoc of the
results.  The pose systems are the only seam, and every analysis here and its callers would import both
halves of it.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (28)-(30)
   (the eigenproblem), conclusions 1-2 (parameter studies, resonance).
"""

from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaralab.models import rigid_arm as dynamics

from scaralab.models import flexible_joint as fj

from scaralab.kinematics import closed_form as kinematics
from scaralab.errors import ConfigError
from scaralab.kernels.modal import frequencies_2dof
from scaralab.models.eigen import eigh_batched, modal_damping_ratios, natural_frequencies_hz, track_modes
from scaralab.outputs import html_table
from scaralab.outputs.serialize import frozen_arrays
from scaralab.models.flexible_link import pose_model
from scaralab.outputs.plottable import Plottable

__all__ = [
    "POSE_MODELS",
    "check_pose_model",
    "check_branch",
    "pose_matrices",
    "pose_tip_matrix",
    "pose_frequencies_hz",
    "PoseSweepResult",
    "frequencies_vs_q2",
    "WorstPose",
    "worst_pose",
    "rigid_body_modes",
    "ModalMapResult",
    "first_frequency_map",
    "PayloadStudyResult",
    "frequencies_vs_payload",
]

POSE_MODELS = ("flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof")
_FLEX_LINK = ("flexible-link", "flexible-link-4dof")


_BRANCH_CHOICES = ("elbow-down", "elbow-up", "both")


def check_pose_model(model: str) -> str:
    """``model`` if it is pose-dependent, else a :class:`ConfigError` naming ``--model``.

    Parameters
    ----------
    model : str
        Model name; one of :data:`POSE_MODELS` passes.

    Returns
    -------
    str
        ``model`` unchanged.

    Raises
    ------
    ConfigError
        For a model without pose dependence (``paper``, ``pendulum``) or an unknown name.
    """
    if model not in POSE_MODELS:
        raise ConfigError(f"model: pose-dependent modal analysis needs one of {', '.join(POSE_MODELS)} (got {model!r})")
    return model


def check_branch(branch: str) -> str:
    """``branch`` if it is one of :data:`_BRANCH_CHOICES`, else a :class:`ConfigError` naming ``--branch``.

    Parameters
    ----------
    branch : str
        Inverse-kinematics branch name.

    Returns
    -------
    str
        ``branch`` unchanged.

    Raises
    ------
    ConfigError
        For any other name.
    """
    if branch not in _BRANCH_CHOICES:
        raise ConfigError(f"branch: must be one of {', '.join(_BRANCH_CHOICES)} (got {branch!r})")
    return branch


def _check_z(model: str, z: float) -> float:
    """The quill position z [m]: only the flexible-link models use it (their quill bends below link 2)."""
    z = float(z)
    if z != 0.0 and model not in _FLEX_LINK:
        raise ConfigError(f"z: only the flexible-link models use the quill position (got z = {z:g} m with {model!r})")
    return z


def _dof_names(model: str, robot: Any = None, z: float = 0.0) -> tuple[str, ...]:
    if model in _FLEX_LINK:
        return pose_model(robot, model, z)[0].dof_names
    return fj.DOF_NAMES_2 if model == "flexible-joint" else fj.DOF_NAMES_4


def pose_tip_matrix(robot: Any, q1: Any, q2: Any, model: str = "flexible-joint", *, z: float = 0.0) -> np.ndarray:
    """Tool-point deflection per coordinate [m per unit] of a pose model at poses (q1, q2) [rad], shape (..., 2, n).

    The Jacobian (zero-padded for the motor coordinates) for the flexible-joint models; for the
    flexible-link models (quill position ``z`` [m]) it includes the bending of the links and the quill.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths [m]; for the flexible-link models the bending data).
    q1, q2 : float or array_like [rad], shape (...)
        Joint angles (shoulder, elbow), broadcast together.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The pose model.
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    ndarray, shape (..., 2, n)
        Tool-point displacement (x, y) [m] per unit of each coordinate.

    Raises
    ------
    ConfigError
        For a model that is not pose-dependent, or a non-zero ``z`` with a flexible-joint model.
    """
    check_pose_model(model)
    z = _check_z(model, z)
    if model in _FLEX_LINK:
        return pose_model(robot, model, z)[0].tip_matrix(q1, q2)
    return fj.tip_matrix(robot, q1, q2, 2 if model == "flexible-joint" else 4)


def pose_matrices(
    robot: Any, q2: Any, model: str = "flexible-joint", arm: Any = None, *, z: float = 0.0
) -> tuple[np.ndarray, ...]:
    """Batched (M, K, C) of a flexible-joint model at elbow angles ``q2`` [rad].

    Parameters
    ----------
    robot : Scara
        The robot (link inertias, joint stiffness and damping, drives).
    q2 : float or array_like [rad], shape (...)
        Elbow angles.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF) or two-inertia drives with a PD servo (4 DOF); rigid or flexible links.
    arm : scaralab.models.rigid_arm.LumpedArm, optional
        Lumped link constants to use instead of the robot's (fields may be arrays
        broadcasting with ``q2``, e.g. a payload study).
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    M : ndarray [kg m^2], shape (..., n, n)
        Mass matrix at each pose (``q2.shape + (n, n)``).
    K : ndarray [N m/rad], shape (n, n)
        Stiffness matrix (pose-independent).
    C : ndarray [N m s/rad], shape (n, n)
        Damping matrix (pose-independent).

    Raises
    ------
    ConfigError
        For a model without pose dependence (the paper's and the pendulum models),
        or a robot the model cannot be built for.
    """
    check_pose_model(model)
    z = _check_z(model, z)
    fj.check_robot(robot)
    if model in _FLEX_LINK:
        if arm is not None:
            raise ConfigError(
                f"model: payload studies with a lumped-arm override need a flexible-joint model (got {model!r})"
            )

        flex = pose_model(robot, model, z)[0]
        return flex.mass_matrix(q2), flex.stiffness_matrix, flex.damping_matrix
    build = fj.matrices_2dof if model == "flexible-joint" else fj.matrices_4dof
    return build(robot, q2, arm)


def pose_frequencies_hz(
    robot: Any, q2: Any, model: str = "flexible-joint", arm: Any = None, *, z: float = 0.0
) -> np.ndarray:
    """Ascending natural frequencies [Hz] at elbow angles ``q2`` [rad] (eq. (28) at each pose).

    The 2-DOF flexible-joint map (without ``arm``) is one compiled pass over the poses
    (:mod:`scaralab.kernels.modal`: M(q2), the closed-form eigenvalues of :func:`eig2`
    and the frequencies per pose, written straight into the result); the other models go in blocks
    of up to 65536 poses through :func:`~scaralab.models.eigen.eigh_batched`.

    Parameters
    ----------
    robot : Scara
        The robot.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The pose-dependent model.
    arm : scaralab.models.rigid_arm.LumpedArm, optional
        Lumped link constants instead of the robot's (see :func:`pose_matrices`).
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    ndarray [Hz], shape ``q2.shape + (n,)``
        The natural frequencies at each pose, ascending.

    Raises
    ------
    ConfigError
        For a model without pose dependence.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> pose_frequencies_hz(Scara.paper(), [0.0, math.pi / 2]).round(3)
    array([[ 2.939, 19.575],
           [ 3.81 ,  9.978]])
    """
    q2 = np.asarray(q2, dtype=float)
    if model == "flexible-joint" and arm is None:
        return _frequencies_2dof(robot, q2)
    block = _block(robot, model, _check_z(model, z))
    if arm is not None or q2.size <= block:
        m, k, _ = pose_matrices(robot, q2, model, arm, z=z)
        lam, _ = eigh_batched(k, m, vectors=False)
        return natural_frequencies_hz(lam)
    # large maps in blocks: the eigen temporaries stay bounded (and in cache)
    flat = q2.ravel()
    out = None
    for lo in range(0, flat.size, block):
        m, k, _ = pose_matrices(robot, flat[lo : lo + block], model, z=z)
        lam, _ = eigh_batched(k, m, vectors=False)
        if out is None:
            out = np.empty(flat.shape + lam.shape[-1:])
        out[lo : lo + block] = natural_frequencies_hz(lam)
    return out.reshape(q2.shape + out.shape[-1:])


def _frequencies_2dof(robot: Any, q2: np.ndarray) -> np.ndarray:
    """The 2-DOF flexible-joint frequencies [Hz], shape ``q2.shape + (2,)``, by the fused loop."""
    fj.check_robot(robot)
    arm = dynamics.lumped_arm(robot)
    k = fj.joint_matrices(robot)[0]
    # the constants of rigid_arm.mass_matrix, in its order of operations
    scalars = (
        float(arm.j1 + arm.j2 + arm.m2 * arm.a**2),
        float(arm.j2),
        float(arm.a * arm.s2),
        float(k[0, 0]),
        float(k[0, 1]),
        float(k[1, 1]),
    )
    return frequencies_2dof(q2, scalars)


def _block(robot: Any, model: str, z: float = 0.0) -> int:
    """Poses per block: :data:`_BLOCK` for the small models, fewer for many coordinates (about 32 MB of M)."""
    if model not in _FLEX_LINK:
        return _BLOCK

    n = pose_model(robot, model, z)[0].n
    return max(16, min(_BLOCK, (1 << 22) // (n * n)))


_BLOCK = 1 << 16  # poses per block of pose_frequencies_hz


def _q2_range(robot: Any) -> tuple[float, float]:
    """The elbow range swept [rad]: the q2 joint range, at most one turn from its lower limit (the
    modes depend on q2 modulo a turn, so a multi-turn range such as [-360, 360] deg adds nothing)."""
    lo, hi = robot.limits.q2
    return lo, min(hi, lo + 2.0 * math.pi)


def _savetxt(table: np.ndarray, **kw: Any) -> str:
    """``table`` as CSV text through :func:`numpy.savetxt` (``header``, ``fmt``; no comment prefix)."""
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", comments="", **kw)
    return buf.getvalue()


@dataclass(frozen=True)
@frozen_arrays
class PoseSweepResult(Plottable):
    """Modes against the elbow angle (a Campbell-like diagram).

    Attributes
    ----------
    q2 : ndarray, shape (N,)
        Elbow angles [rad].
    natural_frequencies_hz : ndarray, shape (N, n)
        Column l is the tracked mode l (labels = ascending order at q2[0]) when
        ``tracked``, else the ascending order at each pose.
    sorted_frequencies_hz : ndarray, shape (N, n)
        Ascending frequencies at each pose.
    mode_shapes : ndarray, shape (N, n, n)
        Mass-normalised shapes (columns) in the order of ``natural_frequencies_hz``.
    damping_ratios : ndarray, shape (N, n)
        Modal damping ratios (light-damping approximation; zeros without damping).
    order : ndarray of int, shape (N, n)
        Ascending index of each tracked label at each pose.
    tip_shapes : ndarray, shape (N, 2, n)
        Tool-point motion (x, y) of each mass-normalised shape, J(q1, q2) phi [m], at ``q1``.
    q1 : float
        Shoulder angle used for the tip shapes [rad] (frequencies do not depend on it).
    dof_names : tuple of str
        Names of the coordinates (rows of the mode shapes).
    model : str
        Model name.
    tracked : bool
        Whether the columns follow MAC-tracked modes (else ascending order).
    excitation_hz : tuple of float
        Excitation frequencies drawn as horizontal lines (resonance check).
    """

    q2: np.ndarray
    natural_frequencies_hz: np.ndarray
    sorted_frequencies_hz: np.ndarray
    mode_shapes: np.ndarray
    damping_ratios: np.ndarray
    order: np.ndarray
    tip_shapes: np.ndarray
    q1: float
    dof_names: tuple[str, ...]
    model: str
    tracked: bool = True
    excitation_hz: tuple[float, ...] = field(default=())

    @property
    def natural_frequencies(self) -> np.ndarray:
        """Natural frequencies ωn [rad/s], shape (N, n), in the order of ``natural_frequencies_hz``."""
        return 2.0 * np.pi * self.natural_frequencies_hz

    @property
    def freq_hz(self) -> np.ndarray:
        """The same in Hz (``natural_frequencies_hz``), the name :class:`~scaralab.vibration.modal.ModalResult` uses."""
        return self.natural_frequencies_hz

    @property
    def first_elastic(self) -> int:
        """Column of ``sorted_frequencies_hz`` of the lowest elastic mode: the leading rigid-body
        modes (<= 1e-6 of the highest frequency at every pose, e.g. free motors) are skipped."""
        f = self.sorted_frequencies_hz
        rigid = np.all(f <= 1e-6 * f.max(), axis=0)
        return int(np.argmin(rigid)) if not rigid.all() else 0

    @property
    def worst_index(self) -> int:
        """Index of the pose with the lowest first elastic frequency."""
        return int(np.argmin(self.sorted_frequencies_hz[:, self.first_elastic]))

    def to_csv(self) -> str:
        """The frequencies over the elbow angle as CSV text: ``q2_deg, mode1_hz, ...``, one line per pose.

        Returns
        -------
        str
            Values to 10 significant digits.
        """
        f = self.natural_frequencies_hz
        header = "q2_deg," + ",".join(f"mode{j + 1}_hz" for j in range(f.shape[1]))
        return _savetxt(np.column_stack([np.degrees(self.q2), f]), header=header, fmt="%.10g")

    def _repr_html_(self) -> str:
        """Notebook view: the frequencies at each elbow angle (:func:`scaralab.outputs.html_table`)."""
        n = self.natural_frequencies_hz.shape[1]
        label = "tracked mode" if self.tracked else "mode (ascending)"
        rows = [[float(np.degrees(q)), *map(float, f)] for q, f in zip(self.q2, self.natural_frequencies_hz)]
        return html_table(
            ["q2 [deg]", *[f"f{j + 1} [Hz]" for j in range(n)]],
            rows,
            f"Natural frequencies of {self.model} against the elbow angle (columns: {label})",
        )

    def to_dict(self) -> dict:
        """JSON-ready data with unit-suffixed keys.

        Returns
        -------
        dict
            Angles [deg], frequencies [Hz], damping ratios, tip mode shapes [m] and the worst pose.
        """
        i = self.worst_index
        return {
            "model": self.model,
            "dof_names": list(self.dof_names),
            "q2_deg": np.degrees(self.q2),
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "sorted_frequencies_hz": self.sorted_frequencies_hz,
            "damping_ratios": self.damping_ratios,
            "tracked": self.tracked,
            "mode_order": self.order,
            "q1_deg": math.degrees(self.q1),
            "mode_shapes_layout": "mode-major per pose: tip_mode_shapes_m[s][j] is mode j+1 at pose s, as (x, y) [m]",
            "tip_mode_shapes_m": np.swapaxes(self.tip_shapes, -1, -2),
            "excitation_hz": list(self.excitation_hz),
            "worst_q2_deg": math.degrees(float(self.q2[i])),
            "worst_frequency_hz": float(self.sorted_frequencies_hz[i, self.first_elastic]),
        }


def frequencies_vs_q2(
    robot: Any,
    model: str = "flexible-joint",
    q2: Any = None,
    *,
    n: int = 181,
    track: bool = True,
    excitation_hz: Any = (),
    q1: float = 0.0,
    z: float = 0.0,
) -> PoseSweepResult:
    """Natural frequencies, damping ratios and mode shapes against the elbow angle.

    Parameters
    ----------
    robot : Scara
        The robot.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The pose-dependent model.
    q2 : array_like, optional
        Elbow angles [rad], shape (N,), in path order; default ``n`` points over the
        joint limits of q2.
    n : int
        Number of elbow angles when ``q2`` is not given, >= 2.
    track : bool
        Relabel the modes by MAC so each curve follows one mode shape
        (:func:`scaralab.models.eigen.track_modes`); else ascending order.
    excitation_hz : sequence of float
        Excitation frequencies [Hz] for the diagram (e.g. a cycle rate and its harmonics).
    q1 : float
        Shoulder angle [rad] for the tool-point mode shapes.
    z : float
        Quill position [m] of the flexible-link models (free length -z; 0 for the others).

    Returns
    -------
    PoseSweepResult
        Frequencies [Hz], damping ratios, mode shapes and tool-point shapes [m], one row per angle.

    Raises
    ------
    ConfigError
        For fewer than 2 angles, non-finite angles, an excitation frequency <= 0,
        or a model without pose dependence.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> res = frequencies_vs_q2(Scara.paper(), n=5)
    >>> res.natural_frequencies_hz.shape
    (5, 2)
    """
    if q2 is None:
        if int(n) < 2:
            raise ConfigError(f"n: need at least 2 elbow angles (got {n})")
        lo, hi = _q2_range(robot)
        q2 = np.linspace(lo, hi, int(n))
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    if q2.ndim != 1 or not np.all(np.isfinite(q2)):
        raise ConfigError("q2: must be a finite 1-D array of elbow angles [rad]")
    exc = tuple(float(f) for f in np.atleast_1d(np.asarray(excitation_hz, dtype=float)))
    if any(not (math.isfinite(f) and f > 0) for f in exc):
        raise ConfigError(f"excitation_hz: must be finite and > 0 Hz (got {list(exc)})")
    m, k, c = pose_matrices(robot, q2, model, z=z)
    lam, phi = eigh_batched(k, m)
    order = np.broadcast_to(np.arange(lam.shape[-1]), lam.shape).copy()
    sorted_f = natural_frequencies_hz(lam)
    if track:
        lam, phi, order = track_modes(lam, phi)
    if not math.isfinite(float(q1)):
        raise ConfigError(f"q1: must be finite (got {q1})")
    tip = pose_tip_matrix(robot, float(q1), q2, model, z=z) @ phi
    return PoseSweepResult(
        q2=q2,
        natural_frequencies_hz=natural_frequencies_hz(lam),
        sorted_frequencies_hz=sorted_f,
        mode_shapes=phi,
        damping_ratios=modal_damping_ratios(phi, c, lam),
        order=order,
        tip_shapes=tip,
        q1=float(q1),
        dof_names=_dof_names(model, robot, z),
        model=model,
        tracked=track,
        excitation_hz=exc,
    )


@dataclass(frozen=True)
@frozen_arrays
class WorstPose:
    """The lowest first natural frequency over the elbow range.

    Attributes
    ----------
    q2 : float
        Elbow angle [rad] (the frequency is even in q2; the sign is that of the branch searched).
    frequency_hz : float
        First natural frequency there [Hz].
    natural_frequencies_hz : ndarray, shape (n,)
        All frequencies there [Hz].
    model : str
        Model name.
    """

    q2: float
    frequency_hz: float
    natural_frequencies_hz: np.ndarray
    model: str

    def _repr_html_(self) -> str:
        """Notebook view: the worst pose and its frequencies (:func:`scaralab.outputs.html_table`)."""
        return html_table(
            ["q2 [deg]", "first frequency [Hz]", "all frequencies [Hz]"],
            [
                [
                    math.degrees(self.q2),
                    float(self.frequency_hz),
                    ", ".join(f"{v:.5g}" for v in self.natural_frequencies_hz),
                ]
            ],
            f"Lowest first natural frequency of {self.model} over the elbow range",
        )

    def to_dict(self) -> dict:
        """JSON-ready data.

        Returns
        -------
        dict
            ``model``, ``q2_deg``, ``frequency_hz`` and ``natural_frequencies_hz``.
        """
        return {
            "model": self.model,
            "q2_deg": math.degrees(self.q2),
            "frequency_hz": self.frequency_hz,
            "natural_frequencies_hz": self.natural_frequencies_hz,
        }


def rigid_body_modes(robot: Any, model: str) -> int:
    """Number of rigid-body (0 Hz) modes of a flexible-joint model.

    One per free motor (``drives.kp`` = 0) in the 4-DOF model, none with the
    motors held (2 DOF, k > 0).

    Parameters
    ----------
    robot : Scara
        The robot (``drives.kp`` [N m/rad]).
    model : str
        Model name.

    Returns
    -------
    int
        The number of leading 0 Hz modes.
    """
    if model in ("flexible-joint-4dof", "flexible-link-4dof"):
        return int(sum(1 for kp in robot.drives.kp if kp == 0.0))
    return 0


def worst_pose(robot: Any, model: str = "flexible-joint", n: int = 361, *, z: float = 0.0) -> WorstPose:
    """The elbow angle of lowest first natural frequency within the q2 limits.

    "First" is the lowest *elastic* frequency: rigid-body modes of free motors
    (:func:`rigid_body_modes`) are 0 Hz at every pose and are skipped.

    A grid of ``n`` angles brackets the minimum, then a bounded Brent
    minimisation (``scipy.optimize.minimize_scalar``) refines it between the
    neighbours of the best grid point.

    Parameters
    ----------
    robot : Scara
        The robot (``limits.q2`` [rad] bounds the search).
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The pose-dependent model.
    n : int
        Grid points of the bracketing search (at least 3 are used).
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    WorstPose
        The elbow angle [rad] and the frequencies there [Hz].

    Raises
    ------
    ConfigError
        For a model without pose dependence.
    """
    from scipy.optimize import minimize_scalar  # local: heavy (scipy.optimize)

    lo, hi = _q2_range(robot)
    grid = np.linspace(lo, hi, max(int(n), 3))
    r = rigid_body_modes(robot, model)
    f1 = pose_frequencies_hz(robot, grid, model, z=z)[:, r]
    i = int(np.argmin(f1))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    best_q, best_f = float(grid[i]), float(f1[i])
    if b > a:
        res = minimize_scalar(
            lambda q: float(pose_frequencies_hz(robot, q, model, z=z)[r]),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-10},
        )
        if res.fun < best_f:
            best_q, best_f = float(res.x), float(res.fun)
    return WorstPose(
        q2=best_q,
        frequency_hz=best_f,
        natural_frequencies_hz=pose_frequencies_hz(robot, best_q, model, z=z),
        model=model,
    )


@dataclass(frozen=True)
@frozen_arrays
class ModalMapResult(Plottable):
    """First natural frequency over an X-Y grid of tool points.

    Attributes
    ----------
    x, y : ndarray, shapes (nx,), (ny,)
        Grid axes [m].
    first_frequency_hz : ndarray, shape (nb, ny, nx)
        Per branch (``branches``); NaN where the point is unreachable or outside the limits.
    branches : tuple of str
        The inverse-kinematics branches mapped (``"elbow-down"``, ``"elbow-up"``).
    worst_x, worst_y, worst_q1, worst_q2, worst_frequency_hz : float
        The lowest first frequency over all branches and its pose [m, rad, Hz].
    worst_branch : str
        The branch of that pose.
    model : str
        Model name.
    """

    x: np.ndarray
    y: np.ndarray
    first_frequency_hz: np.ndarray
    branches: tuple[str, ...]
    worst_x: float
    worst_y: float
    worst_q1: float
    worst_q2: float
    worst_branch: str
    worst_frequency_hz: float
    model: str

    @property
    def combined_hz(self) -> np.ndarray:
        """Lowest first frequency over the branches at each point, shape (ny, nx) (NaN if none reaches)."""
        f = self.first_frequency_hz
        valid = np.isfinite(f)
        out = np.where(valid, f, np.inf).min(axis=0)
        return np.where(valid.any(axis=0), out, np.nan)

    def to_csv(self) -> str:
        """The reachable points of the map as CSV text: branch index, x [m], y [m], first frequency [Hz].

        Returns
        -------
        str
            Header ``branch_index(<branch>|<branch>),x_m,y_m,first_frequency_hz``; unreachable points left out.
        """
        xx, yy = np.meshgrid(self.x, self.y)
        rows = []
        for b, _ in enumerate(self.branches):
            ok = np.isfinite(self.first_frequency_hz[b])
            rows.append(np.column_stack([np.full(ok.sum(), b), xx[ok], yy[ok], self.first_frequency_hz[b][ok]]))
        return _savetxt(
            np.vstack(rows),
            fmt=["%d", "%.10g", "%.10g", "%.10g"],
            header="branch_index(" + "|".join(self.branches) + "),x_m,y_m,first_frequency_hz",
        )

    def _repr_html_(self) -> str:
        """Notebook view: the first frequency's range per branch and the worst pose (:func:`scaralab.outputs.html_table`)."""
        rows = []
        for b, f in zip(self.branches, self.first_frequency_hz):
            ok = f[np.isfinite(f)]
            rows.append([b, int(ok.size), float(ok.min()) if ok.size else None, float(ok.max()) if ok.size else None])
        return html_table(
            ["branch", "reachable points", "lowest first frequency [Hz]", "highest first frequency [Hz]"],
            rows,
            f"First natural frequency of {self.model} over a {self.x.size} x {self.y.size} grid; "
            f"worst {self.worst_frequency_hz:.4g} Hz at x = {self.worst_x:.4g} m, y = {self.worst_y:.4g} m "
            f"({self.worst_branch}, q2 = {math.degrees(self.worst_q2):.4g} deg)",
        )

    def to_dict(self) -> dict:
        """JSON-ready data (NaN become null).

        Returns
        -------
        dict
            Grid axes [m], branches, first frequency [Hz] per branch and the worst pose [m, deg, Hz].
        """
        return {
            "model": self.model,
            "x_m": self.x,
            "y_m": self.y,
            "branches": list(self.branches),
            "first_frequency_hz": self.first_frequency_hz,
            "worst_pose": {
                "x_m": self.worst_x,
                "y_m": self.worst_y,
                "q1_deg": math.degrees(self.worst_q1),
                "q2_deg": math.degrees(self.worst_q2),
                "branch": self.worst_branch,
                "frequency_hz": self.worst_frequency_hz,
            },
        }


_BRANCHES = {"elbow-down": ("elbow-down",), "elbow-up": ("elbow-up",), "both": ("elbow-down", "elbow-up")}


def first_frequency_map(
    robot: Any,
    model: str = "flexible-joint",
    n: int = 101,
    *,
    x: Any = None,
    y: Any = None,
    branch: str = "both",
    z: float = 0.0,
) -> ModalMapResult:
    """Map of the first natural frequency over the reachable workspace.

    "First" is the lowest elastic frequency (rigid-body modes of free motors,
    :func:`rigid_body_modes`, are skipped).

    Parameters
    ----------
    robot : Scara
        The robot (reach [m], joint limits [rad]).
    model : {"flexible-joint", "flexible-joint-4dof"}
        The pose-dependent model.
    n : int
        Grid points per axis over [-reach, reach] when ``x``/``y`` are not given.
    x, y : array_like, optional
        Grid axes [m] (1-D).
    branch : {"elbow-down", "elbow-up", "both"}
        Inverse-kinematics branch(es); joint limits are honoured per branch.
    z : float
        Quill position [m] of the flexible-link models (free length -z; 0 for the others).

    Returns
    -------
    ModalMapResult
        First frequency [Hz], shape (nb, ny, nx), and the worst point.

    Raises
    ------
    ConfigError
        For an unknown branch, a bad grid, or no reachable point.
    """
    check_branch(branch)
    reach = robot.reach
    if x is None or y is None:
        if int(n) < 2:
            raise ConfigError(f"grid: need at least 2 points per axis (got {n})")
        x = np.linspace(-reach, reach, int(n)) if x is None else x
        y = np.linspace(-reach, reach, int(n)) if y is None else y
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ConfigError("x, y: grid axes must be finite 1-D arrays [m]")
    xx, yy = np.meshgrid(x, y)
    names = _BRANCHES[branch]
    sols = [kinematics.inverse(robot, xx, yy, b, raise_on_invalid=False) for b in names]  # one per branch
    q1 = np.stack([s.q1 for s in sols])
    q2 = np.stack([s.q2 for s in sols])
    valid = np.isfinite(q2)
    f1 = np.full(q2.shape, np.nan)
    if valid.any():
        f1[valid] = pose_frequencies_hz(robot, q2[valid], model, z=z)[:, rigid_body_modes(robot, model)]
    else:
        raise ConfigError("x, y: no grid point is reachable within the joint limits")
    idx = np.unravel_index(np.nanargmin(f1), f1.shape)
    return ModalMapResult(
        x=x,
        y=y,
        first_frequency_hz=f1,
        branches=names,
        worst_x=float(xx[idx[1:]]),
        worst_y=float(yy[idx[1:]]),
        worst_q1=float(q1[idx]),
        worst_q2=float(q2[idx]),
        worst_branch=names[idx[0]],
        worst_frequency_hz=float(f1[idx]),
        model=model,
    )


@dataclass(frozen=True)
@frozen_arrays
class PayloadStudyResult(Plottable):
    """Natural frequencies against payload mass at a few elbow angles.

    Attributes
    ----------
    payload_mass : ndarray, shape (P,)
        Payload mass [kg] (inertia and offset as in the robot).
    q2 : ndarray, shape (Q,)
        Elbow angles [rad].
    natural_frequencies_hz : ndarray, shape (P, Q, n)
        Ascending frequencies [Hz].
    model : str
        Model name.
    """

    payload_mass: np.ndarray
    q2: np.ndarray
    natural_frequencies_hz: np.ndarray
    model: str

    def _repr_html_(self) -> str:
        """Notebook view: the first frequency per payload mass and elbow angle (:func:`scaralab.outputs.html_table`)."""
        rows = [[float(m), *map(float, self.natural_frequencies_hz[i, :, 0])] for i, m in enumerate(self.payload_mass)]
        return html_table(
            ["payload mass [kg]", *[f"f1 at q2 = {np.degrees(q):.4g} deg [Hz]" for q in self.q2]],
            rows,
            f"First natural frequency of {self.model} against the payload",
        )

    def to_dict(self) -> dict:
        """JSON-ready data.

        Returns
        -------
        dict
            ``payload_mass_kg``, ``q2_deg`` and ``natural_frequencies_hz``, shape (P, Q, n).
        """
        return {
            "model": self.model,
            "payload_mass_kg": self.payload_mass,
            "q2_deg": np.degrees(self.q2),
            "natural_frequencies_hz": self.natural_frequencies_hz,
        }


def frequencies_vs_payload(
    robot: Any, masses: Any, q2: Any = (0.0, math.pi / 2), model: str = "flexible-joint"
) -> PayloadStudyResult:
    """Natural frequencies for each payload mass [kg] at each elbow angle [rad].

    The payload enters the lumped link-2 constants linearly: with r = b + e (its
    distance from joint 2), m2' += m, s2 += m r, J2 += m r^2; all masses at once
    through a :class:`~scaralab.models.rigid_arm.LumpedArm` with array fields.

    Parameters
    ----------
    robot : Scara
        The robot (payload inertia and offset [m] are kept; its mass is replaced).
    masses : array_like [kg], shape (P,)
        Payload masses, finite and >= 0.
    q2 : array_like [rad], shape (Q,)
        Elbow angles.
    model : {"flexible-joint", "flexible-joint-4dof"}
        The pose-dependent model.

    Returns
    -------
    PayloadStudyResult
        Frequencies [Hz], shape (P, Q, n).

    Raises
    ------
    ConfigError
        For a negative or non-finite mass, non-finite angles, or a model without
        pose dependence.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> frequencies_vs_payload(Scara.paper(), [0.0, 1.0], [0.0]).natural_frequencies_hz.shape
    (2, 1, 2)
    """
    masses = np.atleast_1d(np.asarray(masses, dtype=float))
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    if masses.ndim != 1 or not np.all(np.isfinite(masses)) or np.any(masses < 0):
        raise ConfigError(f"payload masses: must be finite and >= 0 kg (got {masses.tolist()})")
    if q2.ndim != 1 or not np.all(np.isfinite(q2)):
        raise ConfigError("q2: must be a finite 1-D array [rad]")
    arm = dynamics.lumped_arm(robot)
    r = robot.link2.length + robot.payload.offset
    dm = (masses - robot.payload.mass)[:, None]
    arms = dataclasses.replace(arm, m2=arm.m2 + dm, s2=arm.s2 + dm * r, j2=arm.j2 + dm * r * r)
    qq = np.broadcast_to(q2[None, :], (masses.size, q2.size))
    return PayloadStudyResult(
        payload_mass=masses, q2=q2, natural_frequencies_hz=pose_frequencies_hz(robot, qq, model, arm=arms), model=model
    )
