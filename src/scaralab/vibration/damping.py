"""Which damping an analysis uses: the one rule, shared by the library, the CLI and the report.

The rule (:data:`DAMPING_RULE`):

* a model with its own damping (the robot's ``[joints] damping``, the servo's
  ``[drives] kd`` in ``flexible-joint-4dof``) keeps it;
* an added damping option (a modal damping ratio or Rayleigh coefficients) is
  combined with a model's own damping only as the user says: ``mode="add"``
  (C = C_model + C_added) or ``mode="replace"`` (C = C_added); on a damped
  model without a mode it is refused; on an undamped model it is simply used;
* an analysis that needs damping (a stationary random response) on an
  undamped model without a damping option takes :data:`DEFAULT_DAMPING_RATIO`
  in every mode, and says so (``source = "default"``);
* an explicit zero (``damping_ratio=0``, ``rayleigh=(0, 0)``) is honoured.

The damping used travels with the system (``system.metadata["damping"]``),
so every result built from it reports it: :func:`damping_of`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.outputs.serialize import frozen_arrays
from scaralab.models.linear_system import modal_damping, rayleigh_damping

__all__ = [
    "DEFAULT_DAMPING_RATIO",
    "DAMPING_RULE",
    "DAMPING_SOURCES",
    "MODEL_DAMPING_TERMS",
    "Damping",
    "damping_of",
    "apply_damping",
    "robot_damping",
]

#: Modal damping ratio of every mode used when an analysis needs damping and neither the model
#: nor the user gives any (2 %, a common value for bolted steel structures with drive trains).
DEFAULT_DAMPING_RATIO = 0.02

#: How an added damping option combines with a model's own damping.
_DAMPING_MODES = ("add", "replace")

#: Where the damping of an analysis came from.
DAMPING_SOURCES = ("model", "modal", "rayleigh", "model+modal", "model+rayleigh", "default", "none")

#: The rule, in one sentence, for help texts, reports and JSON.
DAMPING_RULE = (
    "a model with its own damping (joints.damping, drives.kd) keeps it; --damping-ratio or --rayleigh "
    "on such a model needs --damping-mode add (C = C_model + C_added) or replace (C = C_added); on an "
    "undamped model the option is used as given (0 is honoured); an analysis that needs damping "
    f"(random) on an undamped model without an option uses {DEFAULT_DAMPING_RATIO:g} modal damping "
    "and says so"
)

#: The robot fields each model builds its damping matrix from.
MODEL_DAMPING_TERMS: dict[str, tuple[str, ...]] = {
    "paper": (),
    "pendulum": (),
    "flexible-joint": ("joints.damping",),
    "flexible-joint-4dof": ("joints.damping", "drives.kd"),
    "flexible-link": ("joints.damping",),  # the beams are undamped
    "flexible-link-4dof": ("joints.damping", "drives.kd"),
}


@dataclass(frozen=True, kw_only=True)
@frozen_arrays
class Damping:
    """The damping an analysis used.

    Attributes
    ----------
    source : str
        One of :data:`DAMPING_SOURCES`: ``"model"`` (the model's own C),
        ``"modal"`` / ``"rayleigh"`` (an added option replacing it or on an
        undamped model), ``"model+modal"`` / ``"model+rayleigh"`` (added to the
        model's C), ``"default"`` (:data:`DEFAULT_DAMPING_RATIO`, nobody gave
        any), ``"none"`` (undamped).
    mode : str or None
        ``"add"`` or ``"replace"`` when an option met a damped model, else None.
    damping_ratio : float or None
        The added modal damping ratio of every mode [-] (modal, default), or one per mode.
    rayleigh_alpha_1_s, rayleigh_beta_s : float or None
        Rayleigh coefficients of C = α M + β K [1/s], [s].
    model_terms : tuple of str
        Robot fields the model's own damping comes from (e.g. ``joints.damping``).
    model_damping_kept : bool
        Whether the model's own damping matrix is part of the C used.
    """

    source: str
    mode: str | None = None
    damping_ratio: float | tuple[float, ...] | None = None
    rayleigh_alpha_1_s: float | None = None
    rayleigh_beta_s: float | None = None
    model_terms: tuple[str, ...] = ()
    model_damping_kept: bool = False

    def __post_init__(self) -> None:
        if self.source not in DAMPING_SOURCES:
            raise ValueError(f"source: must be one of {DAMPING_SOURCES} (got {self.source!r})")

    def describe(self) -> str:
        """One line for tables and reports, e.g. ``"model (joints.damping, drives.kd)"``.

        Returns
        -------
        str
            The source of the damping and its values with units.
        """
        terms = f" ({', '.join(self.model_terms)})" if self.model_terms else ""
        added = ""
        if isinstance(self.damping_ratio, tuple):
            added = f"modal damping ratios {', '.join(f'{z:g}' for z in self.damping_ratio)}"
        elif self.damping_ratio is not None:
            added = f"modal damping ratio {self.damping_ratio:g} in every mode"
        elif self.rayleigh_alpha_1_s is not None:
            added = f"Rayleigh C = {self.rayleigh_alpha_1_s:g} M + {self.rayleigh_beta_s:g} K"
        if self.source == "model":
            return f"the model's own damping{terms}"
        if self.source == "none":
            return "undamped (C = 0)"
        if self.source == "default":
            return f"default: {added} (the model has no damping and none was given)"
        if self.source.startswith("model+"):
            return f"the model's own damping{terms} plus {added}"
        replaced = " (replacing the model's own damping)" if self.mode == "replace" else ""
        return added + replaced

    def to_dict(self) -> dict:
        """JSON-ready record: ``source``, ``mode``, the values with their units, the rule.

        Returns
        -------
        dict
            Unit-suffixed keys (``damping_ratio``, ``rayleigh_alpha_1_s``, ...) and :data:`DAMPING_RULE`.
        """
        zeta = list(self.damping_ratio) if isinstance(self.damping_ratio, tuple) else self.damping_ratio
        return {
            "source": self.source,
            "mode": self.mode,
            "damping_ratio": zeta,
            "rayleigh_alpha_1_s": self.rayleigh_alpha_1_s,
            "rayleigh_beta_s": self.rayleigh_beta_s,
            "model_terms": list(self.model_terms),
            "model_damping_kept": self.model_damping_kept,
            "description": self.describe(),
            "rule": DAMPING_RULE,
        }


def _model_terms(system) -> tuple[str, ...]:
    """The robot fields that make the model's non-zero damping matrix (zero terms left out)."""
    model = system.metadata.get("model", "")
    terms = MODEL_DAMPING_TERMS.get(model, ())
    c = system.damping_matrix
    if model in ("flexible-joint-4dof", "flexible-link-4dof") and c.shape[0] >= 4:
        # C = [[Cg, -Cg], [-Cg, Cg + Kd]] on the joint and motor coordinates (the first four):
        # joints.damping in Cg, drives.kd in the motor block
        present = {
            "joints.damping": bool(np.any(c[:2, :2] != 0)),
            "drives.kd": bool(np.any(c[2:4, 2:4] - c[:2, :2] != 0)),
        }
        terms = tuple(t for t in terms if present[t]) or terms
    return terms or ("damping matrix",)


def damping_of(system) -> Damping:
    """The damping record of ``system``.

    The one set by :func:`apply_damping` (or
    :func:`~scaralab.models.linear_system.modal_damping`, :func:`~scaralab.models.linear_system.rayleigh_damping`),
    else the model's own (``"model"`` if C is non-zero, ``"none"`` otherwise).

    Parameters
    ----------
    system : LinearSystem
        The model; its ``metadata["damping"]`` (a :class:`Damping` or its fields)
        and its damping matrix C [N m s/rad] are read.

    Returns
    -------
    Damping
        Where the damping matrix of ``system`` came from.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem, modal_damping
    >>> s = LinearSystem([[1.0]], [[4.0]])
    >>> damping_of(s).source, damping_of(modal_damping(s, 0.05)).damping_ratio
    ('none', 0.05)
    """
    rec = system.metadata.get("damping")
    if isinstance(rec, Damping):
        return rec
    if isinstance(rec, dict):
        return Damping(**rec)
    if system.is_damped:
        return Damping(source="model", model_terms=_model_terms(system), model_damping_kept=True)
    return Damping(source="none")


def robot_damping(robot, model: str = "flexible-joint-4dof") -> Damping:
    """The damping record of ``model`` built from ``robot`` without building it (e.g. for the
    nonlinear servo simulation of ``move``, which uses ``joints.damping`` and ``drives.kd`` as they are).

    Parameters
    ----------
    robot : Scara
        ``joints.damping`` [N m s/rad] and ``drives.kd`` [N m s/rad].
    model : str
        A name of :data:`MODEL_DAMPING_TERMS`.

    Returns
    -------
    Damping
        ``source = "model"`` if any of the model's damping terms is non-zero, else ``"none"``.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> robot_damping(Scara.paper()).describe()  # Table 1 has no joint damping; the servo kd damps it
    "the model's own damping (drives.kd)"
    """
    terms = MODEL_DAMPING_TERMS.get(model, ())
    values = {"joints.damping": robot.joints.damping, "drives.kd": robot.drives.kd}
    given = tuple(t for t in terms if any(v != 0.0 for v in values[t]))
    if given:
        return Damping(source="model", model_terms=given, model_damping_kept=True)
    return Damping(source="none")


def _added(kind: str, build) -> np.ndarray:
    """The added damping matrix, or a ConfigError naming the option when it is not finite."""
    name = "damping_ratio" if kind == "modal" else "rayleigh"
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            c = build().damping_matrix
        except InvalidSystemError as exc:
            raise ConfigError(f"{name}: the added damping matrix is not valid ({exc})") from None
    if not np.all(np.isfinite(c)):
        raise ConfigError(f"{name}: the added damping matrix overflows (values too large)")
    return c


def _with(system, c: np.ndarray, record: Damping):
    return replace(system, damping_matrix=c, metadata={**system.metadata, "damping": record})


def apply_damping(
    system,
    *,
    damping_ratio: float | None = None,
    rayleigh: tuple[float, float] | None = None,
    mode: str | None = None,
    required: bool = False,
):
    """The system with the damping the rule (:data:`DAMPING_RULE`) gives.

    Parameters
    ----------
    system : LinearSystem
        The model, with its own damping matrix C_model [N m s/rad] (possibly 0).
    damping_ratio : float, optional
        Added modal damping ratio of every undamped mode, 0 <= ζ < 1
        (C = M Φ diag(2ζω) Φᵀ M).
    rayleigh : (float, float), optional
        Added Rayleigh damping C = α M + β K, α [1/s] >= 0, β [s] >= 0.
    mode : {"add", "replace"}, optional
        How the added damping combines with a non-zero C_model; required then.
    required : bool
        The analysis needs damping: an undamped system without an option gets
        :data:`DEFAULT_DAMPING_RATIO` (``source = "default"``).

    Returns
    -------
    LinearSystem
        With the damping matrix used and ``metadata["damping"]`` (a :class:`Damping`).

    Raises
    ------
    ConfigError
        Both options, an unknown mode, a mode without an option, an option on a
        damped model without a mode, or values out of range (naming the parameter).

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> damped = LinearSystem([[1.0]], [[4.0]], [[0.4]])
    >>> apply_damping(damped, damping_ratio=0.1, mode="add").damping_matrix.tolist()
    [[0.8]]
    >>> apply_damping(LinearSystem([[1.0]], [[4.0]]), required=True).metadata["damping"].source
    'default'
    """
    if damping_ratio is not None and rayleigh is not None:
        raise ConfigError("damping_ratio, rayleigh: give one added damping model, not both")
    if mode is not None and mode not in _DAMPING_MODES:
        raise ConfigError(f"damping_mode: must be add or replace (got {mode!r})")
    given = damping_ratio is not None or rayleigh is not None
    if mode is not None and not given:
        raise ConfigError("damping_mode: only with an added damping (a damping ratio or Rayleigh coefficients)")
    base = damping_of(system)
    own = system.is_damped
    terms = _model_terms(system) if own else ()
    if not given:
        if required and not own:
            ref = modal_damping(system, DEFAULT_DAMPING_RATIO)
            return _with(system, ref.damping_matrix, Damping(source="default", damping_ratio=DEFAULT_DAMPING_RATIO))
        return _with(system, system.damping_matrix, base)
    if own and mode is None:
        raise ConfigError(
            f"damping_mode: the model has its own damping ({', '.join(terms)}); say whether the added "
            "damping is added to it (add) or replaces it (replace)"
        )
    if damping_ratio is not None:
        zeta = float(damping_ratio)
        if not (np.isfinite(zeta) and 0 <= zeta < 1):
            raise ConfigError(f"damping_ratio: must satisfy 0 <= zeta < 1 (got {damping_ratio:g})")
        kind, values = "modal", {"damping_ratio": zeta}
        added = _added(kind, lambda: modal_damping(system, zeta))
    else:
        alpha, beta = (float(v) for v in rayleigh)
        if not (np.isfinite(alpha) and np.isfinite(beta)) or alpha < 0 or beta < 0:
            raise ConfigError(f"rayleigh: alpha and beta must be finite and >= 0 (got {alpha:g}, {beta:g})")
        kind, values = "rayleigh", {"rayleigh_alpha_1_s": alpha, "rayleigh_beta_s": beta}
        added = _added(kind, lambda: rayleigh_damping(system, alpha, beta))
    if own and mode == "add":
        return _with(
            system,
            system.damping_matrix + added,
            Damping(source=f"model+{kind}", mode="add", model_terms=terms, model_damping_kept=True, **values),
        )
    return _with(system, added, Damping(source=kind, mode=mode if own else None, model_terms=terms, **values))
