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


# -- the study file ------------------------------------------------------------------------------------


def test_invalid_utf8_is_one_line(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_bytes(b'[study]\nname = "caf\xe9"\n')
    code, _, err = run(["study", str(p), "--out", str(tmp_path / "o")], capsys)
    one_line(code, err, "s.toml", "UTF-8")
    assert not (tmp_path / "o").exists()


def _cli(args, timeout):
    """The real executable in a process of its own: a FIFO or a device must not block or fill the memory."""
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2] / "src"))
    return subprocess.run(
        [sys.executable, "-c", "import sys; from scaralab.cli import main; main(sys.argv[1:])", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def test_fifo_and_device_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "study.fifo"
    os.mkfifo(fifo)
    for path in (fifo, Path("/dev/zero")):
        # a blocked open() or an unbounded read would run into the timeout (start-up takes ~1 s)
        r = _cli(["study", str(path)], timeout=60)
        one_line(r.returncode, r.stderr, str(path), "not a regular file")


def test_study_file_size_bound_is_the_robot_files(tmp_path, capsys):
    from scaralab.robot import MAX_FILE_BYTES
    from scaralab.studies.spec import MAX_STUDY_FILE_BYTES

    assert MAX_STUDY_FILE_BYTES == MAX_FILE_BYTES
    p = tmp_path / "big.toml"
    p.write_text(SMALL + "#" * MAX_STUDY_FILE_BYTES + "\n")
    code, _, err = run(["study", str(p)], capsys)
    one_line(code, err, "too large", str(MAX_STUDY_FILE_BYTES))


# -- the study file's fields ----------------------------------------------------------------------------


@pytest.fixture(autouse=True)
def _no_work(monkeypatch, request):
    """Any refusal of this file must come before the study runs: running it is a failure here, except in
    the full-disk tests, whose study runs until its files cannot be written."""
    from scaralab.studies import execution

    if request.node.name.startswith("test_full_disk"):
        return

    def forbidden(*args, **kwargs):
        raise AssertionError("the study ran: the input was not refused before any work")

    monkeypatch.setattr(execution, "run_study", forbidden)


def _bad(text, field, tmp_path, capsys):
    study = _file(tmp_path, text)
    out = tmp_path / "never"
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, field)
    assert not out.exists(), "refused before any work"


def test_grid_count_beyond_int64_with_chunk_zero(tmp_path, capsys):
    _bad(
        '[study]\nchunk = 0\n[variables]\n"payload.mass" = { grid = [0.0, 1.0, 9223372036854775807] }\n',
        "variables.payload.mass.grid[2]",
        tmp_path,
        capsys,
    )
    _bad('[study]\nchunk = 0\n[variables]\n"payload.mass" = { values = [0.0, 1.0] }\n', "study.chunk", tmp_path, capsys)


def test_grid_and_sampling_bounds_are_named_constants(tmp_path, capsys):
    from scaralab.studies.spec import MAX_GRID_POINTS, MAX_POSE_EVALUATIONS, MAX_SAMPLES, MAX_VARIANTS

    # one grid of a million points
    _bad(
        '[variables]\n"payload.mass" = { grid = [0.0, 1.0, 1000000] }\n', f"at most {MAX_GRID_POINTS}", tmp_path, capsys
    )
    # a values list one beyond the bound (the file stays far below the file-size bound)
    values = ", ".join(str(float(i)) for i in range(MAX_GRID_POINTS + 1))
    _bad(f'[variables]\n"payload.mass" = {{ values = [{values}] }}\n', f"at most {MAX_GRID_POINTS}", tmp_path, capsys)
    # the elbow-angle grid
    _bad(
        '[poses]\nq2_deg = [-120.0, 120.0, 100000000]\n[variables]\n"payload.mass" = { values = [0.0] }\n',
        "poses.q2_deg",
        tmp_path,
        capsys,
    )
    sampled = '[variables]\n"payload.mass" = { dist = "uniform", lower = 0.0, upper = 1.0 }\n'
    _bad(sampled + f"[sampling]\nn = {10**12}\n", f"sampling.n: at most {MAX_SAMPLES}", tmp_path, capsys)
    _bad(sampled + f'[sampling]\nmethod = "saltelli"\nn = {MAX_SAMPLES // 3 + 1}\n', "sampling.n", tmp_path, capsys)
    # grids each within their bound whose product is not
    side = MAX_GRID_POINTS
    _bad(
        f'[variables]\n"payload.mass" = {{ grid = [0.0, 1.0, {side}] }}\n'
        f'"link1.mass" = {{ grid = [1.0, 2.0, {side}] }}\n',
        f"at most {MAX_VARIANTS}",
        tmp_path,
        capsys,
    )
    _bad(
        f"[poses]\nq2_deg = [-120.0, 120.0, {MAX_GRID_POINTS}]\n"
        f'[variables]\n"payload.mass" = {{ grid = [0.0, 1.0, {MAX_GRID_POINTS}] }}\n'
        f'"link1.mass" = {{ grid = [1.0, 2.0, {MAX_VARIANTS // MAX_GRID_POINTS}] }}\n',
        "pose evaluations",
        tmp_path,
        capsys,
    )
    assert MAX_VARIANTS * 1 <= MAX_POSE_EVALUATIONS


def test_bounds_are_stated_in_the_study_file_documentation():
    from scaralab.studies import spec
    from scaralab.vibration.resonance import MAX_HARMONICS

    doc = (Path(__file__).resolve().parents[2] / "docs" / "studies.md").read_text()
    for name in ("MAX_GRID_POINTS", "MAX_SAMPLES", "MAX_VARIANTS", "MAX_POSE_EVALUATIONS", "MAX_STUDY_FILE_BYTES"):
        assert name in doc, name
        assert f"{getattr(spec, name):,}".replace(",", " ") in doc.replace("\u202f", " ").replace(",", " "), name
    assert "MAX_HARMONICS" in doc and f"{MAX_HARMONICS:,}".replace(",", " ") in doc.replace(",", " ")


def test_harmonics_bounded_like_the_resonance_command(tmp_path, capsys):
    from scaralab.vibration.resonance import MAX_HARMONICS

    _bad(
        '[variables]\n"payload.mass" = { values = [0.0] }\n[evaluations]\nlist = ["resonance"]\n'
        "excitation_hz = [1.0, 1.2]\nharmonics = 1000000000\n",
        f"evaluations.harmonics: at most {MAX_HARMONICS}",
        tmp_path,
        capsys,
    )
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
    brute = (
        (np.maximum(np.maximum(h * band[0] - f[..., None], f[..., None] - h * band[1]), 0.0) / f[..., None])
        .reshape(7, -1)
        .min(axis=1)
    )
    # the same operations on a subset of the same candidates: equal to rounding of one division
    np.testing.assert_allclose(_resonance_margin(f, band, MAX_HARMONICS), brute, rtol=4 * np.finfo(float).eps, atol=0.0)


UQ_BASE = '[variables]\n"payload.mass" = { dist = "uniform", lower = 0.0, upper = 1.0 }\n[sampling]\nn = 20\n'


def test_uq_methods_named_twice(tmp_path, capsys):
    _bad(UQ_BASE + '[uq]\nmethods = ["mc", "mc"]\n', "uq.methods", tmp_path, capsys)
    _bad(
        UQ_BASE + '[uq]\nmethods = ["mc"]\noutputs = ["first_frequency_hz", "first_frequency_hz"]\n',
        "uq.outputs",
        tmp_path,
        capsys,
    )


def test_variable_as_a_bare_number(tmp_path, capsys):
    _bad(
        '[variables]\n"payload.mass" = 1\n[evaluations]\nlist = ["settled_residual"]\nsettle_window_s = -1.0\n',
        "variables.payload.mass",
        tmp_path,
        capsys,
    )
    _bad('[variables]\n"payload.mass" = 0.5\n', "variables.payload.mass", tmp_path, capsys)


def test_top_level_variables_not_a_table_with_a_robot(tmp_path, capsys):
    (tmp_path / "robot.toml").write_text("[payload]\nmass = 0.5\n")
    _bad('variables = 1\n[study]\nrobot = "robot.toml"\n', "[variables]", tmp_path, capsys)


def test_distribution_reaching_an_invalid_value_one_line(tmp_path, capsys):
    _bad(
        '[variables]\n"payload.mass" = { dist = "normal", mean = 0.5, std = 1e308 }\n',
        "variables.payload.mass",
        tmp_path,
        capsys,
    )
    _bad(
        '[variables]\n"payload.mass" = { dist = "lognormal", median = 0.5, sigma_log = 1e3 }\n',
        "variables.payload.mass",
        tmp_path,
        capsys,
    )


@pytest.mark.parametrize("dist", ["[true, true]", "{ a = 1 }", "1"])
def test_distribution_name_that_is_not_a_string(tmp_path, capsys, dist):
    # found by the input fuzz test: a list or table as the name was an unhashable-type traceback
    _bad(
        f'[variables]\n"payload.mass" = {{ dist = {dist}, mean = 2.0, std = 0.4 }}\n',
        "variables.payload.mass.dist",
        tmp_path,
        capsys,
    )


def test_pce_with_more_terms_than_samples_refused(tmp_path, capsys):
    _bad(UQ_BASE + '[uq]\nmethods = ["pce"]\norder = 12\n', "uq.order", tmp_path, capsys)


def test_pce_terms_enumerated_without_the_full_product():
    """The total-degree multi-indices of order 3 in 30 parameters (5456 terms) without the 4^30 product."""
    import itertools
    import math

    import numpy as np

    from scaralab.studies.uq import _multi_indices

    # built term by term (the 4^30 product would never finish: the suite's run would hang, not pass)
    rows = _multi_indices(30, 3)
    assert rows.shape == (math.comb(33, 3), 30)
    for d, order in ((1, 4), (2, 3), (3, 2), (4, 3)):  # the same rows, the same order, as the brute force
        brute = sorted(
            (a for a in itertools.product(range(order + 1), repeat=d) if sum(a) <= order),
            key=lambda a: (sum(a), tuple(-x for x in a)),
        )
        assert np.array_equal(_multi_indices(d, order), np.array(brute)), (d, order)


# -- the scheduler --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "address",
    [
        "tcp://",
        "tcp://[",
        "tcp://:",
        "tcp://host:0",
        "tcp://host:99999",
        "tls://127.0.0.1:1",
        "ucx://host:1",
        "inproc://x",
    ],
)
def test_bad_scheduler_address_refused_before_any_work(tmp_path, capsys, address):
    study = _file(tmp_path, SMALL)
    out = tmp_path / "never"
    code, _, err = run(["study", str(study), "--scheduler", address, "--out", str(out)], capsys)
    one_line(code, err, "scheduler", repr(address))
    assert not out.exists()


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # the server's log is not the command's stderr
        pass


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_scheduler_port_with_another_server_times_out_on_one_line(tmp_path, capsys, monkeypatch):
    from scaralab.studies import execution

    default = execution.SCHEDULER_CONNECT_TIMEOUT_S
    assert default <= 10.0
    monkeypatch.setattr(execution, "SCHEDULER_CONNECT_TIMEOUT_S", 1.0)  # the test's bound; the default is 10 s
    import distributed  # noqa: F401  loaded before the clock starts: the wait measured is the connection's

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        study = _file(tmp_path, SMALL)
        out = tmp_path / "o"
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        t0 = time.perf_counter()
        code, _, err = run(["study", str(study), "--scheduler", address, "--out", str(out)], capsys)
        elapsed = time.perf_counter() - t0
    finally:
        server.shutdown()
        server.server_close()
    one_line(code, err, "scheduler", address)
    # the 1 s bound took effect (not the default, not forever), with room for a loaded machine
    assert elapsed < 0.8 * default, f"waited {elapsed:.1f} s for a 1 s connect bound (default {default} s)"
    assert not out.exists(), "the folder the study created is removed again"


def test_scheduler_closed_port_refused_on_one_line(tmp_path, capsys, monkeypatch):
    from scaralab.studies import execution

    default = execution.SCHEDULER_CONNECT_TIMEOUT_S
    monkeypatch.setattr(execution, "SCHEDULER_CONNECT_TIMEOUT_S", 1.0)
    import distributed  # noqa: F401  loaded before the clock starts: the wait measured is the connection's

    study = _file(tmp_path, SMALL)
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.perf_counter()
    code, _, err = run(["study", str(study), "--scheduler", address], capsys)
    one_line(code, err, "scheduler", address)
    assert time.perf_counter() - t0 < 0.8 * default, "the 1 s connect bound took effect"


# -- the output folder ------------------------------------------------------------------------------------


def test_out_name_too_long(tmp_path, capsys):
    study = _file(tmp_path, SMALL)
    out = tmp_path / ("x" * 300)
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, "--out", "too long")


def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_full_disk_at_the_store_layout_leaves_nothing(tmp_path, capsys, monkeypatch):
    import xarray as xr

    monkeypatch.setattr(xr.Dataset, "to_zarr", _full_disk)
    study = _file(tmp_path, SMALL)
    out = tmp_path / "new" / "out"
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, "--out", "No space left on device", "nothing was kept")
    assert not (tmp_path / "new").exists(), "the folders the study created are removed"


def test_full_disk_while_writing_blocks_keeps_the_store_for_resume(tmp_path, capsys, monkeypatch):
    import zarr

    real = zarr.Array.__setitem__
    calls = [0]

    def fill(self, key, value):
        calls[0] += 1
        if calls[0] > 3:
            _full_disk()
        return real(self, key, value)

    study = _file(tmp_path, SMALL.replace('name = "small"', 'name = "small"\nchunk = 1'))
    out = tmp_path / "out"
    monkeypatch.setattr(zarr.Array, "__setitem__", fill)
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, "--out", "No space left on device", "--resume", "kept")
    assert (out / "study.zarr").is_dir()
    monkeypatch.setattr(zarr.Array, "__setitem__", real)
    code, _, err = run(["study", str(study), "--out", str(out), "--resume"], capsys)
    assert code == 0, err


def test_full_disk_at_the_final_files_keeps_the_finished_store(tmp_path, capsys, monkeypatch):
    from scaralab import outputs
    from scaralab.errors import OutputError

    study = _file(tmp_path, SMALL)
    out = tmp_path / "out"
    monkeypatch.setattr(
        outputs.OutputDir,
        "commit",
        lambda self: (_ for _ in ()).throw(OutputError("--out", out, "cannot write (No space left on device)")),
    )
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    one_line(code, err, "--out", "No space left on device", "--resume")
    assert (out / "study.zarr").is_dir()
