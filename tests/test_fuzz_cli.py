"""Property-based fuzz test of the whole command line (issue 10).

Every command is discovered from the typer app, so a new command is fuzzed without
touching this file.  Each case runs in process, through typer's test runner
(``CliRunner.isolation`` captures stdout and stderr) and ``scaralab.cli.main``, with:

* options: numbers (0, negative, tiny, huge, nan, inf, overflowing integers), words,
  empty strings, lists of the wrong length, and the valid choices of each option;
* robot files: the full robot of docs/robot-file.md mutated (a missing table, a wrong type, nan/inf,
  huge and tiny values, an unknown key), garbage bytes, invalid UTF-8, an empty file,
  a directory, deeply nested TOML;
* CSV inputs (``--history``, ``--table``): valid, garbage and invalid UTF-8.

Every case must end with exit 0 (strict JSON on stdout with ``--json``), exit 1
(``verify`` only) or exit 2 with exactly one line on stderr, ``error: ...``, naming
an option, an argument or a robot field -- never a traceback and never a hang
(a per-case alarm turns a hang into a failure).

Cheap option values are the base of every case (small grids, short durations), so
about 2,000 cases run in well under a minute.  The heavy commands (``report``,
``verify``, ``shaper-compare``, and ``move`` after planning) are fuzzed on their validation
path only: their long library call is replaced by a stub that ends the case once validation
has passed.
Set ``SCARALAB_FUZZ_EXAMPLES=N`` for N examples per test instead of the default.
"""

from __future__ import annotations

import json
import os
import re
import signal
import string
import sys
from pathlib import Path

import pytest
import tomli_w
import typer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from scaralab.cli import app, main

GROUP = typer.main.get_command(app)
COMMANDS = sorted(GROUP.commands)

_OPT_IN = int(os.environ.get("SCARALAB_FUZZ_EXAMPLES", "0"))
OPTION_EXAMPLES = _OPT_IN or 1500
ROBOT_EXAMPLES = _OPT_IN or 600
CASE_TIMEOUT_S = 20.0  # a case slower than this is a hang (the slowest valid cheap case takes well under 1 s)

# Base options: cheap values for every command; a case overrides some of them.
BASE: dict[str, dict[str, str]] = {
    "workspace": {"--n": "5", "--pixels": "11"},
    "trajectory": {"--dt": "0.1"},
    "response": {"--t-end": "1", "--dt": "0.05"},
    "frf": {"--points": "20"},
    "sweep": {"--param": "link2.mass", "--values": "1,2"},
    "resonance": {"--excitation-hz": "0.1"},
    "modal-map": {"--grid": "5", "--q2-points": "5"},
    "move": {"--from": "1.2,0", "--to": "1.2,0.05", "--duration": "0.1", "--settle-window": "0.1"},
    "shaper-compare": {"--no-robustness": ""},
    "verify": {"--quick": ""},
    "report": {"--quick": ""},
    "cycle-time": {"--robot": "scara-600"},  # a preset with motor data: the validation reaches the stub
}
# Heavy library calls replaced by a stub (module, attribute, kind): "stop" ends the case there;
# "plan" runs the real planning (every check of the move) and ends the case before the simulation
# (which proves settling and may run for seconds: covered by the control tests).
STUBS: dict[str, tuple[str, str, str]] = {
    "report": ("scaralab.report", "generate_report", "stop"),
    "verify": ("scaralab.verify.suite", "run_verification", "stop"),
    "shaper-compare": ("scaralab.control.comparison", "compare_methods", "stop"),
    "move": ("scaralab.control.moves.run", "plan_move", "plan"),  # run_move plans through it
    "cycle-time": ("scaralab.control.cycle_time", "compare_cycle_times", "stop"),
    "residual-map": ("scaralab.control.residual_map", "residual_map", "stop"),
}
# Valid choices of the word options (a case draws them as often as garbage).
CHOICES: dict[str, list[str]] = {
    "--model": ["paper", "pendulum", "flexible-joint", "flexible-joint-4dof", "rigid"],
    "--branch": ["elbow-down", "elbow-up", "both"],
    "--method": ["closed-form", "paper"],
    "--path": ["circle", "line", "pick-and-place", "standard-cycle"],
    "--law": ["constant", "trapezoidal", "cubic", "quintic", "s-curve"],
    "--convention": ["absolute", "joint"],
    "--psd": ["white", "band", "table"],
    "--forcing": ["corrected", "printed", "both"],
    "--shaper": ["none", "zv", "zvd", "ei"],
    "--controller": ["pd", "preview"],
    "--feedforward": ["none", "motor", "rigid"],
    "--cycle": ["standard"],
    "--damping-mode": ["add", "replace"],
    "--param": ["link1.mass", "link2.length", "payload.mass", "joints.stiffness", "drives.kp", "gravity",
                "limits.q2", "link1", "nosuch.field", "name"],
    "--param2": ["link1.mass", "payload.mass", "link1.mass.x"],
}
NUMBERS = ["0", "-0", "1", "-1", "0.5", "2", "-3.5", "10", "90", "1e-9", "1e-320", "-1e-320", "1e300", "1e308",
           "-1e308", "nan", "-nan", "inf", "-inf", "99999999999999999999", "3000000000", "4001", "-2147483649",
           "abc", "", " ", "1,2", "0x10", "1e", "--", "1_0"]
LISTS = ["1", "0.1", "1,2", "0,0", "-1,0.5", "1.2,0.5", "1,2,3", "1,2,3,4", "0.2,3,5", "1,1,1", "a,b", ",", "",
         "nan,1", "1,inf", "1e308,1e308", "1e308,1e308,3", "1e-320,1e-320", "0,1,5", "1,,2", "1e300,1e300",
         "1,2,99999999999999999999", "0.1,0.2,1e9", "-1,-2", "2,1"]
ROBOT_FIELDS = ("link1", "link2", "quill", "tool", "payload", "limits", "joints", "drives", "gravity", "name")
FLAG_RE = re.compile(r"--[a-z0-9][a-z0-9-]*")

FULL_ROBOT = {
    "name": "fuzz arm", "gravity": 9.81,
    "link1": {"mass": 1.0, "length": 1.0, "com": 0.5, "inertia_zz": 0.083},
    "link2": {"mass": 1.0, "length": 1.0, "com": 0.5, "inertia_zz": 0.083},
    "quill": {"stroke": 0.2, "mass": 0.0, "inertia_zz": 0.0},
    "tool": {"mass": 0.0, "inertia_zz": 0.0},
    "payload": {"mass": 0.0, "inertia_zz": 0.0, "offset": 0.0},
    "limits": {"q1_deg": [-180.0, 180.0], "q2_deg": [-180.0, 180.0], "yaw_deg": [-360.0, 360.0]},
    "joints": {"stiffness": [1000.0, 1000.0], "damping": [0.0, 0.0]},
    "drives": {"rotor_inertia": [1e-4, 5e-5], "gear_ratio": [50.0, 50.0], "kp": [4000.0, 2000.0], "kd": [80.0, 40.0]},
}
BAD_VALUES = ["2.5", True, False, [True, True], [], [1.0, 2.0, 3.0], {}, {"a": 1}, float("nan"), float("inf"),
              float("-inf"), 1e308, -1e308, 1e-320, -1.0, 0.0, 0, 1e12, 1e-12, 720.0, [-720.0, 720.0],
              [-1e308, 1e308], [0.0, 0.0], [1e308, 1e308], [1e-320, 1e-320], 99999999999999999999, "nan"]


class ValidationPassed(Exception):
    """Raised by a stubbed heavy call: every check before it passed."""


class Hang(Exception):
    """Raised by the per-case alarm."""


STUB_CALLS: dict[str, int] = {}


def _stop(command):
    def stop(*_a, **_k):
        STUB_CALLS[command] = STUB_CALLS.get(command, 0) + 1
        raise ValidationPassed

    return stop


def _short_plans_only(real, command):
    def plan(*args, **kwargs):
        STUB_CALLS[command] = STUB_CALLS.get(command, 0) + 1
        real(*args, **kwargs)
        raise ValidationPassed

    return plan


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Fixed input files: robot-file edge cases and CSV tables."""
    d = tmp_path_factory.mktemp("fuzz")
    out = {}

    def put(name, data: bytes):
        (d / name).write_bytes(data)
        out[name] = str(d / name)

    put("empty.toml", b"")
    put("garbage.toml", bytes(range(256)) * 3)
    put("latin1.toml", "name = \"bras \xe9lev\xe9\"\n".encode("latin-1"))
    put("nested.toml", b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n")
    put("nested_tables.toml", b"link1 = " + b"{a = " * 3000 + b"1" + b"}" * 3000 + b"\n")
    put("not_toml.toml", b"[link1\nmass = \n")
    put("full.toml", tomli_w.dumps(FULL_ROBOT).encode())
    put("industrial.toml", (Path(__file__).resolve().parent / "data" / "industrial-600.toml").read_bytes())
    put("history.csv", b"t_s,force_n\n0,0\n0.1,1\n0.2,0\n0.3,-1\n0.4,0\n")
    put("psd.csv", b"freq_hz,psd_n2_per_hz\n0.1,0.01\n1,0.01\n5,0.001\n")
    put("bad.csv", b"1,2\nx,y,z\n")
    put("nan.csv", b"0,nan\n1,inf\n")
    put("uneven.csv", b"0,0\n0.1,1\n0.5,2\n")
    put("utf16.csv", "0,1\n1,2\n".encode("utf-16"))
    (d / "a_dir").mkdir()
    out["a_dir"] = str(d / "a_dir")
    out["missing"] = str(d / "missing.toml")
    out["_dir"] = str(d)
    return out


def _robot_variant(data: st.DataObject) -> dict:
    robot = json.loads(json.dumps(FULL_ROBOT))
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        kind = data.draw(st.sampled_from(["drop_table", "drop_key", "bad_value", "unknown_key", "bad_table"]))
        table = data.draw(st.sampled_from(sorted(k for k in robot if isinstance(robot[k], dict)) or ["link1"]))
        if kind == "drop_table":
            robot.pop(table, None)
        elif kind == "unknown_key":
            robot.setdefault(table, {})["colour"] = 1.0
        elif kind == "bad_table":
            robot[table] = data.draw(st.sampled_from([1.0, "x", [1.0, 2.0], True]))
        elif isinstance(robot.get(table), dict) and robot[table]:
            key = data.draw(st.sampled_from(sorted(robot[table])))
            if kind == "drop_key":
                robot[table].pop(key)
            else:
                robot[table][key] = data.draw(st.sampled_from(BAD_VALUES))
        if data.draw(st.booleans()):
            robot[data.draw(st.sampled_from(["gravity", "name"]))] = data.draw(st.sampled_from(BAD_VALUES))
    return robot


def _option_value(data: st.DataObject, param, files) -> str | None:
    flag = max(param.opts, key=len)
    if flag in ("--config",):
        return data.draw(st.sampled_from([files[k] for k in ("empty.toml", "garbage.toml", "latin1.toml",
                                                            "nested.toml", "nested_tables.toml", "not_toml.toml",
                                                            "full.toml", "industrial.toml", "a_dir", "missing")]))
    if flag in ("--history", "--table"):
        return data.draw(st.sampled_from([files[k] for k in ("history.csv", "psd.csv", "bad.csv", "nan.csv",
                                                            "uneven.csv", "utf16.csv", "garbage.toml", "latin1.toml",
                                                            "empty.toml", "a_dir", "missing")]))
    if flag in ("--out", "--output"):
        return None  # output writing is covered by its own tests
    pool = list(CHOICES.get(flag, []))
    if isinstance(param.default, (int, float)) and not isinstance(param.default, bool):
        pool = pool + NUMBERS
    elif param.default is None or isinstance(param.default, str):
        pool = pool + LISTS + NUMBERS[:20] + ["x"]
    return data.draw(st.sampled_from(pool or NUMBERS), label=flag)


def _outputs(command: str, files) -> dict[str, str]:
    """Output paths of the commands that must write (inside the test's folder, never the working directory)."""
    if command == "export-mjcf":
        return {"--output": os.path.join(files["_dir"], "fuzz.xml")}
    if command == "export-ss":
        return {"--output": os.path.join(files["_dir"], "fuzz.npz")}
    if command == "export-urdf":
        return {"--output": os.path.join(files["_dir"], "fuzz.urdf")}
    if command == "report":
        return {"--out": os.path.join(files["_dir"], "fuzz-report")}
    return {}


def _build_args(data: st.DataObject, command: str, files) -> list[str]:
    cmd = GROUP.commands[command]
    args = [command]
    positional = [p for p in cmd.params if not p.opts[0].startswith("-")]
    options = [p for p in cmd.params if p.opts[0].startswith("-") and p.name not in ("out",)]
    values: dict[str, str | None] = dict(BASE.get(command, {}))
    values.update(_outputs(command, files))
    chosen = data.draw(st.lists(st.sampled_from(options), max_size=3, unique_by=lambda p: p.name), label="options")
    for p in chosen:
        flag = max(p.opts, key=len)
        if getattr(p, "is_flag", False):
            names = list(p.opts) + list(p.secondary_opts)
            values.pop(flag, None)
            values[data.draw(st.sampled_from(names))] = ""
        else:
            v = _option_value(data, p, files)
            if v is None:
                continue
            values[flag] = v
    if data.draw(st.booleans(), label="json") and any(max(p.opts, key=len) == "--json" for p in options):
        values["--json"] = ""
    for flag, v in values.items():  # --flag=value: an empty value or "-1" stays the option's value
        args.append(flag if v == "" and _is_flag(cmd, flag) else f"{flag}={v}")
    if positional:
        args.append("--")
        for p in positional:
            args.append(data.draw(st.sampled_from(["0", "1", "-1", "0.5", "1.2", "30", "-45", "1e308", "nan", "inf",
                                                   "1e-320", "2", "3", "abc", ""]), label=p.name))
    return args


_REAL: dict[tuple[str, str], object] = {}


def _is_flag(cmd, flag: str) -> bool:
    return any(flag in list(p.opts) + list(p.secondary_opts) and getattr(p, "is_flag", False) for p in cmd.params)


def _run(args: list[str], monkeypatch) -> tuple[object, str, str]:
    command = args[0]
    if command in STUBS:
        import importlib

        module, attr, kind = STUBS[command]
        mod = importlib.import_module(module)
        real = _REAL.setdefault((module, attr), getattr(mod, attr))
        monkeypatch.setattr(mod, attr, _stop(command) if kind == "stop" else _short_plans_only(real, command))

    def alarm(_sig, _frame):
        raise Hang(f"no answer within {CASE_TIMEOUT_S} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
    runner = CliRunner()
    code: object = 0
    try:
        with runner.isolation() as (out, err, _mixed):
            try:
                main(args)
            except SystemExit as exc:
                code = exc.code
            except ValidationPassed:
                code = "validation passed"
            except BaseException as exc:  # noqa: BLE001 -- any other exception is the finding
                import traceback

                code = f"exception {type(exc).__name__}"
                sys.stderr.write(traceback.format_exc())
            sys.stdout.flush()
            sys.stderr.flush()
            stdout, stderr = out.getvalue().decode(), err.getvalue().decode()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, stdout, stderr


def _strict_json(text: str):
    def bad(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=bad)


def check_case(args: list[str], code, stdout: str, stderr: str) -> None:
    shown = " ".join(repr(a) if (not a or set(a) - set(string.printable) or " " in a) else a for a in args)
    where = f"scaralab {shown}\nexit {code}\nstderr: {stderr[-3000:]}"
    assert "Traceback" not in stderr, where
    if code == "validation passed":
        return
    assert code in (0, 1, 2), where
    if code == 1:
        assert args[0] == "verify", where
    if code == 0:
        if "--json" in args:
            try:
                _strict_json(stdout)
            except ValueError as exc:
                raise AssertionError(f"{where}\nstdout is not strict JSON: {exc}\n{stdout[:2000]}") from None
        return
    if code == 2:
        lines = stderr.strip("\n").split("\n")
        assert len(lines) == 1 and lines[0].startswith("error: "), where
        message = lines[0]
        names = set(FLAG_RE.findall(" ".join(args))) | {"--config"}
        cmd = GROUP.commands.get(args[0])
        if cmd is not None:
            names |= {n for p in cmd.params if not p.opts[0].startswith("-") for n in (f"'{p.name}'", p.name.upper())}
            names |= {o for p in cmd.params for o in p.opts if o.startswith("--")}

        given = [v for a in args[args.index("--") + 1:] for v in (a, str(Path(a)))] if "--" in args else []
        named = (any(n in message for n in names) or any(f in message for f in ROBOT_FIELDS)
                 or any(message.startswith(f"error: {v}:") for v in given)  # a positional input named by its value
                 or "target" in message or "No such command" in message)
        assert named, f"{where}\nthe message names no option, argument or field"


@settings(max_examples=OPTION_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_fuzz_every_command_option(data, files, monkeypatch):
    command = data.draw(st.sampled_from(COMMANDS), label="command")
    args = _build_args(data, command, files)
    check_case(args, *_run(args, monkeypatch))


@settings(max_examples=ROBOT_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_fuzz_mutated_robot_files(data, files, monkeypatch, tmp_path_factory):
    robot = _robot_variant(data)
    path = os.path.join(files["_dir"], "mutated.toml")
    try:
        text = tomli_w.dumps(robot)
    except (TypeError, ValueError):  # tomli_w cannot write this mutation: write it by hand
        text = "\n".join(f"{k} = {json.dumps(v)}" for k, v in robot.items() if not isinstance(v, dict))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    command = data.draw(st.sampled_from(COMMANDS), label="command")
    cmd = GROUP.commands[command]
    if not any(max(p.opts, key=len) == "--config" for p in cmd.params):
        return
    args = [command, "--config", path]
    for flag, v in BASE.get(command, {}).items():
        args += [flag] + ([v] if v else [])
    for flag, v in _outputs(command, files).items():
        args += [flag, v]
    if command in ("fk",):
        args += ["30", "45"]
    if command in ("ik",):
        args += ["1.2", "0.5"]
    if data.draw(st.booleans(), label="json") and command not in ("report",):
        args.append("--json")
    check_case(args, *_run(args, monkeypatch))


def test_fuzz_covers_every_command():
    """The option fuzz draws from every command of the app (a new command is fuzzed too)."""
    assert set(COMMANDS) == set(GROUP.commands) and len(COMMANDS) >= 16
    import importlib

    for command, (module, attr, _kind) in STUBS.items():
        assert command in GROUP.commands, f"stubbed command {command} no longer exists"
        assert hasattr(importlib.import_module(module), attr), f"{module}.{attr} (the stub of {command}) is gone"


def test_fuzz_stubs_are_reached(files, monkeypatch):
    """Each stub is called by its command's base case (else the heavy run would be fuzzed for real)."""
    for command in STUBS:
        args = [command]
        for flag, v in {**BASE.get(command, {}), **_outputs(command, files)}.items():
            args += [flag] + ([v] if v else [])
        before = STUB_CALLS.get(command, 0)
        code, _out, err = _run(args, monkeypatch)
        assert STUB_CALLS.get(command, 0) > before, f"{command}: the stub was not called (exit {code}: {err})"
