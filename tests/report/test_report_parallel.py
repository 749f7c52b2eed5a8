"""The report's sections in worker processes (scaralab.report.parallel): the default, the workers' BLAS, the
interactive figures made in the workers, and the fallbacks to this process."""

import os

import pytest

from scaralab.report import ReportOptions, Section, write_report
from scaralab.report import parallel
from scaralab.robot import Scara, load_preset

ROBOT_SECTION = "scaralab.report.robot_section:robot_section"
_PARENT = os.getpid()


def _blas_section(robot, options):
    from threadpoolctl import threadpool_info

    threads = max((p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"), default=1)
    return Section(title="BLAS", html="<p>blas</p>", summary={"blas_threads": threads, "pid": os.getpid()})


def _signals_section(robot, options):
    import signal

    return Section(title="Signals", html="<p>signals</p>",
                   summary={"sigterm": str(signal.getsignal(signal.SIGTERM)), "sigint": str(signal.getsignal(signal.SIGINT))})


def _interactive_section(robot, options):
    import plotly.graph_objects as go
    from matplotlib.figure import Figure

    fig = Figure(layout="constrained")
    fig.subplots().plot([0.0, 1.0], [robot.link1.length, robot.link2.length], label="links")
    live = go.Figure(go.Scatter(x=[0.0, 1.0], y=[robot.link1.length, robot.link2.length], name="links"))
    return Section(title="Interactive", html="<p>{{figure:links}}</p>", figures={"links": fig},
                   captions={"links": "the two link lengths [m]"}, interactive={"links": lambda: live})


def _dies_in_a_worker(robot, options):
    if os.getpid() != _PARENT:  # a worker killed (as by the out-of-memory killer) while building this section
        os._exit(3)
    return Section(title="Survivor", html="<p>built here</p>", data={"survivor.csv": "1\n"})


BLAS = f"{__name__}:_blas_section"
INTERACTIVE = f"{__name__}:_interactive_section"
DIES = f"{__name__}:_dies_in_a_worker"
SIGNALS = f"{__name__}:_signals_section"


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_one_worker_per_usable_core_by_default(monkeypatch):
    monkeypatch.delenv(parallel.WORKERS_ENV, raising=False)
    monkeypatch.setattr(parallel, "usable_cores", lambda: 2)
    monkeypatch.setattr(parallel.sys, "platform", "darwin")
    assert parallel.report_workers(9) == 1  # forked workers by default on Linux only
    monkeypatch.setattr(parallel.sys, "platform", "linux")
    assert parallel.report_workers(9) == 2
    assert parallel.report_workers(1) == 1
    monkeypatch.setattr(parallel, "usable_cores", lambda: 1)
    assert parallel.report_workers(9) == 1  # one core: built in this process
    monkeypatch.setenv(parallel.WORKERS_ENV, "3")
    assert parallel.report_workers(9) == 3 and parallel.report_workers(2) == 2
    monkeypatch.setenv(parallel.WORKERS_ENV, "1")
    assert parallel.report_workers(9) == 1
    assert parallel.usable_cores() >= 1


def test_workers_run_blas_on_one_thread():
    built = dict(parallel.built_sections(Scara.paper(), ReportOptions(quick=True), [BLAS, ROBOT_SECTION], workers=2))
    summary = built[BLAS].summary
    assert summary["pid"] != os.getpid()
    assert summary["blas_threads"] == parallel.WORKER_BLAS_THREADS


def test_workers_leave_an_interruption_to_the_main_process(monkeypatch):
    # the main process's handlers (outputs.DirectoryBuild turns SIGTERM into an exception) are not inherited: a
    # SIGTERM stops a worker, Ctrl-C (sent to the whole process group) is the main process's to handle
    import signal

    def handler(signum, frame):
        raise RuntimeError("main process handler")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        built = dict(parallel.built_sections(Scara.paper(), ReportOptions(quick=True), [SIGNALS, ROBOT_SECTION],
                                             workers=2))
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert built[SIGNALS].summary == {"sigterm": str(signal.SIG_DFL), "sigint": str(signal.SIG_IGN)}


@pytest.mark.parametrize("static", [False, True])
def test_interactive_figures_are_made_in_the_worker_and_write_the_same_page(tmp_path, monkeypatch, static):
    robot = load_preset("scara-400")
    options = ReportOptions(quick=True, static=static)
    specs = [ROBOT_SECTION, INTERACTIVE]
    built = dict(parallel.built_sections(robot, options, specs, workers=2))
    live = built[INTERACTIVE].interactive
    if static:
        assert live == {}  # a static page has no interactive figure: none is made
    else:
        div = live["links"]()
        assert isinstance(div, str) and div.startswith("<div class='plotly-fig'>") and "plotly-links" in div
    monkeypatch.setenv(parallel.WORKERS_ENV, "1")
    serial = write_report(robot, tmp_path / "one", options, sections=specs).parent
    monkeypatch.setenv(parallel.WORKERS_ENV, "2")
    other = write_report(robot, tmp_path / "two", options, sections=specs).parent
    assert _files(other) == _files(serial)
    assert ("plotly-links" in (other / "report.html").read_text()) is not static


def test_a_section_whose_worker_dies_is_built_in_this_process(tmp_path, monkeypatch):
    monkeypatch.setenv(parallel.WORKERS_ENV, "2")
    out = write_report(Scara.paper(), tmp_path / "rep", ReportOptions(quick=True), sections=[ROBOT_SECTION, DIES]).parent
    assert (out / "data" / "survivor.csv").read_text() == "1\n"
    assert "built here" in (out / "report.html").read_text()


def test_no_process_pool_builds_the_sections_here(tmp_path, monkeypatch):
    def refused(*args, **kwargs):
        raise OSError("no semaphores here")

    monkeypatch.setattr(parallel, "ProcessPoolExecutor", refused)
    built = list(parallel.built_sections(Scara.paper(), ReportOptions(quick=True), [ROBOT_SECTION, BLAS], workers=2))
    assert [spec for spec, _ in built] == [ROBOT_SECTION, BLAS]
    assert built[1][1].summary["pid"] == os.getpid()


def test_the_report_command_leaves_its_heap_to_the_system_at_exit(tmp_path, monkeypatch):
    import atexit
    import gc

    from scaralab.cli import main

    registered = []
    monkeypatch.setattr(atexit, "register", lambda f, *a, **k: registered.append(f) or f)
    with pytest.raises(SystemExit) as done:
        main(["report", "--quick", "--sections", "robot", "--out", str(tmp_path / "rep")])
    assert done.value.code == 0 and (tmp_path / "rep" / "report.html").exists()
    assert gc.freeze in registered  # no last garbage collection of the written report's objects at exit
    registered.clear()
    with pytest.raises(SystemExit) as done:
        main(["report", "--sections", "nonsense", "--out", str(tmp_path / "bad")])
    assert done.value.code == 2 and gc.freeze not in registered  # only once a report is written


@pytest.mark.parametrize("value", ["abc", "0", "-2", "1.5"])
def test_a_bad_worker_count_is_refused_by_name_before_any_work(value, monkeypatch, tmp_path, capsys):
    from scaralab.cli import main

    monkeypatch.setenv(parallel.WORKERS_ENV, value)
    with pytest.raises(SystemExit) as exc:
        main(["report", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1
    assert "SCARALAB_REPORT_WORKERS" in err[0] and "positive integer" in err[0]
    assert not (tmp_path / "r").exists()  # refused before the folder was made
