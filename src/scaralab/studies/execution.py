"""Running a study on dask: in process by default, or on a dask.distributed cluster.

The result array (one axis per grid variable, then ``sample``) is split into blocks of about
``spec.chunk`` variants (:func:`scaralab.studies.variables.blocks`); each block is one task,
:func:`scaralab.studies.evaluations.evaluate_values`, vectorised over its variants and the
poses.  In process the tasks run in batches through ``dask.compute`` (the threaded scheduler
by default, ``"sync"`` for a single thread); with a :class:`dask.distributed.Client` (or the
address of a scheduler) they are submitted as futures and collected as they finish.  Either
way the driver alone writes results, block by block, so a study gives the same numbers however
it runs.

With a zarr store the dataset is laid out first (chunked like the blocks); every finished block
is written into its region and its number added to the store's ``scaralab_finished_blocks``
attribute.  An interrupted study resumed on the same store (``resume=True``) computes only the
blocks not yet finished.  Pareto marks, feasibility and uncertainty statistics are computed
when every block is done.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, Callable

import numpy as np

from scaralab.errors import ConfigError, OutputError
from scaralab.studies import evaluations
from scaralab.studies.evaluations import BOOL_OUTPUTS, LONG_NAMES, n_modes, output_names
from scaralab.studies.results import finish, StudyResult
from scaralab.studies.spec import load_study, StudySpec
from scaralab.studies.variables import block_values, blocks, sample_table

__all__ = [
    "run_study",
    "open_study",
    "connect",
    "check_address",
    "DEFAULT_SCHEDULER",
    "SCHEDULERS",
    "SCHEDULER_SCHEMES",
    "SCHEDULER_CONNECT_TIMEOUT_S",
]

#: In-process dask schedulers.
SCHEDULERS = ("threads", "sync")
#: Schemes of a dask.distributed scheduler address (``tls`` needs a security context).
SCHEDULER_SCHEMES = ("tcp", "tls")
#: Longest wait for a scheduler to answer [s]: the connection and dask's handshake (a port where
#: something else listens never sends the handshake).
SCHEDULER_CONNECT_TIMEOUT_S = 10.0
#: The default: dask's threaded scheduler (numpy releases the GIL in the eigen kernels).
DEFAULT_SCHEDULER = "threads"
_FINISHED = "scaralab_finished_blocks"
_DIGEST = "scaralab_study_digest"
_COMPLETE = "scaralab_complete"


def _template(spec: Any, chunks: tuple, lazy: bool, samples: tuple) -> Any:
    """The result Dataset before any block: coordinates, units, NaN/False outputs."""
    import xarray as xr  # local: heavy (xarray)

    dims = spec.dims
    shape = spec.shape
    coords: dict[str, Any] = {}
    for v in spec.grid_variables:
        coords[v.path] = (
            v.path,
            np.asarray(v.values, dtype=str if v.labels else float),
            {"units": v.unit, "kind": "design variable"},
        )
    u, x = samples
    if spec.sampled_variables:
        coords["sample"] = ("sample", np.arange(spec.n_samples))
        for j, v in enumerate(spec.sampled_variables):
            law = v.distribution.to_dict()
            coords[v.path] = (
                "sample",
                x[:, j],
                {
                    "units": v.unit,
                    "kind": "sampled variable",
                    "distribution": ", ".join(f"{k}={w}" for k, w in law.items()),
                },
            )
        coords["parameter"] = ("parameter", [v.path for v in spec.sampled_variables])
    nm = n_modes(spec.model)
    data: dict[str, Any] = {}
    for name, (unit, extra) in output_names(spec.evaluations, spec.model).items():
        full = shape + tuple(nm for _ in extra)
        ch = chunks + tuple(nm for _ in extra)
        dtype = bool if name in BOOL_OUTPUTS else float
        fill = False if dtype is bool else np.nan
        if lazy:
            import dask.array as da  # local: heavy (dask)

            arr = da.full(full, fill, dtype=dtype, chunks=ch or -1)
        else:
            arr = np.full(full, fill, dtype=dtype)
        data[name] = (
            dims + tuple(extra),
            arr,
            {"units": unit, **({"long_name": LONG_NAMES[name]} if name in LONG_NAMES else {})},
        )
    for name in ("feasible", "pareto"):
        arr = np.zeros(shape, dtype=bool)
        if lazy:
            import dask.array as da  # local: heavy (dask)

            arr = da.zeros(shape, dtype=bool, chunks=chunks or -1)
        data[name] = (dims, arr, {"units": "1"})
    if any(extra for _, extra in output_names(spec.evaluations, spec.model).values()):
        coords["mode"] = ("mode", np.arange(1, nm + 1))
    if spec.sampled_variables:
        data["sample_u"] = (("sample", "parameter"), u, {"units": "1", "long_name": "unit-hypercube coordinates"})
    q2 = np.degrees(spec.q2)
    attrs = {
        "study": spec.name,
        "model": spec.model,
        "robot": spec.robot_source,
        "evaluations": ", ".join(spec.evaluations),
        "q2_grid_deg": f"{q2[0]:g} .. {q2[-1]:g}, {q2.size} elbow angles",
        "constraints": "; ".join(f"{o} {'>=' if k == 'min' else '<='} {b:g}" for o, k, b in spec.constraints),
        "objectives": "; ".join(f"{s} {o}" for o, s in spec.objectives),
        _DIGEST: spec.digest,
    }
    if spec.excitation_hz:
        attrs["excitation_band_hz"] = (
            f"{spec.excitation_hz[0]:g} .. {spec.excitation_hz[1]:g}, harmonics 1..{spec.harmonics}"
        )
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _ours(path: Path) -> bool:
    """True for a real directory holding a zarr group with a scaralab study digest."""
    import zarr  # local: heavy (zarr)

    if path.is_symlink() or not path.is_dir():
        return False
    try:
        return _DIGEST in zarr.open_group(str(path), mode="r").attrs
    except Exception:  # noqa: BLE001 - anything that is not a readable zarr group
        return False


def _store_state(store: Path, spec: Any) -> set:
    import zarr  # local: heavy (zarr)

    try:
        g = zarr.open_group(str(store), mode="r")
    except Exception:  # noqa: BLE001 - anything that is not a readable zarr group
        raise ConfigError(f"resume: {store} is not a study store (no zarr group there)") from None
    if g.attrs.get(_DIGEST) != spec.digest:
        raise ConfigError(f"resume: the store {store} holds a different study (its study file or robot changed)")
    return set(int(i) for i in g.attrs.get(_FINISHED, []))


def check_address(address: str, security: Any = None) -> str:
    """``address`` if it is a scheduler address ``tcp://HOST:PORT`` (or ``tls://`` with ``security``).

    Only the text is checked (nothing is contacted), so that a bad address is refused before any work.

    Parameters
    ----------
    address : str
        Scheduler address.
    security : distributed.security.Security, optional
        The TLS context a ``tls://`` address needs.

    Returns
    -------
    str

    Raises
    ------
    ConfigError
        Naming ``scheduler``, for another scheme, a missing or invalid host or port, or ``tls://``
        without ``security``.
    """
    from distributed.comm.addressing import parse_address, parse_host_port  # local: heavy (distributed)

    form = "an address tcp://HOST:PORT"
    try:
        scheme, location = parse_address(address, strict=True)
    except (ValueError, TypeError):
        raise ConfigError(f"scheduler: expected {form} (got {address!r})") from None
    if scheme not in SCHEDULER_SCHEMES:
        raise ConfigError(f"scheduler: the scheme must be one of {', '.join(SCHEDULER_SCHEMES)} (got {address!r})")
    if scheme == "tls" and security is None:
        raise ConfigError(
            f"scheduler: a tls:// scheduler needs a TLS security context, which is not given "
            f"(use tcp://HOST:PORT, or pass a dask.distributed Client of your own) (got {address!r})"
        )
    try:
        host, port = parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"scheduler: expected {form} ({' '.join(str(exc).split())}; got {address!r})") from None
    if not host or not 0 < int(port) < 65536:
        raise ConfigError(f"scheduler: expected {form} with a host and a port 1-65535 (got {address!r})")
    return address


def _probe(address: str, security: Any, timeout: float) -> None:
    """Open a comm to ``address`` and wait for dask's handshake, at most ``timeout`` seconds in all."""
    import asyncio  # local: heavy (only for a cluster)
    import concurrent.futures  # local: heavy (only for a cluster)

    from distributed.comm import connect as open_comm  # local: heavy (distributed)

    args = security.get_connection_args("client") if security is not None else {}

    async def probe() -> None:
        comm = await asyncio.wait_for(open_comm(address, timeout=timeout, **args), timeout)
        comm.abort()

    # a thread of its own: the caller may run an event loop already (a notebook)
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pool.submit(asyncio.run, probe()).result()


def connect(address: str, security: Any = None) -> Any:
    """A :class:`dask.distributed.Client` of the scheduler at ``address`` (``tcp://HOST:PORT``).

    Parameters
    ----------
    address : str
        Scheduler address (``tcp://``, or ``tls://`` with ``security``).
    security : distributed.security.Security, optional
        TLS context of a ``tls://`` scheduler.

    Returns
    -------
    dask.distributed.Client

    Raises
    ------
    ConfigError
        For an address of another form (:func:`check_address`) or a scheduler that does not answer
        within :data:`SCHEDULER_CONNECT_TIMEOUT_S`.
    """
    from dask.distributed import Client  # local: heavy (dask)

    check_address(address, security)
    timeout = SCHEDULER_CONNECT_TIMEOUT_S
    try:
        _probe(address, security, timeout)
        return Client(address, timeout=f"{timeout}s", security=security)
    except (OSError, TimeoutError) as exc:
        reason = " ".join(str(exc).split()) or f"no dask handshake within {timeout:g} s"
        raise ConfigError(f"scheduler: cannot reach a dask scheduler at {address} ({reason})") from None


def _client(client: Any) -> tuple[Any, bool]:
    if client is None or not isinstance(client, str):
        return client, False
    return connect(client), True


def run_study(
    spec: Any,
    client: Any = None,
    *,
    store: str | Path | None = None,
    resume: bool = False,
    scheduler: str = DEFAULT_SCHEDULER,
    num_workers: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> Any:
    """Run a design or uncertainty study.

    Parameters
    ----------
    spec : StudySpec or path
        A parsed study (:func:`scaralab.studies.spec.load_study`) or the path of a study file.
    client : dask.distributed.Client or str, optional
        A client of a cluster, or a scheduler address ``"tcp://HOST:PORT"``; without one the
        study runs in this process through dask's ``scheduler``.
    store : path, optional
        A zarr directory to write the results into, block by block.  It must not exist, unless
        ``resume``.
    resume : bool
        Continue the study in ``store``: blocks already finished there are not recomputed.
    scheduler : {"threads", "sync"}
        In-process dask scheduler (ignored with a client).
    num_workers : int, optional
        Threads of the threaded scheduler (default: dask's, the number of cores).
    on_progress : callable, optional
        Called as ``on_progress(done, total)`` after each block is stored.

    Returns
    -------
    StudyResult
        The dataset, with ``feasible`` and ``pareto`` marks and, for a ``[uq]`` study, its statistics.

    Raises
    ------
    ConfigError
        For an existing store without ``resume``, a store of another study, an unknown scheduler
        or an unreachable cluster (before any work starts).

    Examples
    --------
    >>> from scaralab.studies.spec import study_from_dict
    >>> spec = study_from_dict({"poses": {"q2_deg": [0, 90, 4]},
    ...                         "variables": {"payload.mass": {"values": [0.0, 1.0]}}})
    >>> run_study(spec, scheduler="sync").dataset["first_frequency_hz"].values.round(3)
    array([2.939, 1.792])
    """
    import dask  # local: heavy (dask)

    if not isinstance(spec, StudySpec):
        spec = load_study(spec)
    if scheduler not in SCHEDULERS:
        raise ConfigError(f"scheduler: must be one of {', '.join(SCHEDULERS)} (got {scheduler!r})")
    store = Path(store) if store is not None else None
    samples = sample_table(spec)
    chunks, regions = blocks(spec.shape, spec.chunk)
    finished: set = set()
    if store is not None:
        if store.exists() and not resume:
            raise ConfigError(f"out: {store} already exists (continue it with resume, or choose another output folder)")
        if resume and store.exists():
            finished = _store_state(store, spec)
    client, own_client = _client(client)
    settings = evaluations.EvalSettings.from_spec(spec)
    todo = [i for i in range(len(regions)) if i not in finished]
    total = len(regions)
    mem = _template(spec, chunks, lazy=False, samples=samples)
    group = None
    if store is not None:
        import zarr  # local: heavy (zarr)

        if not store.exists():
            tmp = store.with_name(store.name + ".partial")
            if tmp.exists() or tmp.is_symlink():
                if not _ours(tmp):
                    raise ConfigError(
                        f"out: {tmp} exists and is not a study layout scaralab made; "
                        f"move it away or choose another --out"
                    )
                shutil.rmtree(tmp)  # our own half-made layout from an interrupted start
            try:
                _template(spec, chunks, lazy=True, samples=samples).to_zarr(
                    str(tmp), compute=False, consolidated=False, zarr_format=2
                )
                tmp.rename(store)
            except OSError as exc:  # a full disk, a quota: the half-made layout is ours and holds nothing yet
                shutil.rmtree(tmp, ignore_errors=True)
                raise OutputError(
                    "out", store, f"cannot lay out the study store ({exc.strerror or exc}); nothing was kept"
                ) from None
        try:
            group = zarr.open_group(str(store), mode="r+")
            group.attrs[_FINISHED] = sorted(finished)
        except OSError as exc:
            raise _kept(store, exc, len(finished), total) from None
    invalid: list[str] = []
    n_invalid = [0]
    done = [len(finished)]

    def store_block(i: int, res: dict) -> None:
        region = regions[i]
        shp = tuple(s.stop - s.start for s in region)
        reasons = res.pop("_invalid")
        n_invalid[0] += len(reasons)
        if reasons and len(invalid) < 3:
            invalid.extend(reasons[: 3 - len(invalid)])
        for name, arr in res.items():
            mem[name].values[region] = np.asarray(arr).reshape(shp + np.shape(arr)[1:])
        if group is not None:
            try:
                for name in res:
                    group[name][region] = mem[name].values[region]
                group.attrs[_FINISHED] = sorted(finished | {i})
            except OSError as exc:  # a full disk: the block is not listed, --resume computes it again
                raise _kept(store, exc, len(finished), total) from None
        finished.add(i)
        done[0] += 1
        if on_progress is not None:
            on_progress(done[0], total)

    if on_progress is not None:
        on_progress(done[0], total)
    try:
        if client is not None:
            from dask.distributed import as_completed  # local: heavy (dask)

            shared = client.scatter(settings, broadcast=True, hash=False)  # a key of its own per run
            futures = {}
            for i in todo:
                fut = client.submit(
                    evaluations.evaluate_values, shared, block_values(spec, regions[i], samples[1]), pure=False
                )
                futures[fut] = i
            for fut in as_completed(list(futures)):
                store_block(futures[fut], fut.result())  # a task's error is raised here
        else:
            workers = num_workers or (1 if scheduler == "sync" else max(1, dask.system.CPU_COUNT))
            batch = max(1, 2 * workers) if scheduler == "threads" else 1
            task = dask.delayed(evaluations.evaluate_values, pure=False)
            for lo in range(0, len(todo), batch):
                ids = todo[lo : lo + batch]
                outs = dask.compute(
                    *[task(settings, block_values(spec, regions[i], samples[1])) for i in ids],
                    scheduler=scheduler,
                    num_workers=workers,
                )
                for i, res in zip(ids, outs):
                    store_block(i, res)
    finally:
        if own_client:
            client.close()
    if store is not None and len(finished) < total:  # pragma: no cover - every block is stored above
        raise RuntimeError("blocks missing after the run")
    if store is not None and len(todo) < total:
        # blocks of an earlier run: read the whole store back
        import xarray as xr  # local: heavy (xarray)

        attrs = dict(mem.attrs)
        mem = xr.open_zarr(str(store), consolidated=False).load()
        mem.attrs = attrs  # the study's attributes, not the store's bookkeeping
    ds = finish(spec, mem)
    if store is not None:
        try:
            _write_final(store, ds)
        except OSError as exc:
            raise _kept(store, exc, total, total) from None
    return StudyResult(
        dataset=ds,
        spec=spec,
        computed_blocks=len(todo),
        skipped_blocks=total - len(todo),
        n_invalid=n_invalid[0],
        invalid_examples=tuple(invalid),
        store=store,
    )


def _kept(store: Path, exc: OSError, finished: int, total: int) -> OutputError:
    """The error of a store write that failed (a full disk): zarr writes each file atomically and a block is
    listed only once its arrays are stored, so the store is kept, resumable from its finished blocks."""
    return OutputError(
        "out",
        store,
        f"cannot write the study store ({exc.strerror or exc}); it is kept with {finished} of {total} blocks finished",
    )


def _write_final(store: Path, ds: Any) -> None:
    """Write the marks (``feasible``, ``pareto``) and the UQ variables, then flag the store complete."""
    import zarr  # local: heavy (zarr)

    g = zarr.open_group(str(store), mode="r+")
    for name in ("feasible", "pareto"):
        g[name][...] = ds[name].values
    uq = [n for n in ds.data_vars if n not in g.array_keys()]
    if uq:
        part = ds[uq]
        part = part.drop_vars([c for c in part.coords if c not in ("uq_method", "output", "parameter")])
        part.to_zarr(str(store), mode="a", consolidated=False)
    g.attrs[_COMPLETE] = True


def open_study(store: str | Path) -> Any:
    """The Dataset of a study store (finished or not; unfinished blocks read as NaN / False).

    Parameters
    ----------
    store : str or Path
        The study's zarr store directory.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ConfigError
        If ``store`` is not a study store.
    """
    import xarray as xr  # local: heavy (xarray)

    p = Path(store)
    try:
        ds = xr.open_zarr(str(p), consolidated=False)
    except Exception:  # noqa: BLE001
        raise ConfigError(f"{p}: not a study store (no zarr group there)") from None
    if _DIGEST not in ds.attrs:
        raise ConfigError(f"{p}: not a study store (no scaralab study digest)")
    return ds.load()
