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
WINGS = ["kinematics", "models", "vibration", "control", "verify", "studies"]
#: lower layers never import these at module level (a ``.plot()`` imports plotting lazily)
UPPER = ("scaralab.plotting", "scaralab.report", "scaralab.cli")
README = Path(__file__).resolve().parents[1] / "README.md"


def test_top_level_holds_only_the_robot_the_errors_and_the_outputs():
    # outputs: how every file is written (issue 10), shared by verify/mjcf, report and cli like errors
    flat = sorted(p.stem for p in PKG.glob("*.py"))
    assert flat == ["__init__", "errors", "robot"]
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
