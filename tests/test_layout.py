"""The house layout (issue 11): wings, their exports, and the one-way dependency graph."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import scaralab

PKG = Path(scaralab.__file__).parent
WINGS = ["kernels", "kinematics", "models", "vibration", "control", "verify", "studies", "catalogue"]
#: the bottom layer: the compiled kernels of every wing, importing nothing of scaralab outside their room
BOTTOM = "kernels"
#: lower layers never import these at module level (a ``.plot()`` imports plotting lazily)
UPPER = ("scaralab.plotting", "scaralab.report", "scaralab.cli")
README = Path(__file__).resolve().parents[1] / "README.md"


def test_top_level_holds_only_the_robot_the_errors_and_the_outputs():
    # outputs: how every file is written (issue 10), shared by verify/mjcf, report and cli like errors
    flat = sorted(p.stem for p in PKG.glob("*.py"))
    assert flat == ["__init__", "__main__", "errors", "robot"]  # __main__: python -m scaralab
    assert sorted(p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()) == sorted(
        WINGS + ["outputs", "plotting", "report", "cli"])


@pytest.mark.parametrize("wing", WINGS)
def test_wing_exports_resolve_to_their_modules(wing):
    mod = importlib.import_module(f"scaralab.{wing}")
    assert mod.__doc__ and len(mod.__doc__.strip().splitlines()) >= 2, "each wing says what it does"
    for name in mod.__all__:
        obj = getattr(mod, name)
        sub = importlib.import_module(f"scaralab.{wing}.{mod._EXPORTS[name]}")
        assert getattr(sub, name) is obj
    with pytest.raises(AttributeError):
        mod.no_such_name  # noqa: B018 (the attribute access is the test)


def _module_level_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    names = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import (the house uses absolute imports)"
            names.append(node.module or "")
        elif isinstance(node, ast.Import):
            names += [a.name for a in node.names]
    return names


def test_numerics_never_import_plotting_report_or_cli_at_module_level():
    for wing in WINGS:
        for path in (PKG / wing).rglob("*.py"):
            for name in _module_level_imports(path):
                assert not name.startswith(UPPER), f"{path.relative_to(PKG)} imports {name}"
    for path in (PKG / "outputs").rglob("*.py"):  # every layer writes through outputs: it draws nothing either
        for name in _module_level_imports(path):
            assert not name.startswith(UPPER + ("matplotlib",)), f"{path.relative_to(PKG)} imports {name}"
    for path in (PKG / "plotting").rglob("*.py"):
        for name in _module_level_imports(path):
            assert not name.startswith(("scaralab.report", "scaralab.cli")), f"{path} imports {name}"


def test_every_module_imports():
    for info in pkgutil.walk_packages(scaralab.__path__, "scaralab."):
        importlib.import_module(info.name)


def test_readme_library_example_runs():
    text = README.read_text()
    block = re.search(r"## Library\n\n```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["sol"].valid.tolist() == [True, False]


#: the one-line reason a function-local import must give (issue 11): a cycle, a heavy optional dependency,
#: or (cli/ only) the start-up time of the command line
LOCAL_REASON = re.compile(r"#\s*local:\s*(cycle with scaralab\.[\w.]+|heavy \([^)]+\)|start-up\b)")


def test_function_local_imports_say_why():
    missing = []
    for path in sorted(PKG.rglob("*.py")):
        lines = path.read_text().splitlines()
        tree = ast.parse("\n".join(lines))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if not isinstance(node, (ast.Import, ast.ImportFrom)):
                    continue
                near = lines[node.lineno - 1: node.end_lineno] + ([lines[node.lineno - 2]] if node.lineno > 1 else [])
                reason = next((m for m in map(LOCAL_REASON.search, near) if m), None)
                rel = path.relative_to(PKG)
                if reason is None or (reason.group(1).startswith("start-up") and rel.parts[0] != "cli"):
                    missing.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert not missing, ("function-local imports without '# local: cycle with scaralab.X' or "
                         "'# local: heavy (NAME)' (cli/: '# local: start-up'):\n" + "\n".join(sorted(set(missing))))


def _private(name: str) -> bool:
    """A leading underscore, not a dunder (``__version__``, ``__init__``)."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _every_scaralab_import(path: Path) -> list[tuple[int, str, str]]:
    """Each scaralab import of ``path``, module or function level: (line, module, imported name or "")."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "scaralab":
            out += [(node.lineno, node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name, "") for a in node.names if a.name.split(".")[0] == "scaralab"]
    return out


def _room(rel: Path) -> str:
    """The wing (or top-level module) a file of the package belongs to."""
    return rel.parts[0].removesuffix(".py")


def test_no_private_name_crosses_the_wings():
    # a private name (a module or an attribute with a leading underscore) is its wing's own business: another
    # wing imports only public names, at module level or inside a function alike
    crossing = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG)
        for line, module, name in _every_scaralab_import(path):
            parts = module.split(".")[1:]
            target = parts[0] if parts else name  # ``from scaralab import kinematics``: the wing is the name
            if target == _room(rel):
                continue
            if any(map(_private, parts)) or _private(name):
                crossing.append(f"{rel}:{line}: {module}{'.' + name if name else ''}")
    assert not crossing, "private names imported from another wing:\n" + "\n".join(crossing)


def test_the_kernels_import_nothing_above_them():
    # the bottom layer: numpy, numba (inside a function) and the standard library, and each other
    above = []
    paths = sorted((PKG / BOTTOM).rglob("*.py"))
    assert {p.stem for p in paths} >= {"__init__", "engine", "trig", "kinematics", "modal", "arm", "series", "warm"}
    for path in paths:
        for line, module, name in _every_scaralab_import(path):
            if not (module == f"scaralab.{BOTTOM}" or module.startswith(f"scaralab.{BOTTOM}.")):
                above.append(f"{path.relative_to(PKG)}:{line}: {module}{'.' + name if name else ''}")
    assert not above, "the kernels import a layer above them:\n" + "\n".join(above)


def test_the_numba_kernels_live_only_in_the_kernels_room():
    # one room compiles: no module outside it names numba (the report preloads it by name, as a string)
    outside = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG)
        if _room(rel) == BOTTOM:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            outside += [f"{rel}:{node.lineno}: {n}" for n in names if n.split(".")[0] in ("numba", "llvmlite")]
    assert not outside, "numba imported outside scaralab.kernels:\n" + "\n".join(outside)


def test_importing_the_kernels_does_not_import_numba():
    # the compiled loops load numba on their first compiled call (or warm_up), never on import: a command
    # that evaluates a few poses runs them interpreted and never pays numba's import
    import subprocess
    import sys

    code = ("import sys, importlib, pkgutil, scaralab.kernels as k\n"
            "for info in pkgutil.walk_packages(k.__path__, 'scaralab.kernels.'):\n"
            "    importlib.import_module(info.name)\n"
            "assert callable(k.warm_up)\n"
            "print('numba' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=_env_with_this_source())
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "False"


def test_warm_up_loads_every_kernel_once():
    # after warm_up every compiled loop has a compiled specialisation, and the library's calls of any size
    # run compiled (no interpretation) -- the report's workers inherit this state from the main process
    from scaralab.kernels import arm, engine, modal, series, trig, warm_up

    warm_up()
    loops = engine.compiled(trig)
    assert set(loops) >= set(trig.LOOPS) and all(loops[name].signatures for name in trig.LOOPS)
    assert engine.compiled(modal)["modal2_loop"].signatures
    assert len(arm.fd_compiled().signatures) >= 2  # the rigid arm's contiguous and the plant's strided columns
    assert series.series_compiled().signatures
    before = {name: len(loops[name].signatures) for name in trig.LOOPS}
    warm_up()  # a second call: nothing new
    assert before == {name: len(loops[name].signatures) for name in trig.LOOPS}


def _env_with_this_source() -> dict:
    import os

    src = str(PKG.parent)
    return dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH", "")) if p))
