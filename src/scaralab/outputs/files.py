"""Writing outputs a user can trust: atomic, and never over what scaralab did not write.

Every file scaralab writes goes through this module (the CLI's ``--out DIR``,
``export-mjcf -o FILE`` / ``--out DIR``, :func:`scaralab.mjcf.write_mjcf`,
:func:`scaralab.report.write_report`).  The rules:

1. **Checked before any work.** :class:`OutputDir` and :class:`DirectoryBuild`
   probe their folder when they are created: it is created if missing (and
   removed again, so that nothing changes until the outputs are committed),
   and a one-byte file is written and deleted in it.  A read-only folder, a
   full disk, a name too long or a path through a regular file raise
   :class:`~scaralab.errors.OutputError` at once.
2. **Written atomically.** A file is written to a temporary file in its own
   folder and renamed over the target (``os.replace``), with the permissions
   the umask gives (0644 under umask 022), never the 0600 of ``mkstemp``.
3. **Nothing scaralab did not write is replaced or deleted.** Each folder
   scaralab writes into holds a small manifest, :data:`MANIFEST`
   (``.scaralab-outputs.json``), listing every file scaralab wrote there with
   its SHA-256.  An existing file is replaced only while it is listed and
   unchanged; any other file, a symbolic link, a directory, a device node or
   a FIFO in its place is refused and left as it is.  Other files in the
   folder are never touched.
4. **All or nothing.** :class:`OutputDir` keeps a command's files in memory
   until :meth:`OutputDir.commit`; the commit writes every temporary file
   first (where a full disk shows up) and only then renames them all into
   place, with SIGINT/SIGTERM/SIGHUP held back for those few renames.  A run
   that fails or is interrupted before leaves the folder exactly as it was.
5. **A report replaces a folder only if a report wrote it.**
   :class:`DirectoryBuild` builds the new folder content in a hidden
   temporary folder inside the target and swaps it in at the end.  The
   target must be new, empty, or hold exactly what a previous report wrote
   (its manifest says ``"report": true`` and every entry is listed and
   unchanged); anything else is refused before any work.  The target folder
   itself (its permissions, owner, inode) is kept, so ``--out .`` works.

While a build or a commit runs in the main thread, SIGTERM and SIGHUP (when
they have their default action) raise :class:`Interrupted`, so that the
temporary files are removed on the way out; the previous handlers are
restored afterwards.

Why one module: the atomic write, the output folder and its manifest are one contract (what scaralab
wrote, and may therefore replace); split, the manifest's checks would be public for one caller.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import stat
import tempfile
import threading
from pathlib import Path
from typing import Any, Iterable, Iterator

from scaralab import __version__
from scaralab.errors import Interrupted, OutputError

__all__ = [
    "MANIFEST",
    "OutputError",
    "Interrupted",
    "OutputDir",
    "DirectoryBuild",
    "check_replaceable",
    "write_file",
    "file_mode",
]

#: The manifest file scaralab keeps in every folder it writes into.
MANIFEST = ".scaralab-outputs.json"
_FORMAT = "scaralab-outputs/1"
_PREFIX = ".scaralab-"  # temporary files and folders (probe, tmp, build, old)


# --------------------------------------------------------------------------------------------------------------------
# small pieces


def file_mode() -> int:
    """The permission bits of a new file under the current umask.

    Returns
    -------
    int
        ``0o666 & ~umask``: 0o644 under umask 022 (``tempfile.mkstemp`` alone would give 0o600).
    """
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _is_dir(path: Path) -> bool:
    try:
        return stat.S_ISDIR(os.stat(path).st_mode)
    except (OSError, ValueError):  # ENAMETOOLONG, ENOTDIR, ELOOP, a NUL byte: the probe reports it
        return False


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _write_all(fd: int, data: bytes) -> None:
    """Write all of ``data`` to ``fd`` (the one place file contents are written; tests simulate ENOSPC here)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _name_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _check_path(parameter: str, path: object) -> None:
    if "\x00" in str(path):
        raise OutputError(parameter, repr(str(path)), "a path cannot contain a NUL byte")


def _check_name(parameter: str, directory: Path, name: str) -> None:
    _check_path(parameter, name)
    size = len(os.fsencode(name))
    limit = _name_max(directory)
    if size > limit:
        raise OutputError(
            parameter, directory / name, f"file name too long ({size} bytes; this file system allows {limit})"
        )


@contextlib.contextmanager
def _signals_raise() -> Iterator[None]:
    """In the main thread, make SIGTERM and SIGHUP (if at their default action) raise :class:`Interrupted`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, _frame: Any) -> None:
        raise Interrupted(signum)

    previous = {}
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None and signal.getsignal(sig) == signal.SIG_DFL:
            previous[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back (delivered on exit) around a few renames."""
    sigs = {s for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _make_dirs(parameter: str, path: Path) -> list[Path]:
    """Create ``path`` and its missing parents (umask permissions); returns the folders created, outermost first."""
    missing = []
    p = path
    while True:
        try:
            os.stat(p)
            break
        except FileNotFoundError:
            missing.append(p)
            if p.parent == p:
                break
            p = p.parent
        except OSError as exc:
            raise OutputError(parameter, path, f"cannot create the folder ({_reason(exc)})") from None
    created: list[Path] = []
    for d in reversed(missing):
        try:
            os.mkdir(d)
        except FileExistsError:
            continue
        except OSError as exc:
            _remove_dirs(created)
            raise OutputError(parameter, path, f"cannot create the folder ({_reason(exc)})") from None
        created.append(d)
    return created


def _remove_dirs(created: list[Path]) -> None:
    """Remove folders :func:`_make_dirs` created (innermost first), if still empty."""
    for d in reversed(created):
        with contextlib.suppress(OSError):
            os.rmdir(d)


def _probe_write(parameter: str, directory: Path) -> None:
    """Write and delete a one-byte file in ``directory``."""
    try:
        fd, name = tempfile.mkstemp(prefix=_PREFIX + "probe-", dir=directory)
    except OSError as exc:
        raise OutputError(parameter, directory, f"cannot write in this folder ({_reason(exc)})") from None
    try:
        _write_all(fd, b"\n")
    except OSError as exc:
        raise OutputError(parameter, directory, f"cannot write in this folder ({_reason(exc)})") from None
    finally:
        os.close(fd)
        with contextlib.suppress(OSError):
            os.unlink(name)


def _probe_directory(path: str | os.PathLike[str], parameter: str = "out", *, create: bool = True) -> Path:
    """Check, before any work, that files can be written in folder ``path``.

    A missing folder (and its missing parents) is created for the probe and
    removed again, so the file system is unchanged afterwards.

    Parameters
    ----------
    path : str or os.PathLike
        The output folder.
    parameter : str
        The name used in error messages (``out``; the CLI passes ``--out``).
    create : bool
        Whether a missing folder may be created (False: it must exist).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputError
        Not a folder, not creatable, not writable (read-only, permission, full disk), name too long.
    """
    _check_path(parameter, path)
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if not create:
            raise OutputError(parameter, p, "no such folder") from None
        created = _make_dirs(parameter, p)
        try:
            _probe_write(parameter, p)
        finally:
            _remove_dirs(created)
        return p
    except OSError as exc:  # ENOTDIR (a parent is a file), ENAMETOOLONG, EACCES, ELOOP
        raise OutputError(parameter, p, f"cannot use this folder ({_reason(exc)})") from None
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(parameter, p, "exists and is not a folder")
    _probe_write(parameter, p)
    return p


# --------------------------------------------------------------------------------------------------------------------
# the manifest


def _new_manifest(report: bool = False) -> dict[str, Any]:
    return {
        "format": _FORMAT,
        "written_by": f"scaralab {__version__}",
        "about": "The files scaralab wrote in this folder. scaralab replaces a file here only while it is listed "
        "and unchanged, and never touches other files; a report replaces the folder only when 'report' is true.",
        "report": bool(report),
        "directories": [],
        "files": {},
    }


def _read_manifest(parameter: str, directory: Path) -> dict[str, Any] | None:
    """The manifest of ``directory`` (None if there is none); a file of that name that is not one is refused."""
    path = directory / MANIFEST
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise OutputError(parameter, path, f"cannot read ({_reason(exc)})") from None
    bad = OutputError(parameter, path, "is not a scaralab manifest; scaralab will not write into this folder")
    if not stat.S_ISREG(st.st_mode):
        raise bad
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        raise bad from None
    if not (
        isinstance(data, dict)
        and data.get("format") == _FORMAT
        and isinstance(data.get("files"), dict)
        and all(isinstance(v, dict) and isinstance(v.get("sha256"), str) for v in data["files"].values())
    ):
        raise bad
    data.setdefault("directories", [])
    data.setdefault("report", False)
    return data


def _manifest_bytes(manifest: dict[str, Any]) -> bytes:
    manifest = dict(
        manifest, directories=sorted(set(manifest["directories"])), files=dict(sorted(manifest["files"].items()))
    )
    return (json.dumps(manifest, indent=1) + "\n").encode("utf-8")


def _listed_and_unchanged(path: Path, entry: dict[str, Any] | None, size: int, who: str = "scaralab") -> str | None:
    """None if the file at ``path`` is the one the manifest ``entry`` lists, else why not."""
    if entry is None:
        return f"exists and was not written by {who} (it is not listed in {MANIFEST})"
    if entry.get("bytes") is not None and entry["bytes"] != size or _sha256_file(path) != entry["sha256"]:
        return f"was changed after {who} wrote it"
    return None


def _check_target(parameter: str, directory: Path, name: str, manifest: dict[str, Any] | None) -> None:
    """Refuse to replace ``directory/name`` unless it is absent, or a regular file the manifest lists unchanged."""
    _check_name(parameter, directory, name)
    target = directory / name
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(parameter, target, f"cannot write ({_reason(exc)})") from None
    mode = st.st_mode
    if stat.S_ISLNK(mode):
        raise OutputError(
            parameter, target, "is a symbolic link; scaralab does not replace it (give the file it points to)"
        )
    if stat.S_ISDIR(mode):
        raise OutputError(parameter, target, "is a directory; give a file name")
    if not stat.S_ISREG(mode):
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) else "a device node"
        raise OutputError(parameter, target, f"is {kind}, not a regular file; scaralab does not replace it")
    why = _listed_and_unchanged(target, (manifest or {}).get("files", {}).get(name), st.st_size)
    if why:
        raise OutputError(
            parameter, target, f"{why}; scaralab does not replace it (move it away or choose another folder)"
        )


def _write_temp(parameter: str, directory: Path, label: str, data: bytes) -> Path:
    """``data`` in a new temporary file in ``directory`` with umask permissions; returns its path."""
    try:
        fd, name = tempfile.mkstemp(prefix=_PREFIX, suffix=".tmp", dir=directory)
    except OSError as exc:
        raise OutputError(parameter, directory, f"cannot write {label} ({_reason(exc)})") from None
    try:
        try:
            os.fchmod(fd, file_mode())
            _write_all(fd, data)
        finally:
            os.close(fd)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(name)
        if isinstance(exc, OSError):
            raise OutputError(parameter, directory, f"cannot write {label} ({_reason(exc)})") from None
        raise
    return Path(name)


# --------------------------------------------------------------------------------------------------------------------
# a command's files in a folder


class OutputDir:
    """The files one command writes into a folder, committed all at once.

    Creating it probes the folder (see :func:`_probe_directory`), so make it
    before any work.  ``write_text`` and ``write_bytes`` (and ``save_figure`` of
    :class:`scaralab.plotting.render.FigureOutputDir`, the command line's folder) keep
    the files in memory; :meth:`commit` checks every target (absent, or listed
    unchanged in the folder's manifest), writes them all to temporary files,
    then renames them into place and records them in the manifest.

    Parameters
    ----------
    path : str or os.PathLike
        The folder.
    parameter : str
        The name used in error messages (``out``; the CLI passes ``--out``).
    create : bool
        Whether a missing folder (and parents) may be created at commit.
    names : iterable of str
        File names known in advance, checked now instead of at commit.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     d = OutputDir(folder)
    ...     p = d.write_text("a.csv", "x,y\\n1,2\\n")
    ...     sorted(q.name for q in d.commit())
    ['a.csv']
    """

    def __init__(
        self, path: str | os.PathLike[str], parameter: str = "out", *, create: bool = True, names: Iterable[str] = ()
    ) -> None:
        _check_path(parameter, path)
        self.path = Path(path)
        self.parameter = parameter
        self._create = create
        self._staged: dict[str, bytes] = {}
        names = list(names)
        if names and _is_dir(self.path):  # the targets first: a device or FIFO is refused before the probe
            manifest = _read_manifest(parameter, self.path)
            for name in names:
                _check_target(parameter, self.path, name, manifest)
        _probe_directory(self.path, parameter, create=create)

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage ``data`` as file ``name`` of the folder (written at :meth:`commit`).

        Parameters
        ----------
        name : str
            A plain file name (no folder part).
        data : bytes
            The content.

        Returns
        -------
        Path
            The path the file will have.
        """
        if not name or name in (".", "..") or "/" in name or os.sep in name or name == MANIFEST:
            raise ValueError(f"not a plain file name: {name!r}")
        self._staged[name] = bytes(data)
        return self.path / name

    def write_text(self, name: str, text: str) -> Path:
        """Stage ``text`` as file ``name``, UTF-8 encoded (see :meth:`write_bytes`).

        Parameters
        ----------
        name : str
            A plain file name.
        text : str
            The content.

        Returns
        -------
        Path
            The path the file will have.
        """
        return self.write_bytes(name, text.encode("utf-8"))

    @property
    def staged(self) -> list[Path]:
        """The paths of the files staged so far."""
        return [self.path / n for n in self._staged]

    def commit(self) -> list[Path]:
        """Write every staged file atomically and record it in the manifest.

        Returns
        -------
        list of Path
            The files written (none if nothing was staged).

        Raises
        ------
        OutputError
            A target scaralab did not write (or that changed since), or a write failed
            (full disk, ...); the folder is then left exactly as it was.
        """
        if not self._staged:
            return []
        d, par = self.path, self.parameter
        with _signals_raise():
            created = _make_dirs(par, d) if self._create else []
            temps: dict[str, Path] = {}
            try:
                manifest = _read_manifest(par, d) or _new_manifest()
                for name in self._staged:
                    _check_target(par, d, name, manifest)
                for name, data in self._staged.items():
                    temps[name] = _write_temp(par, d, name, data)
                    manifest["files"][name] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
                temps[MANIFEST] = _write_temp(par, d, MANIFEST, _manifest_bytes(manifest))
                with _signals_blocked():
                    for name, tmp in temps.items():  # the manifest last
                        os.replace(tmp, d / name)
            except BaseException:
                for tmp in temps.values():
                    with contextlib.suppress(OSError):
                        os.unlink(tmp)
                _remove_dirs(created)
                raise
        paths = [d / n for n in self._staged]
        self._staged.clear()
        return paths


def write_file(path: str | os.PathLike[str], data: bytes | str, parameter: str = "path") -> Path:
    """Write one file atomically; it may replace only a file scaralab wrote there (see :class:`OutputDir`).

    Parameters
    ----------
    path : str or os.PathLike
        The file; its folder must exist.
    data : bytes or str
        The content (str: UTF-8).
    parameter : str
        The name used in error messages.

    Returns
    -------
    Path
        ``path``.
    """
    p = Path(path)
    out = OutputDir(p.parent, parameter, create=False, names=[p.name])
    out.write_bytes(p.name, data.encode("utf-8") if isinstance(data, str) else data)
    out.commit()
    return p


# --------------------------------------------------------------------------------------------------------------------
# a folder replaced as a whole (the report)


def _foreign(directory: Path, manifest: dict[str, Any], skip: tuple[str, ...] = ()) -> tuple[str, str] | None:
    """The first entry of ``directory`` the manifest does not account for, as ``(relative path, why)``."""
    files, dirs = manifest["files"], set(manifest["directories"])

    def scan(rel: str) -> tuple[str, str] | None:
        with os.scandir(directory / rel if rel else directory) as it:
            entries = sorted(it, key=lambda e: e.name)
        for e in entries:
            r = f"{rel}/{e.name}" if rel else e.name
            if not rel and (e.name == MANIFEST or e.name in skip):
                continue
            if e.is_symlink():
                return r, "is a symbolic link the report did not write"
            if e.is_dir(follow_symlinks=False):
                if r not in dirs:
                    return r, "is a folder the report did not write"
                found = scan(r)
                if found:
                    return found
            elif e.is_file(follow_symlinks=False):
                why = _listed_and_unchanged(
                    Path(e.path), files.get(r), e.stat(follow_symlinks=False).st_size, "the report"
                )
                if why:
                    return r, why
            else:
                return r, "is a special file the report did not write"
        return None

    return scan("")


def check_replaceable(path: str | os.PathLike[str], parameter: str = "out", skip: tuple[str, ...] = ()) -> Path:
    """Check, before any work, that folder ``path`` may be replaced by a new report.

    It may if it does not exist (and can be created), is empty, or holds
    exactly what a previous report wrote (its manifest has ``"report": true``
    and lists every entry, unchanged).  It must be writable.

    Parameters
    ----------
    path : str or os.PathLike
        The report folder.
    parameter : str
        The name used in error messages.
    skip : tuple of str
        Top-level names to ignore (a build's own temporary folder).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputError
        Any other folder, a file, or an unwritable place.
    """
    p = _probe_directory(path, parameter)
    if not p.exists():
        return p
    try:
        entries = [n for n in os.listdir(p) if n not in skip]
    except OSError as exc:
        raise OutputError(parameter, p, f"cannot list the folder ({_reason(exc)})") from None
    if not entries:
        return p
    manifest = _read_manifest(parameter, p)
    if manifest is None:
        raise OutputError(
            parameter, p, f"is not empty and no scaralab report wrote it (no {MANIFEST}); give a new or empty folder"
        )
    if not manifest["report"]:
        raise OutputError(
            parameter, p, "holds files other scaralab commands wrote, not a report; give a new or empty folder"
        )
    found = _foreign(p, manifest, skip)
    if found:
        rel, why = found
        raise OutputError(
            parameter,
            p,
            f"{rel} {why}; the report replaces only a folder a previous report wrote "
            "(move it away or give another folder)",
        )
    return p


class DirectoryBuild:
    """Build a folder's whole new content, then swap it in (how the report is written).

    Creating it checks the target with :func:`check_replaceable` (before any
    work).  Inside ``with``, files are written into a hidden temporary folder
    inside the target (created, if missing, with the umask's permissions);
    :meth:`commit` checks the target again, writes the manifest and swaps the
    contents: the old entries are moved aside, the new ones moved in, the old
    ones deleted, with SIGINT/SIGTERM/SIGHUP held back meanwhile.  Leaving the
    ``with`` without a commit (an exception, SIGINT, SIGTERM) removes the
    temporary folder and leaves the target exactly as it was.

    Parameters
    ----------
    path : str or os.PathLike
        The target folder.
    parameter : str
        The name used in error messages.
    """

    def __init__(self, path: str | os.PathLike[str], parameter: str = "out") -> None:
        self.path = Path(path)
        self.parameter = parameter
        check_replaceable(self.path, parameter)
        self._tmp: Path | None = None
        self._created: list[Path] = []
        self._manifest = _new_manifest(report=True)
        self._stack: contextlib.ExitStack | None = None
        self.committed = False

    def __enter__(self) -> "DirectoryBuild":
        self._stack = contextlib.ExitStack()
        self._stack.enter_context(_signals_raise())
        try:
            self._created = _make_dirs(self.parameter, self.path)
            try:
                self._tmp = Path(tempfile.mkdtemp(prefix=_PREFIX + "build-", dir=self.path))
            except OSError as exc:
                raise OutputError(self.parameter, self.path, f"cannot write in this folder ({_reason(exc)})") from None
        except BaseException:
            self._cleanup()
            raise
        return self

    def __exit__(self, *exc: Any) -> None:
        self._cleanup()

    def _cleanup(self) -> None:
        try:
            if self._tmp is not None and self._tmp.exists():
                shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None
            if not self.committed:
                _remove_dirs(self._created)
        finally:
            if self._stack is not None:
                stack, self._stack = self._stack, None
                stack.close()

    def _fail(self, rel: str, exc: OSError) -> OutputError:
        return OutputError(self.parameter, self.path, f"cannot write {rel} ({_reason(exc)})")

    def mkdir(self, rel: str) -> Path:
        """Create sub-folder ``rel`` (e.g. ``figures``) of the new content.

        Parameters
        ----------
        rel : str
            Path relative to the folder.

        Returns
        -------
        Path
            The path it will have once committed.
        """
        assert self._tmp is not None, "use DirectoryBuild inside a with statement"
        try:
            os.makedirs(self._tmp / rel, exist_ok=True)
        except OSError as exc:
            raise self._fail(rel, exc) from None
        parts = Path(rel).parts
        self._manifest["directories"] += ["/".join(parts[: i + 1]) for i in range(len(parts))]
        return self.path / rel

    def write_bytes(self, rel: str, data: bytes) -> Path:
        """Write file ``rel`` of the new content now (into the hidden build folder).

        Parameters
        ----------
        rel : str
            Path relative to the folder; its sub-folder made with :meth:`mkdir`.
        data : bytes
            The content.

        Returns
        -------
        Path
            The path it will have once committed.

        Raises
        ------
        OutputError
            The write failed (disk full, ...).
        """
        assert self._tmp is not None, "use DirectoryBuild inside a with statement"
        rel = Path(rel).as_posix()
        try:
            fd = os.open(self._tmp / rel, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # umask applies
        except OSError as exc:
            raise self._fail(rel, exc) from None
        try:
            _write_all(fd, data)
        except OSError as exc:
            raise self._fail(rel, exc) from None
        finally:
            os.close(fd)
        self._manifest["files"][rel] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
        return self.path / rel

    def write_text(self, rel: str, text: str) -> Path:
        """Write ``text``, UTF-8 encoded, as file ``rel`` (see :meth:`write_bytes`).

        Parameters
        ----------
        rel : str
            Path relative to the folder.
        text : str
            The content.

        Returns
        -------
        Path
            The path it will have once committed.
        """
        return self.write_bytes(rel, text.encode("utf-8"))

    @property
    def files(self) -> list[str]:
        """The relative paths written so far."""
        return list(self._manifest["files"])

    @property
    def size_bytes(self) -> int:
        """The total size of the files written so far [bytes]."""
        return sum(v["bytes"] for v in self._manifest["files"].values())

    def commit(self) -> Path:
        """Swap the new content in.

        Returns
        -------
        Path
            The folder.

        Raises
        ------
        OutputError
            The folder changed during the build (a file that is not the previous report's), or a
            rename failed; the folder is then left as it was.
        """
        assert self._tmp is not None, "use DirectoryBuild inside a with statement"
        tmp, target = self._tmp, self.path
        # the folder may have changed during the build: check again (nothing moved yet)
        check_replaceable(target, self.parameter, skip=(tmp.name,))
        self.write_bytes(MANIFEST, _manifest_bytes(self._manifest))
        self._manifest["files"].pop(MANIFEST)
        with _signals_blocked():
            try:
                old = Path(tempfile.mkdtemp(prefix=_PREFIX + "old-", dir=target))
            except OSError as exc:
                raise self._fail("the swap", exc) from None
            moved_old: list[str] = []
            moved_new: list[str] = []
            try:
                for name in sorted(os.listdir(target)):
                    if name not in (tmp.name, old.name):
                        os.rename(target / name, old / name)
                        moved_old.append(name)
                for name in sorted(os.listdir(tmp)):
                    os.rename(tmp / name, target / name)
                    moved_new.append(name)
            except OSError as exc:
                for name in moved_new:
                    with contextlib.suppress(OSError):
                        os.rename(target / name, tmp / name)
                for name in moved_old:
                    with contextlib.suppress(OSError):
                        os.rename(old / name, target / name)
                with contextlib.suppress(OSError):
                    os.rmdir(old)
                raise self._fail("the swap", exc) from None
            self.committed = True
            shutil.rmtree(old, ignore_errors=True)
            with contextlib.suppress(OSError):
                os.rmdir(tmp)
            self._tmp = None
        return target
