"""``scaralab study`` on hostile inputs: files that are not study files, scheduler addresses, output folders
that cannot be written, and study files asking for more than the stated bounds.  Each ends in one line on
stderr and exit 2, before any work where the input can be checked first."""

from __future__ import annotations

import errno
import http.server
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from scaralab.cli import main

SMALL = """
[study]
name = "small"

[poses]
q2_deg = [-120.0, 120.0, 5]

[variables]
"payload.mass" = { values = [0.0, 0.5] }
"""


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def one_line(code, err, *needles):
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)


def _file(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# -- the study file's fields ----------------------------------------------------------------------------

def _bad(text, field, tmp_path, capsys):
    study = _file(tmp_path, text)
    out = tmp_path / "never"
    t0 = time.perf_counter()
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, field)
    assert not out.exists(), "refused before any work"
    assert time.perf_counter() - t0 < 5.0, "refused before any work"


def test_harmonics_bounded_like_the_resonance_command(tmp_path, capsys):
    from scaralab.vibration.resonance import MAX_HARMONICS

    _bad('[variables]\n"payload.mass" = { values = [0.0] }\n[evaluations]\nlist = ["resonance"]\n'
         'excitation_hz = [1.0, 1.2]\nharmonics = 1000000000\n', f"evaluations.harmonics: at most {MAX_HARMONICS}",
         tmp_path, capsys)
    code, _, err = run(["resonance", "--excitation-hz", "1,1.2", "--harmonics", str(MAX_HARMONICS + 1)], capsys)
    one_line(code, err, "--harmonics", str(MAX_HARMONICS))


def test_resonance_margin_at_the_harmonics_bound_matches_the_definition():
    """The margin over H harmonics from the two candidates around f / upper equals the brute-force minimum."""
    import numpy as np

    from scaralab.studies.evaluations import _resonance_margin
    from scaralab.vibration.resonance import MAX_HARMONICS

    rng = np.random.default_rng(5)
    f = rng.uniform(0.05, 2000.0, size=(7, 3, 4))
    band = (1.0, 1.2)
    h = np.arange(1, MAX_HARMONICS + 1, dtype=float)
    brute = (np.maximum(np.maximum(h * band[0] - f[..., None], f[..., None] - h * band[1]), 0.0)
             / f[..., None]).reshape(7, -1).min(axis=1)
    # the same operations on a subset of the same candidates: equal to rounding of one division
    np.testing.assert_allclose(_resonance_margin(f, band, MAX_HARMONICS), brute, rtol=4 * np.finfo(float).eps,
                               atol=0.0)
