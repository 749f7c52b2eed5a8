"""``python -m scaralab.cli ARGS`` runs the ``scaralab`` command (for a venv without its script on PATH)."""

from scaralab.cli import main

if __name__ == "__main__":  # importing the module (pytest --doctest-modules, pkgutil.walk_packages) runs nothing
    raise SystemExit(main())
