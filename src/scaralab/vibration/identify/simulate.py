"""The virtual test: tool-point FRFs of a model at chosen poses, with measurement noise.

For rehearsing a test campaign and for the tests of identification: the FRFs a
hammer test at the tool point would give (forces along x and y, responses along
x and y) on a robot whose parameters are known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from scaralab.errors import ConfigError
from scaralab.vibration.identify.measurement import MAX_FREQUENCY_LINES, QUANTITIES, FRFMeasurement, PoseMeasurement
from scaralab.outputs import OutputDir
from scaralab.outputs.serialize import frozen_arrays
from scaralab.robot import robot_to_dict

__all__ = [
    "DEFAULT_PAIRS",
    "DEFAULT_POINTS",
    "MIN_TEST_POINTS",
    "BAND_FACTORS",
    "VirtualTest",
    "default_band_hz",
    "simulate_test",
    "virtual_test_files",
    "virtual_test_names",
    "write_virtual_test",
]

#: response/reference pairs of the virtual test (two tap directions, two accelerometer axes)
DEFAULT_PAIRS = ("xx", "yx", "xy", "yy")
#: frequencies of the virtual test
DEFAULT_POINTS = 800
#: fewest frequencies of a virtual test (the pole estimators need a few lines per mode)
MIN_TEST_POINTS = 64
#: default band: from this fraction of the lowest to this multiple of the highest model frequency at the poses
BAND_FACTORS = (0.3, 1.6)


#: highest frequency of a virtual test [Hz]: accelerometers and hammers end below 100 kHz, and above it
#: (ω^2)^k of an accelerance overflows long before 1e300 Hz
MAX_TEST_FREQ_HZ: float = 1e5


def default_band_hz(robot: Any, model: str, poses: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """[0.3 f_min, 1.6 f_max] of the model's natural frequencies at ``poses`` [Hz].

    Parameters
    ----------
    robot : Scara
    model : {"flexible-joint", "flexible-joint-4dof"}
    poses : sequence of (q1, q2)
        [rad].

    Returns
    -------
    (float, float)
        Band [Hz].
    """
    from scaralab.vibration.identify.model import model_modes  # local: cycle with scaralab.vibration.identify

    fs = np.concatenate([model_modes(robot, model, q1, q2).freq_hz for q1, q2 in poses])
    return BAND_FACTORS[0] * float(fs.min()), BAND_FACTORS[1] * float(fs.max())


@dataclass(frozen=True)
@frozen_arrays
class VirtualTest:
    """FRFs of a virtual test.

    Attributes
    ----------
    poses : tuple of PoseMeasurement
    noise_db : float
        Noise level relative to the FRF [dB] (-40 dB = 1 %).
    band_hz : (float, float)
    seed : int
    """

    poses: tuple
    noise_db: float
    band_hz: tuple
    seed: int

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "noise_db": self.noise_db,
            "noise_relative": 10 ** (self.noise_db / 20.0),
            "band_hz": list(self.band_hz),
            "seed": self.seed,
            "poses": [
                {
                    "q1_deg": math.degrees(p.q1),
                    "q2_deg": math.degrees(p.q2),
                    "frfs": [r.pair for r in p.frfs],
                    "quantity": p.quantity,
                }
                for p in self.poses
            ],
        }


def simulate_test(
    robot: Any,
    poses: Sequence[tuple[float, float]],
    model: str = "flexible-joint",
    quantity: str = "accelerance",
    noise_db: float = -40.0,
    band_hz: tuple[float, float] | None = None,
    points: int = DEFAULT_POINTS,
    seed: int = 0,
    pairs: Sequence[str] = DEFAULT_PAIRS,
) -> VirtualTest:
    """Tool-point FRFs of ``model`` at ``poses`` with relative complex Gaussian noise.

    Each FRF value H becomes H (1 + n), n complex Gaussian with standard deviation
    10^(noise_db / 20) (independent real and imaginary parts, each sigma / sqrt 2),
    independently for every FRF (so H_xy and H_yx differ like measured ones).

    Parameters
    ----------
    robot : Scara
        The "true" robot; its joint damping must be > 0 (finite resonance peaks).
    poses : sequence of (q1, q2)
        Joint angles [rad].
    model : {"flexible-joint", "flexible-joint-4dof"}
    quantity : {"receptance", "mobility", "accelerance"}
    noise_db : float
        <= 0 dB.
    band_hz : (float, float), optional
        Default :func:`default_band_hz`; at most :data:`MAX_TEST_FREQ_HZ` [Hz].
    points : int
        Frequencies, evenly spaced (>= 64).
    seed : int
        Seed of the noise generator (the same seed gives the same test).
    pairs : sequence of str, optional
        Response-reference direction pairs to write, e.g. ``("xx", "yy", "xy")`` (x, y of the base frame).

    Returns
    -------
    VirtualTest

    Raises
    ------
    ConfigError
        Zero joint damping, a bad band, noise above 0 dB, a pose outside the joint limits.
    """
    from scaralab.vibration.identify.model import model_tip_frf  # local: cycle with scaralab.vibration.identify

    if quantity not in QUANTITIES:
        raise ConfigError(f"quantity: must be one of {', '.join(QUANTITIES)} (got {quantity!r})")
    if not (math.isfinite(noise_db) and noise_db <= 0):
        raise ConfigError(f"noise_db: must be finite and <= 0 dB (got {noise_db})")
    if min(robot.joints.damping) <= 0:
        raise ConfigError(
            "joints.damping: the virtual test needs joint damping > 0 N m s/rad on both joints (an "
            "undamped arm has infinite resonance peaks); set [joints] damping or --joint-damping"
        )
    if not poses:
        raise ConfigError("poses: give at least one pose")
    lo_lim, hi_lim = robot.limits.q2
    for q1, q2 in poses:
        if not (math.isfinite(q1) and math.isfinite(q2)):
            raise ConfigError("poses: joint angles must be finite")
        if not (lo_lim <= q2 <= hi_lim) or not (robot.limits.q1[0] <= q1 <= robot.limits.q1[1]):
            raise ConfigError(f"poses: ({math.degrees(q1):g}, {math.degrees(q2):g}) deg is outside the joint limits")
        if abs(math.sin(q2)) < 1e-3:
            raise ConfigError(
                f"poses: q2 = {math.degrees(q2):g} deg is a singular (stretched or folded) pose where "
                "one tool-point direction meets no joint"
            )
    if not MIN_TEST_POINTS <= points <= MAX_FREQUENCY_LINES:  # identification reads at most MAX_FREQUENCY_LINES
        raise ConfigError(f"points: need {MIN_TEST_POINTS} to {MAX_FREQUENCY_LINES} frequencies (got {points})")
    band = default_band_hz(robot, model, poses) if band_hz is None else (float(band_hz[0]), float(band_hz[1]))
    if not (math.isfinite(band[0]) and math.isfinite(band[1]) and 0 < band[0] < band[1] <= MAX_TEST_FREQ_HZ):
        raise ConfigError(f"band_hz: need 0 < low < high <= {MAX_TEST_FREQ_HZ:g} Hz (got {band})")
    freq = np.linspace(band[0], band[1], int(points))
    rng = np.random.default_rng(seed)
    sigma = 10 ** (noise_db / 20.0)
    out = []
    for k, (q1, q2) in enumerate(poses):
        h = model_tip_frf(robot, model, q1, q2, freq, quantity)
        recs = []
        for p in pairs:
            clean = h[:, "xy".index(p[0]), "xy".index(p[1])]
            noise = sigma / math.sqrt(2.0) * (rng.standard_normal(freq.size) + 1j * rng.standard_normal(freq.size))
            recs.append(
                FRFMeasurement(freq, clean * (1.0 + noise), p[0], p[1], quantity, None, f"virtual pose {k + 1} {p}")
            )
        out.append(PoseMeasurement(q1, q2, tuple(recs), f"pose {k + 1} (q2 = {math.degrees(q2):g} deg)"))
    return VirtualTest(tuple(out), float(noise_db), band, int(seed))


def virtual_test_files(test: VirtualTest, robot: Any = None) -> dict[str, bytes]:
    """The files of a virtual test by name: UFF 58 per pose (pyuff), CSV per FRF, two manifests, the truth robot.

    ``manifest.toml`` names the UFF files, ``manifest_csv.toml`` the CSV files;
    ``truth_robot.toml`` holds the robot the data came from (not named in the
    manifests, so identification starts from the user's robot file).

    Parameters
    ----------
    test : VirtualTest
    robot : Scara, optional
        Written as ``truth_robot.toml``.

    Returns
    -------
    dict
        File name -> content.
    """
    import tomli_w  # local: heavy (tomli_w)

    from scaralab.vibration.identify.measurement import (
        frf_csv_text,
        manifest_text,
        uff_bytes,
    )  # local: cycle with scaralab.vibration.identify

    files: dict[str, bytes] = {}
    uff_entries, csv_entries = [], []
    for k, pose in enumerate(test.poses):
        stem = f"pose_{k + 1:02d}"
        files[f"{stem}.uff"] = uff_bytes(pose.frfs, name=f"scaralab virtual test {stem}")
        q = {"q1_deg": round(math.degrees(pose.q1), 10), "q2_deg": round(math.degrees(pose.q2), 10)}
        uff_entries.append({"file": f"{stem}.uff", **q})
        for r in pose.frfs:
            files[f"{stem}_{r.pair}.csv"] = frf_csv_text(r).encode("utf-8")
            csv_entries.append(
                {
                    "file": f"{stem}_{r.pair}.csv",
                    **q,
                    "response": r.response,
                    "reference": r.reference,
                    "quantity": r.quantity,
                }
            )
    files["manifest.toml"] = manifest_text(uff_entries).encode("utf-8")
    files["manifest_csv.toml"] = manifest_text(csv_entries).encode("utf-8")
    if robot is not None:
        files["truth_robot.toml"] = tomli_w.dumps(robot_to_dict(robot)).encode("utf-8")
    return files


def virtual_test_names(n_poses: int, pairs: Sequence[str] = DEFAULT_PAIRS) -> list[str]:
    """The file names :func:`virtual_test_files` gives ``n_poses`` poses (to check the folder before any work).

    Parameters
    ----------
    n_poses : int
    pairs : sequence of str

    Returns
    -------
    list of str
    """
    names = [f"pose_{k + 1:02d}.uff" for k in range(n_poses)]
    names += [f"pose_{k + 1:02d}_{p}.csv" for k in range(n_poses) for p in pairs]
    return names + ["manifest.toml", "manifest_csv.toml", "truth_robot.toml"]


def write_virtual_test(test: VirtualTest, out_dir: Any, robot: Any = None, parameter: str = "out") -> list[Path]:
    """Write :func:`virtual_test_files` into ``out_dir`` through :class:`scaralab.outputs.OutputDir`.

    All files at once and atomically; an existing file there that scaralab did not
    write is refused (:class:`~scaralab.errors.OutputError` naming ``parameter``).

    Parameters
    ----------
    test : VirtualTest
    out_dir : str or Path
        Created if missing.
    robot : Scara, optional
        Written as ``truth_robot.toml``.
    parameter : str
        Name for error messages.

    Returns
    -------
    list of Path
        The files written.
    """
    files = virtual_test_files(test, robot)
    out = OutputDir(out_dir, parameter, names=list(files))
    for name, data in files.items():
        out.write_bytes(name, data)
    return out.commit()
