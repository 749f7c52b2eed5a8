"""Timing, machine description, result rows and their markdown/JSON output.

Every timing is the median of ``repeats`` samples after ``warmup`` untimed
calls, all in one process and one run; a call faster than ``min_sample_s`` is
looped inside a sample and divided, so sub-millisecond calls are not timer
noise.  A row's scaralab call and its baseline are timed with interleaved
samples (:func:`time_pair`), so their ratio survives a shared machine.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable

__all__ = [
    "Timing",
    "time_call",
    "time_pair",
    "Check",
    "Peer",
    "Row",
    "machine_info",
    "markdown",
    "to_json_dict",
    "fmt_seconds",
]


@dataclass(frozen=True)
class Timing:
    """Seconds per call: median and minimum over ``repeats`` samples of ``number`` calls each."""

    median_s: float
    min_s: float
    repeats: int
    number: int


def time_call(fn: Callable[[], Any], repeats: int = 5, warmup: int = 1, min_sample_s: float = 0.002) -> Timing:
    """Time ``fn()``: ``warmup`` untimed calls, then ``repeats`` samples; returns seconds per call."""
    for _ in range(warmup):
        fn()
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    number = 1 if first >= min_sample_s else min(1000, max(1, math.ceil(min_sample_s / max(first, 1e-9))))
    samples = [first] if number == 1 else []  # a slow call is its own first sample
    while len(samples) < repeats:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number)
    return Timing(statistics.median(samples), min(samples), repeats, number)


def time_pair(
    fa: Callable[[], Any], fb: Callable[[], Any], repeats: int = 5, warmup: int = 1, min_sample_s: float = 0.002
) -> tuple[Timing, Timing]:
    """Time two calls with their samples interleaved (a, b, a, b, ...), so that a change of load on a
    shared machine hits both alike and their ratio stays meaningful; seconds per call of each."""

    def calibrate(fn: Callable[[], Any]) -> int:
        for _ in range(warmup):
            fn()
        t0 = time.perf_counter()
        fn()
        first = time.perf_counter() - t0
        return 1 if first >= min_sample_s else min(1000, max(1, math.ceil(min_sample_s / max(first, 1e-9))))

    na, nb = calibrate(fa), calibrate(fb)
    sa: list[float] = []
    sb: list[float] = []
    for _ in range(repeats):
        for fn, number, samples in ((fa, na, sa), (fb, nb, sb)):
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            samples.append((time.perf_counter() - t0) / number)
    return (Timing(statistics.median(sa), min(sa), repeats, na), Timing(statistics.median(sb), min(sb), repeats, nb))


@dataclass
class Check:
    """One target: ``value`` compared with ``target`` by ``op`` ("<=" or ">="); ``passed`` None = not evaluable."""

    name: str
    value: float | None
    target: float
    op: str
    unit: str = ""
    note: str = ""

    @property
    def passed(self) -> bool | None:
        if self.value is None or not math.isfinite(self.value):
            return None
        return self.value <= self.target if self.op == "<=" else self.value >= self.target

    def describe(self) -> str:
        verdict = {True: "PASS", False: "MISS", None: "n/a"}[self.passed]
        val = "—" if self.value is None else f"{self.value:.3g}"
        return f"{self.name} {val}{self.unit} (target {self.op} {self.target:g}{self.unit}): {verdict}" + (
            f" — {self.note}" if self.note else ""
        )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["passed"] = self.passed
        return d


@dataclass
class Peer:
    """A peer library's measurement of the same quantity (or why there is none)."""

    name: str
    status: str  # "measured" | "not installed" | "no API"
    seconds_per_item: float | None = None
    method: str = ""
    note: str = ""


@dataclass
class Row:
    """One benchmark row.

    ``ours_s`` and ``bare_s`` are seconds for the whole batch of ``items``;
    ratios are per item (peers may be measured on a smaller sample).
    """

    key: str
    title: str
    size: str
    items: int
    ours_s: float | None = None
    bare_s: float | None = None
    bare_label: str = "bare numpy"
    peers: list[Peer] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    skipped: str = ""

    @property
    def ratio_to_bare(self) -> float | None:
        if self.ours_s is None or not self.bare_s:
            return None
        return self.ours_s / self.bare_s

    @property
    def fastest_peer(self) -> Peer | None:
        measured = [p for p in self.peers if p.status == "measured" and p.seconds_per_item]
        return min(measured, key=lambda p: p.seconds_per_item) if measured else None

    @property
    def speedup_vs_peer(self) -> float | None:
        peer = self.fastest_peer
        if peer is None or not self.ours_s or not self.items:
            return None
        return peer.seconds_per_item / (self.ours_s / self.items)

    @property
    def status(self) -> str:
        if self.skipped:
            return "SKIP"
        verdicts = [c.passed for c in self.checks]
        if any(v is False for v in verdicts):
            return "MISS"
        if any(v is True for v in verdicts):
            return "PASS"
        return "info"

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "title": self.title,
            "size": self.size,
            "items": self.items,
            "ours_s": self.ours_s,
            "bare_s": self.bare_s,
            "bare_label": self.bare_label,
            "ratio_to_bare": self.ratio_to_bare,
            "ours_items_per_s": (self.items / self.ours_s) if self.ours_s and self.items else None,
            "fastest_peer": self.fastest_peer.name if self.fastest_peer else None,
            "speedup_vs_fastest_peer": self.speedup_vs_peer,
            "peers": [asdict(p) for p in self.peers],
            "checks": [c.to_dict() for c in self.checks],
            "status": self.status,
            "skipped": self.skipped,
            "notes": list(self.notes),
            "extra": self.extra,
        }


def fmt_seconds(s: float | None) -> str:
    """Human-readable duration."""
    if s is None:
        return "—"
    if s >= 1.0:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} µs"


def _rate(items: int, s: float | None) -> str:
    if not s or not items or items <= 1:
        return ""
    r = items / s
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if r >= scale:
            return f" ({r / scale:.3g} {unit}/s)"
    return f" ({r:.3g}/s)"


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _blas() -> dict[str, Any]:
    try:
        from threadpoolctl import threadpool_info  # optional

        return {"threadpoolctl": threadpool_info()}
    except ImportError:
        pass
    import numpy as np

    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        return {
            "name": blas.get("name"),
            "version": blas.get("version"),
            "source": "numpy.show_config (threadpoolctl not installed)",
        }
    except Exception as exc:  # an informational field must never stop the benchmark
        return {"error": repr(exc)}


def machine_info() -> dict[str, Any]:
    """CPU model, cores, Python, numpy/scipy versions and BLAS."""
    import numpy as np
    import scipy

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    try:
        load = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        load = None
    return {
        "load_average_1_5_15_min": load,
        "cpu_model": _cpu_model(),
        "logical_cores": os.cpu_count(),
        "usable_cores": affinity,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas": _blas(),
        "numpy_madvise_hugepage": bool(np._core.multiarray._get_madvise_hugepage()),
        "transparent_hugepage": _thp(),
        "peers": {name: _version(name) for name in ("mujoco", "pinocchio", "roboticstoolbox")},
    }


def _thp() -> str:
    """The kernel's transparent-huge-page settings (enabled / defrag, the bracketed choice of each), or "unknown"."""
    out = []
    for name in ("enabled", "defrag"):
        try:
            with open(f"/sys/kernel/mm/transparent_hugepage/{name}") as f:
                text = f.read()
        except OSError:
            return "unknown"
        out.append(text[text.index("[") + 1 : text.index("]")] if "[" in text else text.strip())
    return " / ".join(out)


def _version(module: str) -> str:
    """Installed version of a distribution-backed module, or "not installed"."""
    import importlib.metadata
    import importlib.util

    if importlib.util.find_spec(module) is None:
        return "not installed"
    dist = {"pinocchio": "pin", "roboticstoolbox": "roboticstoolbox-python"}.get(module, module)
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "installed (version unknown)"


def markdown(rows: list[Row], machine: dict[str, Any], command: str) -> str:
    """The results as a markdown table, followed by the checks, peers and notes of each row."""
    blas = machine.get("blas", {})
    blas_s = blas.get("name") or "see JSON"
    if blas.get("version"):
        blas_s += f" {blas['version']}"
    load = machine.get("load_average_1_5_15_min")
    load_s = f", load average {load[0]:g} / {load[1]:g} / {load[2]:g} (1/5/15 min) at the end" if load else ""
    util = machine.get("in_process_cpu_utilisation")
    if util is not None:
        load_s += f", the in-process rows got {util:.0%} of a core (CPU/wall)"
    out = [
        f"Machine: {machine['cpu_model']}, {machine['usable_cores']} cores{load_s}, Python {machine['python']}, "
        f"numpy {machine['numpy']} ({blas_s}; MADV_HUGEPAGE {'on' if machine.get('numpy_madvise_hugepage') else 'off'}, "
        f"THP {machine.get('transparent_hugepage', 'unknown')}), scipy {machine['scipy']}; peers: "
        + ", ".join(f"{k} {v}" for k, v in machine.get("peers", {}).items())
        + f".  Command: `{command}`.",
        "",
        "| benchmark | size | scaralab | baseline | ours / baseline | fastest peer (this run) | speedup vs peer | status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r.skipped:
            out.append(f"| {r.title} | {r.size} | — | — | — | — | — | SKIP |")
            continue
        ratio = f"{r.ratio_to_bare:.2f}×" if r.ratio_to_bare is not None else "—"
        peer = r.fastest_peer
        peer_s = f"{peer.name}: {fmt_seconds(peer.seconds_per_item)}/item" if peer else "none measured"
        speed = f"{r.speedup_vs_peer:.3g}×" if r.speedup_vs_peer is not None else "—"
        bare = f"{r.bare_label}: {fmt_seconds(r.bare_s)}" if r.bare_s is not None else "—"
        out.append(
            f"| {r.title} | {r.size} | {fmt_seconds(r.ours_s)}{_rate(r.items, r.ours_s)} | {bare} | {ratio} | "
            f"{peer_s} | {speed} | {r.status} |"
        )
    out.append("")
    for r in rows:
        out.append(f"- **{r.title}** — {r.status}" + (f": skipped, {r.skipped}" if r.skipped else ""))
        for c in r.checks:
            out.append(f"  - {c.describe()}")
        for p in r.peers:
            detail = f"{fmt_seconds(p.seconds_per_item)}/item" if p.seconds_per_item else ""
            method = f" via {p.method}" if p.method else ""
            note = f"; {p.note}" if p.note else ""
            out.append(f"  - peer {p.name}: {p.status}{' ' + detail if detail else ''}{method}{note}")
        for n in r.notes:
            out.append(f"  - {n}")
    return "\n".join(out) + "\n"


def to_json_dict(rows: list[Row], machine: dict[str, Any], command: str, smoke: bool, total_s: float) -> dict[str, Any]:
    """JSON-ready results (times in seconds)."""
    return {
        "command": command,
        "smoke": smoke,
        "total_s": total_s,
        "machine": machine,
        "rows": [r.to_dict() for r in rows],
    }
