"""``python -m scaralab ARGS`` runs the ``scaralab`` command, like ``python -m scaralab.cli``."""

from scaralab.cli import main

if __name__ == "__main__":  # importing the module (pytest --doctest-modules, pkgutil.walk_packages) runs nothing
    raise SystemExit(main())
