"""``python -m scaralab ARGS`` runs the ``scaralab`` command, like ``python -m scaralab.cli``.

:func:`run` is also the ``scaralab`` script's entry point: Ctrl-C while the command line is still being
imported (typer and the command table, a few tenths of a second) ends in the same one line and exit
status as Ctrl-C during a command, instead of a KeyboardInterrupt traceback.
"""

from __future__ import annotations

import sys

#: exit status of a run ended by SIGINT (128 + signal number 2), as :data:`scaralab.cli.INTERRUPT_EXIT`
_INTERRUPTED = 130


def run() -> int:
    """Import the command line and run it (:func:`scaralab.cli.main`); Ctrl-C during the import: exit 130.

    Returns
    -------
    int
        The exit status.
    """
    try:
        from scaralab.cli import main  # local: heavy (typer; the import itself is what Ctrl-C may interrupt)
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted by SIGINT\n")
        return _INTERRUPTED
    return main()


if __name__ == "__main__":  # importing the module (pytest --doctest-modules, pkgutil.walk_packages) runs nothing
    raise SystemExit(run())
