"""``import scaralab`` and the light commands never import the study stack (dask, xarray, zarr, chaospy, SALib)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HEAVY = ("dask", "distributed", "xarray", "zarr", "chaospy", "SALib", "h5netcdf")

CHILD = """
import sys
import scaralab
from scaralab.cli import main
import scaralab.studies
for argv in (["--help"], ["study", "--help"], ["fk", "30", "45", "--json"]):
    try:
        main(argv)
    except SystemExit as exc:
        assert exc.code == 0, (argv, exc.code)
print(" ".join(sorted(m for m in %r if m in sys.modules)) or "none")
""" % (HEAVY,)


def test_cli_and_help_import_no_study_dependency():
    import scaralab

    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join(
            [str(Path(scaralab.__file__).resolve().parents[1]), os.environ.get("PYTHONPATH", "")]
        ),
    )
    proc = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split("\n")[-2] == "none"
