"""``python -m scaralab.cli ARGS`` runs the ``scaralab`` command (for a venv without its script on PATH)."""

from scaralab.cli import main

raise SystemExit(main())
