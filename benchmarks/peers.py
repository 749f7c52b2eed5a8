"""The peer libraries, measured in the same run: MuJoCo, Pinocchio, roboticstoolbox-python.

Each peer gets the same arm (link lengths, masses, centres of mass, z inertias,
tip bodies lumped at the end of link 2) and is driven the fastest honest way
its Python API allows; the method is stated in every :class:`~benchmarks.harness.Peer`.
Peers that loop per pose are timed on a sample of poses and reported per pose.
Pinocchio and roboticstoolbox are the optional ``bench`` extra: when not
importable they are reported as "not installed".
"""

from __future__ import annotations

import importlib.util
import time
from typing import Any, Callable

import numpy as np

from .harness import Peer

__all__ = [
    "installed",
    "mujoco_model",
    "mujoco_fk",
    "mujoco_jacobian",
    "mujoco_mass_matrix",
    "pinocchio_peers",
    "rtb_peers",
]

_MIN_INERTIA = 1e-6  # MuJoCo rejects zero principal moments; only I_zz acts in the plane


def installed(module: str) -> bool:
    """True when ``module`` can be imported (without importing it)."""
    return importlib.util.find_spec(module) is not None


def _body(name: str, pos: float, mass: float, com: float, izz: float, inner: str) -> str:
    ixx = max(_MIN_INERTIA, izz)
    return (
        f'<body name="{name}" pos="{pos!r} 0 0"><joint name="{name}_q" type="hinge" axis="0 0 1"/>'
        f'<inertial pos="{com!r} 0 0" mass="{mass!r}" diaginertia="{ixx!r} {ixx!r} {izz!r}"/>{inner}</body>'
    )


def mujoco_model(robot: Any) -> Any:
    """MjModel of the horizontal arm: two z hinges, link inertias, tip bodies, a ``tip`` site and a
    ``framepos`` sensor on it; no gravity (it acts along the joint axes)."""
    import mujoco

    l1, l2 = robot.link1, robot.link2
    b = l2.length
    tips = ""
    lumped = [
        (b, robot.quill.mass + robot.tool.mass, robot.quill.inertia_zz + robot.tool.inertia_zz),
        (b + robot.payload.offset, robot.payload.mass, robot.payload.inertia_zz),
    ]
    for pos, mass, izz in lumped:  # welded point bodies at the end of link 2
        if mass > 0:
            ixx = max(_MIN_INERTIA, izz)
            tips += (
                f'<body pos="{pos!r} 0 0"><inertial pos="0 0 0" mass="{mass!r}" '
                f'diaginertia="{ixx!r} {ixx!r} {izz!r}"/></body>'
            )
    link2 = _body("link2", l1.length, l2.mass, l2.com, l2.inertia_zz, f'<site name="tip" pos="{b!r} 0 0"/>{tips}')
    xml = (
        '<mujoco><option gravity="0 0 0"/><worldbody>'
        + _body("link1", 0.0, l1.mass, l1.com, l1.inertia_zz, link2)
        + '</worldbody><sensor><framepos objtype="site" objname="tip"/></sensor></mujoco>'
    )
    return mujoco.MjModel.from_xml_string(xml)


def _per_item(fn: Callable[[], Any], n: int, repeats: int) -> float:
    fn()  # warm-up
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - t0) / n)
    return float(np.median(samples))


def mujoco_fk(robot: Any, q: np.ndarray, loop_n: int, repeats: int, threads: int = 2) -> tuple[list[Peer], np.ndarray]:
    """Tip positions by (1) a Python loop of ``mj_kinematics`` on ``loop_n`` poses and (2) ``mujoco.rollout``
    (one ``mj_step`` per pose on ``threads`` threads, the ``framepos`` sensor read at the initial state) on all
    poses ``q`` (n, 2).  Returns both peers and the rollout positions (n, 2) for a correctness check."""
    import mujoco
    from mujoco import rollout

    m = mujoco_model(robot)
    d = mujoco.MjData(m)
    qpos, site = d.qpos, d.site_xpos
    sample = q[:loop_n]
    out = np.empty((loop_n, 2))

    def loop() -> None:
        for i in range(loop_n):
            qpos[:] = sample[i]
            mujoco.mj_kinematics(m, d)
            out[i] = site[0, :2]

    t_loop = _per_item(loop, loop_n, repeats)
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state0 = np.zeros((len(q), nstate))
    state0[:, 1:3] = q  # full physics state = [time, qpos, qvel, act, ...]
    datas = [mujoco.MjData(m) for _ in range(threads)]
    sensordata = np.empty((len(q), 1, 3))
    with rollout.Rollout(nthread=threads) as runner:

        def roll() -> None:
            runner.rollout(m, datas, state0, nstep=1, sensordata=sensordata)

        t_roll = _per_item(roll, len(q), repeats)
    peers = [
        Peer("mujoco", "measured", t_loop, "Python loop of mj_kinematics, read site_xpos", f"timed on {loop_n} poses"),
        Peer(
            "mujoco",
            "measured",
            t_roll,
            f"mujoco.rollout, {threads} threads, nstep=1, framepos sensor",
            f"timed on {len(q)} poses; each pose costs a full mj_step",
        ),
    ]
    return peers, sensordata[:, 0, :2].copy()


def mujoco_jacobian(robot: Any, q: np.ndarray, repeats: int) -> tuple[Peer, np.ndarray]:
    """Translational tip Jacobian (x, y rows) by a Python loop of mj_kinematics + mj_comPos + mj_jacSite."""
    import mujoco

    m = mujoco_model(robot)
    d = mujoco.MjData(m)
    n = len(q)
    jacp = np.empty((3, m.nv))
    out = np.empty((n, 2, 2))
    qpos = d.qpos

    def loop() -> None:
        for i in range(n):
            qpos[:] = q[i]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, jacp, None, 0)
            out[i] = jacp[:2]

    t = _per_item(loop, n, repeats)
    return Peer(
        "mujoco", "measured", t, "Python loop of mj_kinematics + mj_comPos + mj_jacSite", f"timed on {n} poses"
    ), out.copy()


def mujoco_mass_matrix(robot: Any, q: np.ndarray, repeats: int) -> tuple[Peer, np.ndarray]:
    """Joint-space mass matrix by a Python loop of mj_kinematics + mj_comPos + mj_crb + mj_fullM."""
    import mujoco

    m = mujoco_model(robot)
    d = mujoco.MjData(m)
    n = len(q)
    full = np.empty((m.nv, m.nv))
    out = np.empty((n, 2, 2))
    qpos = d.qpos

    def loop() -> None:
        for i in range(n):
            qpos[:] = q[i]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_crb(m, d)
            mujoco.mj_fullM(m, d, full)
            out[i] = full

    t = _per_item(loop, n, repeats)
    return Peer(
        "mujoco", "measured", t, "Python loop of mj_kinematics + mj_comPos + mj_crb + mj_fullM", f"timed on {n} poses"
    ), out.copy()


def _guard(name: str, fn: Callable[[], Peer]) -> Peer:
    # The optional peers cannot be exercised where they are not installed; a failure of their
    # driver code is reported in the row instead of stopping the whole run.
    try:
        return fn()
    except Exception as exc:
        return Peer(name, f"error: {type(exc).__name__}: {exc}")


def _pin_model(robot: Any) -> Any:
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    for i, (link, pos) in enumerate(((robot.link1, 0.0), (robot.link2, robot.link1.length))):
        placement = pin.SE3(np.eye(3), np.array([pos, 0.0, 0.0]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"q{i + 1}")
        inertia = pin.Inertia(
            link.mass,
            np.array([link.com, 0.0, 0.0]),
            np.diag([max(_MIN_INERTIA, link.inertia_zz)] * 2 + [link.inertia_zz]),
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    model.addFrame(
        pin.Frame(
            "tip", parent, 0, pin.SE3(np.eye(3), np.array([robot.link2.length, 0.0, 0.0])), pin.FrameType.OP_FRAME
        )
    )
    return model


def pinocchio_peers(robot: Any, q: np.ndarray, what: str, repeats: int) -> list[Peer]:
    """Pinocchio per-call loops (``framesForwardKinematics``, ``computeFrameJacobian``, ``crba``) when installed."""
    if not installed("pinocchio"):
        return [Peer("pinocchio", "not installed", note="optional `bench` extra (pip install 'scaralab[bench]')")]

    def run() -> Peer:
        import pinocchio as pin

        model = _pin_model(robot)
        data = model.createData()
        fid = model.getFrameId("tip")
        n = len(q)
        if what == "fk":

            def loop() -> None:
                for i in range(n):
                    pin.framesForwardKinematics(model, data, q[i])
                    data.oMf[fid].translation  # noqa: B018 (read the frame, as a user loop would)

            method = "Python loop of framesForwardKinematics"
        elif what == "jacobian":

            def loop() -> None:
                for i in range(n):
                    pin.computeFrameJacobian(model, data, q[i], fid, pin.LOCAL_WORLD_ALIGNED)

            method = "Python loop of computeFrameJacobian (LOCAL_WORLD_ALIGNED)"
        elif what == "mass_matrix":

            def loop() -> None:
                for i in range(n):
                    pin.crba(model, data, q[i])

            method = "Python loop of crba"
        else:
            return Peer("pinocchio", "no API", note=f"no {what} in pinocchio")
        return Peer("pinocchio", "measured", _per_item(loop, n, repeats), method, f"timed on {n} poses")

    return [_guard("pinocchio", run)]


def rtb_peers(robot: Any, q: np.ndarray, what: str, repeats: int, targets: Any = None) -> list[Peer]:
    """roboticstoolbox ETS: batched ``eval`` (FK), loop of ``jacob0`` and of ``ik_LM`` when installed."""
    if not installed("roboticstoolbox"):
        return [Peer("roboticstoolbox", "not installed", note="optional `bench` extra (pip install 'scaralab[bench]')")]

    def run() -> Peer:
        import roboticstoolbox as rtb

        ets = rtb.ET.Rz() * rtb.ET.tx(robot.link1.length) * rtb.ET.Rz() * rtb.ET.tx(robot.link2.length)
        n = len(q)
        if what == "fk":

            def call() -> None:
                ets.eval(q)  # batched: an (n, 2) array of poses gives (n, 4, 4)

            method = "ETS.eval on an (n, 2) array (batched)"
        elif what == "jacobian":

            def call() -> None:
                for i in range(n):
                    ets.jacob0(q[i])

            method = "Python loop of ETS.jacob0"
        elif what == "ik":
            import spatialmath as sm

            poses = [sm.SE3.Trans(float(x), float(y), 0.0) for x, y in targets[:n]]
            mask = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])

            def call() -> None:
                for tep in poses:
                    ets.ik_LM(tep, mask=mask)

            method = "Python loop of ETS.ik_LM (mask x, y)"
        else:
            return Peer("roboticstoolbox", "no API", note=f"no {what}")
        return Peer("roboticstoolbox", "measured", _per_item(call, n, repeats), method, f"timed on {n} poses")

    return [_guard("roboticstoolbox", run)]
