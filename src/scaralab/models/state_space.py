"""State-space models (A, B, C, D) of any model at a pose, open or closed loop, for controller-design tools.

x' = A x + B u, y = C x + D u with named, unit-carrying states, inputs and outputs:

* **states** ``x = (q, q')``: every coordinate of the
  :class:`~scaralab.models.linear_system.LinearSystem` [rad or m] and its rate
  ``<name>_dot`` [rad/s or m/s];
* **outputs** ``y``: every coordinate q and, when the model has a tool point, its
  deflection ``tool_x``, ``tool_y`` [m] (the tip matrix T; ``D = 0``);
* **inputs** ``u``, open loop: the generalized force on each coordinate ``Q_<name>``
  [N m on an angle, N on a length] -- on a servo-driven model the servo removed
  (kp = kd = 0: the plant a controller is designed for, motor torques on the motor
  coordinates) -- and the tool-point force ``F_x``, ``F_y`` [N] (entering as T^T F);
  closed loop (the 4-DOF models under their PD servo, tau = Kp (q_ref - theta_m)
  + Kd (q_ref' - theta_m') + tau_ff, all link side): the references ``q1_ref``,
  ``q2_ref`` [rad], their rates ``q1_ref_dot``, ``q2_ref_dot`` [rad/s], the
  feedforward torques ``tau1_ff``, ``tau2_ff`` [N m] and the tool-point force.

Written as ``.npz`` (numpy), ``.mat`` (MATLAB, :func:`scipy.io.savemat`) or
``.json``; :meth:`StateSpaceModel.to_control` gives a python-control
``StateSpace`` with the same names.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.linear_system import LinearSystem
from scaralab.models.registry import build_system, ModelOptions
from scaralab.outputs import html_table, write_file
from scaralab.outputs.serialize import strict_dumps

__all__ = ["SERVO_MODELS", "SS_SUFFIXES", "StateSpaceModel", "system_state_space", "model_state_space"]

#: The models with servo drives: the only ones with a closed loop.
SERVO_MODELS = ("flexible-joint-4dof", "flexible-link-4dof")
#: File suffix -> format of :meth:`StateSpaceModel.file_bytes`.
SS_SUFFIXES = {".npz": "npz", ".mat": "mat", ".json": "json"}
_FORCE_OF = {"rad": "N m", "m": "N"}
_MOTORS = ("q1_motor", "q2_motor")


@dataclass(frozen=True)
class StateSpaceModel:
    """x' = A x + B u, y = C x + D u with named states, inputs and outputs and their units.

    Attributes
    ----------
    a : ndarray, shape (ns, ns)
        State matrix A [1/s in the units of the states].
    b : ndarray, shape (ns, nu)
        Input matrix B.
    c : ndarray, shape (ny, ns)
        Output matrix C.
    d : ndarray, shape (ny, nu)
        Feedthrough D (zeros).
    states, inputs, outputs : tuple of str
        Names (module docstring), e.g. ``q1_link``, ``q1_link_dot``; ``Q_q1_link``, ``F_x``; ``tool_x``.
    state_units, input_units, output_units : tuple of str
        One unit per name (``rad``, ``rad/s``, ``m``, ``N m``, ``N``).
    name : str
        Description of the system.
    model : str
        The ``--model`` name it was built from ("" for a bare LinearSystem).
    closed_loop : bool
        Whether the servo loop is closed (inputs are references) or removed (inputs are forces).
    pose : dict
        ``q1_rad``, ``q2_rad``, ``z_m`` of the linearisation (empty for a bare LinearSystem).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]
    name: str
    model: str = ""
    closed_loop: bool = False
    pose: dict = field(default_factory=dict)

    def poles(self) -> np.ndarray:
        """Eigenvalues of A [rad/s] (complex), sorted by imaginary part then real part.

        Returns
        -------
        ndarray of complex, shape (ns,)
        """
        lam = np.linalg.eigvals(self.a)
        return lam[np.lexsort((lam.real, lam.imag))]

    def frequency_response(self, freq_hz: Any) -> np.ndarray:
        """G(i w) = C (i w I - A)^-1 B + D at ``freq_hz``.

        Parameters
        ----------
        freq_hz : array_like [Hz], shape (F,)
            Frequencies, finite.

        Returns
        -------
        ndarray of complex, shape (F, ny, nu)
            Output per unit input, in the output and input units.
        """
        w = 2.0 * np.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))
        eye = np.eye(self.a.shape[0])
        x = np.linalg.solve(
            1j * w[:, None, None] * eye - self.a, np.broadcast_to(self.b.astype(complex), (w.size, *self.b.shape))
        )
        return self.c @ x + self.d

    def to_dict(self) -> dict:
        """JSON-ready matrices with the names and units of the states, inputs and outputs.

        Returns
        -------
        dict
            ``A``, ``B``, ``C``, ``D`` (lists of rows), ``state_names``/``state_units``,
            ``input_names``/``input_units``, ``output_names``/``output_units``, ``time_unit`` (s),
            ``model``, ``closed_loop``, the pose (``q1_rad``, ``q2_rad``, ``z_m``) and ``poles_rad_s``
            (real and imaginary parts).
        """
        poles = self.poles()
        return {
            "name": self.name,
            "model": self.model,
            "closed_loop": self.closed_loop,
            **self.pose,
            "time_unit": "s",
            "A": self.a.tolist(),
            "B": self.b.tolist(),
            "C": self.c.tolist(),
            "D": self.d.tolist(),
            "state_names": list(self.states),
            "state_units": list(self.state_units),
            "input_names": list(self.inputs),
            "input_units": list(self.input_units),
            "output_names": list(self.outputs),
            "output_units": list(self.output_units),
            "poles_rad_s": {"real": poles.real.tolist(), "imag": poles.imag.tolist()},
        }

    def _arrays(self) -> dict[str, Any]:
        return {
            "A": self.a,
            "B": self.b,
            "C": self.c,
            "D": self.d,
            "state_names": np.array(self.states),
            "state_units": np.array(self.state_units),
            "input_names": np.array(self.inputs),
            "input_units": np.array(self.input_units),
            "output_names": np.array(self.outputs),
            "output_units": np.array(self.output_units),
            "name": np.array(self.name),
            "model": np.array(self.model),
            "closed_loop": np.array(self.closed_loop),
            "time_unit": np.array("s"),
            **{k: np.array(float(v)) for k, v in self.pose.items()},
        }

    def npz_bytes(self) -> bytes:
        """An ``.npz`` archive (``numpy.load`` without pickle): A, B, C, D, the names and units as string arrays.

        Returns
        -------
        bytes
        """
        buf = io.BytesIO()
        np.savez(buf, **self._arrays())
        return buf.getvalue()

    def mat_bytes(self) -> bytes:
        """A MATLAB ``.mat`` file (:func:`scipy.io.savemat`, format 5): A, B, C, D and the names as cell arrays.

        In MATLAB: ``s = load('arm.mat'); sys = ss(s.A, s.B, s.C, s.D, 'StateName', s.state_names, ...)``.

        Returns
        -------
        bytes
        """
        from scipy.io import savemat  # local: heavy (scipy.io)

        data = self._arrays()
        for key in ("state_names", "state_units", "input_names", "input_units", "output_names", "output_units"):
            data[key] = np.array(list(data[key]), dtype=object)  # a cell array of char, one per name
        data["closed_loop"] = np.array(self.closed_loop, dtype=np.uint8)
        buf = io.BytesIO()
        savemat(buf, data, do_compression=True)
        return buf.getvalue()

    def file_bytes(self, suffix: str) -> bytes:
        """The file content for a suffix of :data:`SS_SUFFIXES` (``.npz``, ``.mat``, ``.json``).

        Parameters
        ----------
        suffix : str
            File suffix (case-insensitive), with its dot.

        Returns
        -------
        bytes

        Raises
        ------
        ConfigError
            For an unknown suffix.
        """
        kind = SS_SUFFIXES.get(suffix.lower())
        if kind is None:
            raise ConfigError(f"path: unknown state-space file suffix {suffix!r} (use {', '.join(SS_SUFFIXES)})")
        if kind == "npz":
            return self.npz_bytes()
        if kind == "mat":
            return self.mat_bytes()

        return (strict_dumps(self.to_dict()) + "\n").encode("utf-8")

    def write(self, path: str | Path) -> Path:
        """Write the model to ``path``, the format by its suffix, atomically and never over a file scaralab did not write.

        Parameters
        ----------
        path : str or Path
            ``.npz``, ``.mat`` or ``.json``; its folder must exist.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ConfigError
            For an unknown suffix.
        OutputError
            If the folder is missing or ``path`` is a file scaralab did not write.
        """
        p = Path(path)
        return write_file(p, self.file_bytes(p.suffix), "path")

    def to_control(self) -> Any:
        """The model as a python-control ``StateSpace`` with the same state, input and output names.

        Returns
        -------
        control.StateSpace
            ``control.ss(A, B, C, D, states=..., inputs=..., outputs=..., name=...)``.

        Raises
        ------
        ModuleNotFoundError
            If python-control (``pip install control``) is not installed.
        """
        import control  # local: heavy (control); optional: python-control is where users design controllers, not a scaralab dependency

        return control.ss(
            self.a,
            self.b,
            self.c,
            self.d,
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            name=self.model or "scaralab",
        )

    def _repr_html_(self) -> str:
        """Notebook view: inputs, outputs and poles (:func:`scaralab.outputs.html_table`)."""
        poles = self.poles()
        poles = poles[poles.imag >= 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = np.where(np.abs(poles) > 0, -poles.real / np.abs(poles), np.nan)
        rows = [
            [k + 1, float(abs(p) / (2 * np.pi)), float(z), float(p.real), float(p.imag)]
            for k, (p, z) in enumerate(zip(poles, zeta))
        ]
        loop = "closed loop (servo)" if self.closed_loop else "open loop"
        caption = (
            f"{self.name}, {loop}: {len(self.states)} states, inputs {', '.join(self.inputs)}; "
            f"outputs {', '.join(self.outputs)}"
        )
        return html_table(["pole", "|s| / 2 pi [Hz]", "damping ratio [-]", "Re s [1/s]", "Im s [rad/s]"], rows, caption)


def _rate(unit: str) -> str:
    return f"{unit}/s"


def system_state_space(system: Any, model: str = "", pose: dict | None = None) -> StateSpaceModel:
    """The open-loop state space of a :class:`~scaralab.models.linear_system.LinearSystem`.

    A = [[0, I], [-M^-1 K, -M^-1 C]]; the inputs are the generalized forces (B = [[0], [M^-1]])
    and, with a tip matrix T, the tool-point force (B = [[0], [M^-1 T^T]]); the outputs are the
    coordinates and the tool-point deflection T q.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2], K [N m/rad], C [N m s/rad], shape (n, n), optional tip matrix T [m/rad], shape (2, n).
    model : str
        The model name recorded in the result.
    pose : dict, optional
        ``q1_rad``, ``q2_rad``, ``z_m`` recorded in the result.

    Returns
    -------
    StateSpaceModel
        2n states (+ the servo's integrator and current-loop states); n (+ 2) inputs; n (+ 2) outputs.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> ss = system_state_space(LinearSystem([[2.0]], [[8.0]], dof_names=("q",)))
    >>> ss.states, ss.inputs, [round(float(abs(p)), 6) for p in ss.poles()]
    (('q', 'q_dot'), ('Q_q',), [2.0, 2.0])
    """
    a, b = system.state_space()
    n = system.n
    r = a.shape[0] - 2 * n  # the servo's integrator and current-loop states (LinearSystem.servo_states)
    names, units = tuple(system.dof_names), tuple(system.dof_units)
    inputs, in_units = [f"Q_{nm}" for nm in names], [_FORCE_OF.get(u, f"force on {u}") for u in units]
    c = np.hstack([np.eye(n), np.zeros((n, n + r))])
    outputs, out_units = list(names), list(units)
    t = system.tip_matrix
    if t is not None and t.shape[0] == 2:
        b = np.hstack([b, b @ t.T])
        inputs += ["F_x", "F_y"]
        in_units += ["N", "N"]
        c = np.vstack([c, np.hstack([t, np.zeros((t.shape[0], n + r))])])
        outputs += ["tool_x", "tool_y"]
        out_units += ["m", "m"]
    states = names + tuple(f"{nm}_dot" for nm in names)
    state_units = units + tuple(_rate(u) for u in units)
    if r:
        states += system.servo_states.names
        state_units += system.servo_states.units
    d = np.zeros((c.shape[0], b.shape[1]))
    for arr in (a, b, c, d):
        arr.setflags(write=False)
    return StateSpaceModel(
        a,
        b,
        c,
        d,
        states,
        tuple(inputs),
        tuple(outputs),
        state_units,
        tuple(in_units),
        tuple(out_units),
        system.name,
        model,
        False,
        dict(pose or {}),
    )


def _motor_selector(system: Any) -> np.ndarray:
    """S (2, n): the motor coordinates q1_motor, q2_motor of a servo-driven model."""
    s = np.zeros((2, system.n))
    for i, nm in enumerate(_MOTORS):
        s[i, system.dof_names.index(nm)] = 1.0
    return s


def model_state_space(
    robot: Any, model: str, options: Any = None, *, closed_loop: bool = False, system: Any = None
) -> StateSpaceModel:
    """The state space of ``model`` for ``robot`` at the pose of ``options``, open or closed loop.

    Open loop on a servo-driven model (:data:`SERVO_MODELS`) removes the servo: K and C
    lose Kp and Kd on the motor coordinates (the motors are then free, and A has the
    rigid-body poles at 0).  Closed loop keeps it, and the reference enters as
    B_ref = [[0], [M^-1 S^T Kp]], B_rate = [[0], [M^-1 S^T Kd]], B_ff = [[0], [M^-1 S^T]]
    with S selecting the motor coordinates (:func:`scaralab.control.plant.servo_forcing`).
    Added damping (:func:`scaralab.vibration.damping.apply_damping` on ``system``) acts on
    the system before the servo is removed.

    Parameters
    ----------
    robot : Scara
        The robot (SI).
    model : str
        A name of :data:`scaralab.models.registry.MODELS`.
    options : ModelOptions, optional
        The pose q1, q2 [rad] and quill z [m].
    closed_loop : bool
        Close the servo loop (only the models of :data:`SERVO_MODELS`).
    system : LinearSystem, optional
        The model's system at this pose, e.g. with added damping; None: ``build_system(robot, model, options)``.

    Returns
    -------
    StateSpaceModel
        Named states, inputs and outputs (module docstring).

    Raises
    ------
    ConfigError
        For an unknown model or a closed loop on a model without servo.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> ss = model_state_space(Scara.paper(), "flexible-joint-4dof", ModelOptions(q2=1.0), closed_loop=True)
    >>> ss.inputs[:2], ss.outputs[-2:]
    (('q1_ref', 'q2_ref'), ('tool_x', 'tool_y'))
    """
    options = options or ModelOptions()
    if closed_loop and model not in SERVO_MODELS:
        raise ConfigError(
            f"closed_loop: only the models with servo drives ({', '.join(SERVO_MODELS)}) have a loop "
            f"to close (got {model})"
        )
    if system is None:
        system = build_system(robot, model, options)
    pose = {"q1_rad": float(options.q1), "q2_rad": float(options.q2), "z_m": float(options.z)}
    if model not in SERVO_MODELS:
        return system_state_space(system, model, pose)
    s = _motor_selector(system)
    kp, kd = np.diag(robot.drives.kp), np.diag(robot.drives.kd)
    if not closed_loop:
        plant = LinearSystem(
            system.mass_matrix,
            system.stiffness_matrix - s.T @ kp @ s,
            system.damping_matrix - s.T @ kd @ s,
            system.dof_names,
            system.dof_units,
            system.tip_matrix,
            f"{system.name}, servo removed",
            dict(system.metadata),
        )
        return system_state_space(plant, model, pose)
    base = system_state_space(system, model, pose)
    n = system.n
    minv = np.linalg.inv(system.mass_matrix)
    d_ = robot.drives
    cl = d_.current_loop_bandwidth is not None
    lower = np.hstack([minv @ s.T @ kp, minv @ s.T @ kd, minv @ s.T]) * (0.0 if cl else 1.0)
    rows = [np.zeros((n, 6)), lower]
    # the reference into the servo states (models.flexible_joint.servo_states): the velocity command into the
    # integrators, the torque command into the current-loop lags
    if d_.velocity_integral_time is not None:
        rows.append(np.hstack([np.diag(d_.position_loop_gain), np.eye(2), np.zeros((2, 2))]))
    if cl:
        wc = np.diag(d_.current_loop_bandwidth)
        rows.append(np.hstack([wc @ kp, wc @ kd, wc]))
    b_servo = np.vstack(rows)
    b = np.hstack([b_servo, base.b[:, n:]])  # the tool-point force stays an input (a disturbance)
    inputs = ("q1_ref", "q2_ref", "q1_ref_dot", "q2_ref_dot", "tau1_ff", "tau2_ff") + base.inputs[n:]
    in_units = ("rad", "rad", "rad/s", "rad/s", "N m", "N m") + base.input_units[n:]
    d = np.zeros((base.c.shape[0], b.shape[1]))
    for arr in (b, d):
        arr.setflags(write=False)
    return StateSpaceModel(
        base.a,
        b,
        base.c,
        d,
        base.states,
        inputs,
        base.outputs,
        base.state_units,
        in_units,
        base.output_units,
        f"{system.name}, servo loop closed",
        model,
        True,
        pose,
    )
