"""``python -m scaralab.cli ARGS`` runs the ``scaralab`` command (for a venv without its script on PATH)."""

from scaralab.cli import main

if __name__ == "__main__":  # importing the module (tests/test_layout.py imports every module) runs nothing
    raise SystemExit(main())
