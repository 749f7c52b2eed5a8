"""The shaper family against its published closed forms, the hump definitions, SI's band, the figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scaralab.control import shapers as sh
from scaralab.errors import ConfigError

W = 2.0 * math.pi * 4.3
ZETAS = (0.0, 0.03, 0.1)


def _kt(zeta):
    root = math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * math.pi / root), 2.0 * math.pi / (W * root)


@pytest.mark.parametrize("zeta", ZETAS)
def test_zv_zvd_zvdd_equal_singer_seering_closed_forms(zeta):
    # Singer & Seering (1990): binomial amplitudes in K, impulses half a damped period apart
    k, td = _kt(zeta)
    for fn, coef in ((sh.zv, [1, 1]), (sh.zvd, [1, 2, 1]), (sh.zvdd, [1, 3, 3, 1])):
        s = fn(W, zeta)
        n = len(coef)
        a = np.array([c * k**i for i, c in enumerate(coef)]) / (1 + k) ** (n - 1)
        assert np.abs(s.amplitudes - a).max() <= 1e-12
        assert np.abs(s.times - 0.5 * td * np.arange(n)).max() <= 1e-12
        assert float(sh.residual_vibration(s, W, zeta)) <= 1e-12  # zero vibration at the design


@pytest.mark.parametrize("zeta", ZETAS)
def test_mzv_equals_its_derivation(zeta):
    # (a1, a2, a1) at 0, 3/8, 3/4 Td with a2 = sqrt(2) a1, weighted by K'^i, K' = exp(-0.75 zeta pi / sqrt(1 - zeta^2))
    _, td = _kt(zeta)
    kk = math.exp(-0.75 * zeta * math.pi / math.sqrt(1 - zeta * zeta))
    a = np.array([1.0, math.sqrt(2.0) * kk, kk * kk])
    s = sh.mzv(W, zeta)
    assert np.abs(s.amplitudes - a / a.sum()).max() <= 1e-12
    assert np.abs(s.times - td * np.array([0.0, 0.375, 0.75])).max() <= 1e-12
    assert float(sh.residual_vibration(s, W, zeta)) <= 1e-12


def test_ei_undamped_closed_form_and_damped_fit():
    v = 0.05
    _, td = _kt(0.0)
    s = sh.ei(W, 0.0)
    assert np.abs(s.amplitudes - [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]).max() <= 1e-12
    assert np.abs(s.times - [0.0, td / 2, td]).max() <= 1e-12
    # Singhose's EI: V equals the tolerance at the design frequency (the hump), to the fit's accuracy when damped
    assert abs(float(sh.residual_vibration(s, W, 0.0)) - v) <= 1e-12
    for z in (0.05, 0.1):
        assert abs(float(sh.residual_vibration(sh.ei(W, z), W, z)) - v) <= 2e-3


def _humps(s, zeta):
    r = np.linspace(0.2, 1.8, 16001)
    v = sh.residual_vibration(s, r * W, zeta)
    i = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:])) + 1
    return r[i], v[i]


def test_hump_ei_closed_forms_and_humps():
    # Singhose, Porter, Tuttle & Singer (1997), V = 5 %
    v = 0.05
    x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1 / 3)
    a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
    s2 = sh.ei2(W, 0.0)
    assert np.abs(s2.amplitudes - [a1, 0.5 - a1, 0.5 - a1, a1]).max() <= 1e-12
    assert np.abs(s2.times - math.pi / W * np.arange(4)).max() <= 1e-12
    b1 = (1 + 3 * v + 2 * math.sqrt(2 * v * (v + 1))) / 16
    b2 = (1 - v) / 4
    s3 = sh.ei3(W, 0.0)
    assert np.abs(s3.amplitudes - [b1, b2, 1 - 2 * (b1 + b2), b2, b1]).max() <= 1e-12
    assert np.abs(s3.times - math.pi / W * np.arange(5)).max() <= 1e-12
    # the definition: two (three) humps that rise exactly to V_tol, zero (V_tol) at the design
    r2, h2 = _humps(s2, 0.0)
    assert r2.size == 2 and np.abs(h2 - v).max() <= 1e-6 and float(sh.residual_vibration(s2, W, 0.0)) <= 1e-12
    r3, h3 = _humps(s3, 0.0)
    assert r3.size == 3 and np.abs(h3 - v).max() <= 1e-6
    # the damped curve fits keep the humps at 5 % within half a percentage point inside their range
    for fn, z in ((sh.ei2, 0.05), (sh.ei2, 0.1), (sh.ei3, 0.05)):
        _, h = _humps(fn(W, z), z)
        assert h.size >= 2 and np.abs(h - v).max() <= 5e-3
        assert abs(fn(W, z).amplitudes.sum() - 1) <= 1e-12


def test_hump_fits_tend_to_the_closed_forms():
    for fn in (sh.ei2, sh.ei3):
        a, b = fn(W, 0.0), fn(W, 1e-6)
        assert np.abs(a.amplitudes - b.amplitudes).max() <= 2e-3
        assert np.abs(a.times - b.times).max() <= 2e-3 * a.duration


def test_si_meets_its_band():
    lo, hi = 2 * math.pi * 3.0, 2 * math.pi * 6.0
    for zeta in (0.0, 0.05):
        s = sh.si(lo, hi, zeta)
        v = sh.residual_vibration(s, np.linspace(lo, hi, 2001), zeta)
        assert v.max() <= 0.05 * (1 + 1e-6)
        assert abs(s.amplitudes.sum() - 1) <= 1e-12 and np.all(s.amplitudes >= 0)
        # a band this wide (2:1) needs more than a ZVD, which leaves more than 5 % at its edges
        zvd = sh.zvd(math.sqrt(lo * hi), zeta)
        assert sh.residual_vibration(zvd, np.array([lo, hi]), zeta).max() > 0.05


def test_si_refuses_an_empty_band():
    with pytest.raises(ConfigError, match="SI band"):
        sh.si(10.0, 5.0)


def test_figures_band_and_smoothing():
    f = sh.shaper_figures(sh.zvd(2 * math.pi * 5.0), 5.0, 0.0, accel=10.0)
    lo, hi = f.band_5pct_hz
    s = f.shaper
    assert float(sh.residual_vibration(s, 2 * math.pi * lo, 0.0)) == pytest.approx(0.05, abs=1e-9)
    assert float(sh.residual_vibration(s, 2 * math.pi * hi, 0.0)) == pytest.approx(0.05, abs=1e-9)
    assert lo < 5.0 < hi and f.residual_at_design_percent <= 1e-10
    # ZVD: impulses 1/4, 1/2, 1/4 at 0, 0.1, 0.2 s: variance 0.005 s^2, smoothing 0.5 * 10 * 0.005 m = 25 mm
    assert f.smoothing_mm == pytest.approx(25.0, rel=1e-12)
    # wider band, longer shaper, more smoothing along the family
    order = [sh.shaper_figures(sh.make_shaper(k, 2 * math.pi * 5.0), 5.0) for k in ("zv", "zvd", "zvdd")]
    widths = [o.band_5pct_hz[1] - o.band_5pct_hz[0] for o in order]
    assert widths == sorted(widths) and [o.smoothing_mm for o in order] == sorted(o.smoothing_mm for o in order)


def test_figures_carry_the_sensitivity_curve_that_the_plot_draws():
    # the library computes the curve; plotting only draws it (it imports nothing from control.shapers)
    f = sh.shaper_figures(sh.zvd(2 * math.pi * 5.0, 0.03), 5.0, 0.03)
    lo, hi = sh.CURVE_SPAN
    assert f.curve_freq_hz.shape == f.curve_residual.shape == (sh.CURVE_POINTS,)
    assert f.curve_freq_hz[0] == pytest.approx(lo * 5.0) and f.curve_freq_hz[-1] == pytest.approx(hi * 5.0)
    assert not f.curve_freq_hz.flags.writeable and not f.curve_residual.flags.writeable
    # V at the carried frequencies is V of the shaper: the same function evaluated on the same numbers
    assert np.array_equal(f.curve_residual, sh.residual_vibration(f.shaper, 2 * np.pi * f.curve_freq_hz, 0.03))
    line = f.plot().axes[0].lines[0]
    assert np.array_equal(line.get_xdata(), f.curve_freq_hz)
    assert np.array_equal(line.get_ydata(), 100.0 * f.curve_residual)
    import scaralab.plotting.control as pc

    assert not hasattr(pc, "residual_vibration"), "plotting recomputes the residual vibration"


def test_smoothing_is_the_corner_cut_of_the_shaped_arc():
    # a circle of radius R at speed v (centripetal a = v^2/R): the shaped path runs inside by 0.5 a sigma^2
    s = sh.zv(2 * math.pi * 5.0)
    radius, v = 0.5, 1.0
    t = np.arange(0.0, 3.0, 1e-4)
    p = radius * np.stack([np.cos(v / radius * t), np.sin(v / radius * t)], -1)
    _, ps = sh.shape_signal(t, p, s, extend=False)
    inside = radius - np.hypot(ps[t > 0.5, 0], ps[t > 0.5, 1])
    assert inside.mean() == pytest.approx(sh.smoothing(s, v * v / radius), rel=0.02)


def test_shaper_of_type_checks():
    with pytest.raises(ConfigError, match="^type"):
        sh.shaper_of_type("zz", 5.0)
    with pytest.raises(ConfigError, match="^band_hz"):
        sh.shaper_of_type("zv", 5.0, 0.0, (4.0, 6.0))
    with pytest.raises(ConfigError, match="3hump_ei damping ratio"):
        sh.shaper_of_type("3hump_ei", 5.0, 0.25)
    assert sh.shaper_of_type("si", 5.0).name == "si"


@pytest.mark.parametrize("band", [(0.552, 1.0, 0.046), (0.905, 1.0, 0.128), (0.45, 1.0, 0.0)])
def test_si_spacing_search_refuses_by_dual_bound_as_the_lp_would(monkeypatch, band):
    # the search skips LPs whose infeasibility a recent LP's dual weights prove: same shaper, fewer LPs
    from scaralab.control.shapers import robust as sh  # the module that holds the search (its private names)

    calls = []
    solve = sh._si_peak
    monkeypatch.setattr(sh, "_si_peak", lambda *a: calls.append(1) or solve(*a))
    fast = sh.si(*band)
    n_fast = len(calls)
    monkeypatch.setattr(
        sh._SiSearch, "feasible", lambda self, times: sh._si_peak(times, self.w, self.zeta)[0] <= self.target
    )
    calls.clear()
    every = sh.si(*band)
    assert np.array_equal(fast.times, every.times) and np.array_equal(fast.amplitudes, every.amplitudes)
    assert n_fast <= len(calls) and (n_fast < len(calls) or band[0] > 0.6)  # wide bands scan many spacings


@pytest.mark.parametrize(
    "args, message",
    [
        (["--freq-hz=1e308"], "error: --freq-hz: must be between 0.001 and 100000 Hz"),  # 2 pi f overflowed to inf
        (["--freq-hz=1e-9"], "error: --freq-hz: must be between 0.001 and 100000 Hz"),
        (["--type", "si", "--freq-hz", "5", "--band-hz", "1,1e300"], "error: --band-hz: must lie between 0.001 and"),
    ],
)
def test_shaper_design_frequency_out_of_range_is_one_line_naming_the_flag(args, message):
    # found by the CLI fuzz test: --freq-hz=1e308 blamed "shaper frequency" (no flag); a band was read as a point [m]
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "scaralab.cli", "shaper", *args], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 2
    [line] = out.stderr.strip().splitlines()
    assert line.startswith(message), line


def test_shaper_of_type_range_is_the_named_constant():
    from scaralab.control.shapers import SHAPER_FREQ_RANGE_HZ, shaper_of_type

    lo, hi = SHAPER_FREQ_RANGE_HZ
    assert shaper_of_type("zv", hi).duration == pytest.approx(0.5 / hi)
    with pytest.raises(ConfigError, match="^freq_hz"):
        shaper_of_type("zv", hi * 1.001)


@pytest.mark.parametrize("zeta", [0.0, 0.1, 0.3, 0.5, 0.6, 0.7, sh.SI_MAX_DAMPING])
def test_si_keeps_its_5_percent_promise_against_the_unshaped_command_at_every_damping(zeta):
    # with damping, V's reference (the unshaped command delayed to the last impulse) let the design buy its 5 %
    # with the decay during the shaper: at zeta = 0.7 the SI shaper left 150 % of the unshaped vibration at the
    # same instant; the design now bounds that same-instant residual R >= V, so both stay <= 5 % on the band
    f = 4.0
    s = sh.shaper_of_type("si", f, zeta)
    w = 2 * math.pi * np.linspace(f / 1.2, 1.2 * f, 4001)  # 10x the design's 400-point check grid
    r = sh.same_instant_residual(s, w, zeta)
    v = sh.residual_vibration(s, w, zeta)
    assert r.max() <= 0.05 * (1 + 1e-4), f"R = {r.max():.4f}: the promise is on the whole band, not on its grid"
    assert np.all(v <= r * (1 + 1e-12)) and v.max() <= 0.05 * (1 + 1e-4)
    assert s.amplitudes[-1] > 0 and abs(s.amplitudes.sum() - 1) <= 1e-12, "no trailing empty impulse"


def test_si_above_its_damping_range_is_refused_on_one_line(capsys):
    from scaralab.cli import main

    for zeta in ("0.8", "0.95"):
        with pytest.raises(SystemExit) as exc:
            main(["shaper", "--type", "si", "--freq-hz", "4", "--damping-ratio", zeta])
        out, err = capsys.readouterr()
        assert exc.value.code == 2 and out == ""
        (line,) = err.strip().splitlines()
        assert line.startswith("error: --damping-ratio: at most 0.75") and f"got {zeta}" in line
    with pytest.raises(SystemExit) as exc:
        main(["shaper", "--type", "si", "--freq-hz", "4", "--damping-ratio", "0.7", "--json"])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    import json

    d = json.loads(out)
    lo, hi = d["band_5pct_hz"]
    assert lo <= 4 / 1.2 and hi >= 4 * 1.2


def test_si_on_singer_seering_v_stays_available_for_the_residual_map():
    # the residual map's SI method (scara-400: a band 0.559:1 at zeta 0.641) keeps the V design it simulates;
    # bounding the same-instant residual there would need more than SI_MAX_IMPULSES impulses
    s = sh.si(0.559, 1.0, 0.641, reference="delayed")
    assert sh.residual_vibration(s, np.linspace(0.559, 1.0, 2001), 0.641).max() <= 0.05 * (1 + 1e-4)
    with pytest.raises(ConfigError, match="SI band"):
        sh.si(0.559, 1.0, 0.641)
    with pytest.raises(ConfigError, match="SI reference"):
        sh.si(0.559, 1.0, 0.1, reference="later")
