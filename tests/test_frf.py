"""FRF to reduced-order modal model (thesis 5.2-5.3, Eq. 5.8-5.23).

Synthetic FRFs with known modes and named tolerances, in the style of sdypy-EMA: the four pad
modes of Eq. 5.23 with 2 % complex noise through UFF 58 and back (ACCEPTANCE), twelve modes
reduced by their H2 norm (ACCEPTANCE), H1 from time records of a known 2-DOF system simulated
exactly (piecewise-linear input, matrix-exponential discretisation), the orthogonal-polynomial
RFP against the printed normal equations, and the written ``[[modes]]`` as a modal model.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

import creepgroan as cg
from creepgroan.errors import ParameterError
from creepgroan.identify.frf import (
    frf_dataset,
    h1_estimate,
    impact_h1,
    relative_frf,
    relative_h1,
    to_velocity,
)
from creepgroan.identify.lscf import lscf_poles, select_poles, stabilization_chart
from creepgroan.identify.modal_reduction import (
    IdentifiedMode,
    fit_frf,
    fit_modal_gains,
    h2_norm,
    modal_frf,
    mode_from_pole_residue,
    model_h2_norm,
    modes_toml,
    reduce_modes,
    with_modes,
)
from creepgroan.identify.rfp import rfp_fit, rfp_normal_equations
from creepgroan.io.frf_files import list_uff58, read_frf, write_frf_csv, write_uff58
from creepgroan.io.model_file import dump_model, loads_model
from creepgroan.models import Modal

# Named tolerances (acceptance of issue 4, item 5).
FREQUENCY_TOL = 0.005  # natural frequency, relative
DAMPING_TOL = 0.10  # d_i, relative
ALPHA_TOL = 0.10  # alpha_i, relative
NOISE = 0.02  # complex noise, relative to |H| at each frequency

#: Eq. 5.23: (alpha [1/kg], d [1/s], k [1/s^2]).
EQ_5_23 = [
    (0.01028, 150.0, 3.234e5),
    (0.07617, 359.3, 6.434e6),
    (0.1334, 144.9, 1.432e7),
    (0.06125, 543.7, 1.475e8),
]


def _weak_modes() -> list[tuple[float, float, float]]:
    """Eight lightly damped modes with H2 norms of 5e-5..1e-4 (the four: 5.9e-4..7.8e-3)."""
    out = []
    for f, zeta, norm in [
        (150, 0.010, 5e-5),
        (250, 0.008, 6e-5),
        (500, 0.006, 8e-5),
        (800, 0.005, 1e-4),
        (1100, 0.005, 1e-4),
        (1400, 0.006, 8e-5),
        (1650, 0.005, 1e-4),
        (2250, 0.004, 1e-4),
    ]:
        wn = 2 * math.pi * f
        d = 2 * zeta * wn
        out.append((norm * math.sqrt(2 * d), d, wn**2))
    return out


FREQ = np.arange(1.0, 2500.0 + 0.25, 0.5)  # [Hz], 0.5 Hz lines up to 2.5 kHz


def _frf(modes, f=FREQ) -> np.ndarray:
    s = 2j * np.pi * f
    return sum(a * s / (s * s + d * s + k) for a, d, k in modes)


def _noisy(h: np.ndarray, seed: int, level: float = NOISE) -> np.ndarray:
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size)
    return h * (1.0 + level * noise / math.sqrt(2.0))


def _fn(k: float) -> float:
    return math.sqrt(k) / (2 * math.pi)


def _match(fitted, truth):
    """Pair each true mode with the fitted mode nearest in natural frequency."""
    pairs = []
    for a, d, k in truth:
        m = min(fitted, key=lambda m: abs(m.natural_frequency_hz - _fn(k)))
        pairs.append((m, (a, d, k)))
    return pairs


def _check_modes(fitted, truth):
    assert len(fitted) == len(truth), [round(m.natural_frequency_hz, 1) for m in fitted]
    for m, (a, d, k) in _match(fitted, truth):
        assert abs(m.natural_frequency_hz / _fn(k) - 1) < FREQUENCY_TOL, (m, k)
        assert abs(m.damping / d - 1) < DAMPING_TOL, (m, d)
        assert abs(m.alpha / a - 1) < ALPHA_TOL, (m, a)


# --------------------------------------------------------------------------- H2 norm


@pytest.mark.parametrize("alpha,d,k", [*EQ_5_23, (2.0, 3.0, 40.0), (1e-3, 1e3, 1e4)])
def test_h2_norm_closed_form_against_integration_and_gramian(alpha, d, k):
    """||alpha s/(s^2 + d s + k)||_2 = alpha/sqrt(2 d): quadrature and the Lyapunov Gramian."""

    def power(w):
        return alpha**2 * w**2 / ((k - w**2) ** 2 + (d * w) ** 2)

    wn = math.sqrt(k)
    # Split at the resonance so quad sees the peak; the tails decay like 1/w^2.
    pieces = [(0, wn), (wn, 10 * wn), (10 * wn, np.inf)]
    total = sum(scipy.integrate.quad(power, a, b, limit=400, epsabs=0)[0] for a, b in pieces)
    numerical = math.sqrt(2 * total / (2 * math.pi))  # even integrand over (-inf, inf)
    assert h2_norm(alpha, d) == pytest.approx(numerical, rel=1e-6)
    assert model_h2_norm([IdentifiedMode(alpha, d, k)]) == pytest.approx(numerical, rel=1e-8)
    assert IdentifiedMode(alpha, d, k).h2_norm == pytest.approx(alpha / math.sqrt(2 * d))


def test_h2_norm_of_a_sum_is_not_the_sum_of_norms():
    """The model norm (Gramian) matches quadrature of |H1 + H2|^2 for two close modes."""
    modes = [IdentifiedMode(0.1, 50.0, (2 * math.pi * 100) ** 2)]
    modes.append(IdentifiedMode(0.2, 60.0, (2 * math.pi * 110) ** 2))
    w = np.linspace(0, 2 * math.pi * 5000, 400_001)
    h = modal_frf(modes, w / (2 * math.pi))
    total = scipy.integrate.trapezoid(np.abs(h) ** 2, w)
    tail = (0.3**2) / w[-1]  # |H|^2 ~ (sum alpha)^2 / w^2 beyond the grid
    numerical = math.sqrt((total + tail) / math.pi)
    assert model_h2_norm(modes) == pytest.approx(numerical, rel=2e-4)
    rss = math.hypot(*(m.h2_norm for m in modes))
    assert abs(model_h2_norm(modes) - rss) / rss > 0.01


def test_reduction_threshold_eq_5_10():
    modes = [IdentifiedMode(*m) for m in EQ_5_23]
    norms = [m.h2_norm for m in modes]  # 5.9e-4, 2.8e-3, 7.8e-3, 1.9e-3
    kept, dropped = reduce_modes(modes, 1e-3)
    assert [m.h2_norm for m in kept] == [n for n in norms if n > 1e-3]
    assert [m.h2_norm for m in dropped] == [norms[0]]
    with pytest.raises(ParameterError):
        reduce_modes(modes, -1.0)


def test_pole_and_residue_to_mode():
    """alpha = 2 Re(r), d = -2 Re(lambda), k = |lambda|^2, r from lim (s - lambda) H(s)."""
    for alpha, d, k in EQ_5_23:
        lam = complex(-d / 2, math.sqrt(k - d * d / 4))
        s = lam * (1 + 1e-7j)
        r = (s - lam) * alpha * s / (s * s + d * s + k)
        m = mode_from_pole_residue(lam, r)
        assert m.alpha == pytest.approx(alpha, rel=1e-5)
        assert m.damping == pytest.approx(d, rel=1e-12)
        assert m.stiffness == pytest.approx(k, rel=1e-12)
        assert m.pole == pytest.approx(lam, rel=1e-12)


def test_gains_by_least_squares_are_exact_for_exact_poles():
    poles = [IdentifiedMode(*m).pole for m in EQ_5_23]
    alphas, _ = fit_modal_gains(FREQ, _frf(EQ_5_23), poles)
    np.testing.assert_allclose(alphas, [m[0] for m in EQ_5_23], rtol=1e-10)


# --------------------------------------------------------------------------- ACCEPTANCE


@pytest.mark.parametrize("method", ["lscf", "rfp"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_eq_5_23_with_noise_through_uff58(tmp_path, method, seed):
    """ACCEPTANCE: the four modes of Eq. 5.23, 2 % complex noise, written to UFF 58 as an
    accelerance and read back: f_n within 0.5 %, d_i and alpha_i within 10 %."""
    h = _noisy(_frf(EQ_5_23), seed)
    accelerance = h * 2j * np.pi * FREQ
    path = tmp_path / "pad.uff"
    write_uff58(path, frf_dataset(FREQ, accelerance, response="acceleration"))
    ds = read_frf(path)
    assert ds.attrs["response"] == "acceleration" and ds.frf.attrs["units"] == "m/s^2/N"
    v = to_velocity(ds)
    np.testing.assert_allclose(v.frf.values, h, rtol=1e-9)
    fit = fit_frf(
        v.frequency.values, v.frf.values, method=method, n_modes="auto" if method == "lscf" else 4
    )
    _check_modes(fit.modes, EQ_5_23)
    # The fit leaves the noise: RMS relative residual at the noise level.
    assert fit.relative_error() == pytest.approx(NOISE, rel=0.1)


@pytest.mark.parametrize("method", ["rfp", "lscf"])
def test_twelve_modes_reduced_by_h2_keep_the_dominant_four(method):
    """ACCEPTANCE: fit 12 modes (Eq. 5.23 plus 8 weak ones), reduce by H2 (Eq. 5.10): the
    four of Eq. 5.23 remain, each within the tolerances; the reduced model fits worse
    (Fig. 5.5 (a) vs (b))."""
    truth = EQ_5_23 + _weak_modes()
    h = _noisy(_frf(truth), seed=7)
    fit = fit_frf(FREQ, h, method=method, n_modes=12)
    if method == "rfp":
        assert fit.rational.poles.size == 24  # denominator degree 2 x 12
    assert len(fit.modes) > 4 + 3  # the physical ones, most of the weak modes among them
    largest_weak = max(h2_norm(a, d) for a, d, _ in _weak_modes())
    smallest_strong = min(h2_norm(a, d) for a, d, _ in EQ_5_23)
    eps = math.sqrt(largest_weak * smallest_strong)  # a designer's threshold between them
    kept, dropped = fit.reduce(eps)
    _check_modes(kept, EQ_5_23)
    assert len(dropped) == len(fit.modes) - 4
    assert fit.relative_error() < 0.5 * fit.relative_error(kept)
    assert fit.relative_error(kept) < 0.25


# --------------------------------------------------------------------------- RFP


def _missed(poles, truth, tol=1e-4):
    found = np.abs(poles[(poles.imag > 0) & (poles.real < 0)]) / (2 * math.pi)
    return [k for _, _, k in truth if found.size == 0 or np.min(np.abs(found / _fn(k) - 1)) > tol]


def test_rfp_orthogonal_polynomials_against_the_normal_equations():
    """The thesis' 12-mode fit, noise-free: Eq. 5.20 in powers of j omega is numerically
    singular and loses most modes, in rad/s or normalised; in Forsythe polynomials with
    reweighting the reduced system is well-conditioned and every pole comes out."""
    truth = EQ_5_23 + _weak_modes()
    h = _frf(truth)
    poles_raw, _, cond_raw = rfp_normal_equations(FREQ, h, 12)
    poles_norm, _, cond_norm = rfp_normal_equations(FREQ, h, 12, normalize=True)
    assert cond_raw > 1e100 and cond_norm > 1e25
    assert len(_missed(poles_raw, truth)) >= 6 and len(_missed(poles_norm, truth)) >= 6
    fit = rfp_fit(FREQ, h, 12)
    assert fit.condition < 1e3
    assert _missed(fit.poles, truth, tol=1e-6) == []
    np.testing.assert_allclose(fit(FREQ), h, rtol=1e-5, atol=1e-8 * np.abs(h).max())


def test_rfp_four_modes_both_ways_and_residues():
    """Four modes, noise-free: the sign-corrected Eq. 5.20 and the thesis' one-shot fit in
    orthogonal polynomials both give the exact poles; the residues give alpha = 2 Re(r)."""
    h = _frf(EQ_5_23)
    poles, _, cond = rfp_normal_equations(FREQ, h, 4, normalize=True)
    assert cond > 1e15 and _missed(poles, EQ_5_23, tol=1e-6) == []
    for kw, cond_max in [(dict(weighting="uniform", iterations=0), 1e9), ({}, 1e2)]:
        fit = rfp_fit(FREQ, h, 4, **kw)
        assert fit.condition < cond_max
        assert _missed(fit.poles, EQ_5_23, tol=1e-6) == []
        np.testing.assert_allclose(fit(FREQ), h, rtol=1e-5, atol=1e-8 * np.abs(h).max())
        found = fit.poles[fit.poles.imag > 0]
        r = fit.residues(found)
        alpha = [a for _, a in sorted(zip(np.abs(found), 2 * r.real, strict=True))]
        np.testing.assert_allclose(alpha, [m[0] for m in EQ_5_23], rtol=1e-5)


def test_rfp_weighting_and_iterations_matter_with_noise():
    """With 2 % noise the thesis' one-shot Levy fit loses the weak 90 Hz mode; the
    Sanathanan-Koerner iterations with relative weights recover it."""
    h = _noisy(_frf(EQ_5_23), seed=1)
    fn1 = _fn(EQ_5_23[0][2])
    one_shot = rfp_fit(FREQ, h, 4, weighting="uniform", iterations=0).poles
    iterated = rfp_fit(FREQ, h, 4).poles
    near = [np.min(np.abs(np.abs(p) / (2 * math.pi) - fn1)) / fn1 for p in (one_shot, iterated)]
    assert near[0] > 0.1 and near[1] < FREQUENCY_TOL


# --------------------------------------------------------------------------- LSCF chart


def test_stabilization_chart_separates_physical_from_noise_poles():
    h = _noisy(_frf(EQ_5_23), seed=4)
    chart = stabilization_chart(lscf_poles(FREQ, h, range(2, 49)), (FREQ[0], FREQ[-1]))
    assert set(np.unique(chart.status)) == {0, 1, 2}
    clusters = select_poles(chart)
    assert len(clusters) == 4
    for c, (_, d, k) in zip(clusters, EQ_5_23, strict=True):
        assert abs(c.natural_frequency_hz / _fn(k) - 1) < FREQUENCY_TOL
        assert abs(c.damping_ratio / (d / (2 * math.sqrt(k))) - 1) < DAMPING_TOL
        assert c.support > 0.4


def test_band_selection_fits_the_modes_inside():
    h = _noisy(_frf(EQ_5_23), seed=5)
    fit = fit_frf(FREQ, h, band=(300.0, 900.0), residuals=True)
    _check_modes(fit.modes, EQ_5_23[1:3])
    assert fit.band[0] >= 300.0 and fit.band[1] <= 900.0


# --------------------------------------------------------------------------- H1 from records


class _Linear:
    """M x'' + C x' + K x = b F(t), simulated exactly for piecewise-linear F (test reference).

    Diagonalised first-order form; each complex mode z' = lam z + u is advanced by
    z_{n+1} = e^{lam h} z_n + (g0 - g1/h) u_n + (g1/h) u_{n+1},
    g0 = (e^{lam h} - 1)/lam, g1 = (e^{lam h} - 1 - lam h)/lam^2.
    """

    def __init__(self, m, c, k, b):
        self.m, self.c, self.k, self.b = map(np.asarray, (m, c, k, b))
        n = self.m.shape[0]
        minv = np.linalg.inv(self.m)
        self.a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ self.k, -minv @ self.c]])
        self.bb = np.concatenate([np.zeros(n), minv @ self.b])
        self.n = n

    def frf(self, f, shift=0.0):
        """Receptance X/F at s = 2 pi j f + shift."""
        s = 2j * np.pi * np.asarray(f) + shift
        out = np.empty((s.size, self.n), dtype=complex)
        for i, si in enumerate(s):
            out[i] = np.linalg.solve(si * si * self.m + si * self.c + self.k, self.b)
        return out

    def simulate(self, force, dt):
        lam, vec = np.linalg.eig(self.a)
        u = np.linalg.solve(vec, self.bb)
        e = np.exp(lam * dt)
        g0 = (e - 1) / lam
        g1 = (e - 1 - lam * dt) / lam**2
        z = np.empty((lam.size, force.size), dtype=complex)
        for i in range(lam.size):
            z[i] = u[i] * scipy.signal.lfilter([g1[i] / dt, g0[i] - g1[i] / dt], [1, -e[i]], force)
        state = (vec @ z).real
        x, v = state[: self.n], state[self.n :]
        acc = np.linalg.solve(self.m, self.b[:, None] * force - self.c @ v - self.k @ x)
        return x, v, acc


def _two_dof() -> _Linear:
    """Pad (1 kg) on a stiff spring to a suspension mass (0.5 kg) on ground: ~60 and ~210 Hz."""
    k = np.array([[2.0e5 + 4.0e5, -4.0e5], [-4.0e5, 4.0e5]])
    m = np.diag([0.5, 1.0])
    return _Linear(m, 2e-4 * k + 5.0 * m, k, [0.0, 1.0])


def _record(system, force_fine, q):
    """Simulate on the fine grid, then anti-alias (causal FIR, as a measurement chain) and
    decimate both channels alike: the filter cancels in H1."""
    fs_fine = 2048.0 * q
    _, _, acc = system.simulate(force_fine, 1.0 / fs_fine)
    taps = scipy.signal.firwin(20 * q + 1, 0.8 / q)
    dec = [scipy.signal.lfilter(taps, 1.0, x)[::q] for x in (force_fine, *acc)]
    return dec[0], dec[1:], 2048.0


def test_h1_welch_recovers_the_frf_of_a_2dof_system():
    """Random force, Welch H1 of the accelerance at the pad against the exact FRF: away from
    the resonances to 0.1 %, at them within the Hann leakage bias, which shrinks with the
    segment length; response noise leaves H1 unbiased and shows in the coherence."""
    system = _two_dof()
    rng = np.random.default_rng(11)
    q = 8
    force = rng.standard_normal(int(64 * 2048 * q))
    f_rec, (_, a_pad), fs = _record(system, force, q)

    def error(response, segment):
        ds = h1_estimate(f_rec, response, fs, segment=segment)
        f = ds.frequency.values
        band = (f > 20) & (f < 700)
        exact = -((2 * np.pi * f[band]) ** 2) * system.frf(f[band])[:, 1]
        return np.abs(ds.frf.values[band] - exact) / np.abs(exact), ds.coherence.values[band], ds

    err2, _, _ = error(a_pad, 2.0)
    err8, _, ds = error(a_pad, 8.0)
    assert np.median(err8) < 1e-3 and np.max(err8) < 0.025
    assert np.max(err8) < 0.7 * np.max(err2)  # leakage bias at the 52 Hz resonance
    assert ds.attrs["averages"] == 15  # 64 s in 8 s Hann segments, half overlapping
    noisy = a_pad + 0.05 * np.std(a_pad) * rng.standard_normal(a_pad.size)
    err, coh, _ = error(noisy, 4.0)
    assert np.median(err) < 0.02
    assert np.median(coh) > 0.95 and coh.min() < 0.9  # noise shows at the antiresonance


def test_impact_h1_with_exponential_window_and_the_modes_back():
    """Hammer hits (half-sine pulses) on the pad, one of them doubled (rejected): H1 over the
    hits is exactly H(s + 1/tau); fitting it with the window correction returns the true
    poles."""
    system = _two_dof()
    q, fs = 8, 2048.0
    fs_fine = fs * q
    tau, block = 0.2, 1.0
    force = np.zeros(int(11.0 * fs_fine))
    width = 1e-3
    pulse = np.sin(np.pi * np.arange(int(width * fs_fine) + 1) / (width * fs_fine)) * 100.0
    starts = (np.arange(10) * 1.05 + 0.05) * fs_fine
    rng = np.random.default_rng(3)
    for s0 in starts.astype(int):
        force[s0 : s0 + pulse.size] += pulse * (0.8 + 0.4 * rng.random())
    double = int(starts[6] + 0.02 * fs_fine)  # a double hit 20 ms after the seventh
    force[double : double + pulse.size] += 0.5 * pulse
    f_rec, (_, a_pad), _ = _record(system, force, q)
    a_noisy = a_pad + 1e-3 * np.max(np.abs(a_pad)) * rng.standard_normal(a_pad.size)
    for response, tol in [(a_pad, 2e-4), (a_noisy, 3e-3)]:
        ds = impact_h1(f_rec, response, fs, block=block, exponential_tau=tau, force_window=0.01)
        assert ds.attrs["averages"] == 9 and ds.attrs["rejected_hits"] == 2
        assert ds.attrs["exponential_tau"] == tau
        f = ds.frequency.values
        band = (f > 5) & (f < 600)
        s = 2j * np.pi * f[band] + 1 / tau
        exact = s**2 * system.frf(f[band], shift=1 / tau)[:, 1]
        err = np.abs(ds.frf.values[band] - exact) / np.abs(exact).max()
        assert np.max(err) < tol
    lam = np.linalg.eigvals(system.a)
    lam = np.sort_complex(lam[lam.imag > 0])
    v = to_velocity(ds)
    sel = (v.frequency.values > 5) & (v.frequency.values < 600)
    fit = fit_frf(v.frequency.values[sel], v.frf.values[sel], n_modes=2, exponential_tau=tau)
    got = np.sort_complex(np.array([m.pole for m in fit.modes]))
    np.testing.assert_allclose(got.imag, lam.imag, rtol=1e-3)
    np.testing.assert_allclose(got.real, lam.real, rtol=0.02)
    # Without the correction the windowed decay rate comes back (52 Hz mode: 13 + 5 1/s).
    raw = fit_frf(v.frequency.values[sel], v.frf.values[sel], n_modes=2)
    raw_poles = np.sort_complex(np.array([m.pole for m in raw.modes]))
    assert raw_poles.real[0] == pytest.approx(lam.real[0] - 1 / tau, rel=0.02)


def test_relative_frf_pad_minus_suspension_eq_5_22():
    """(x1' - xL')/F from the two records equals the exact relative mobility, and the
    suspension mode, where pad and suspension move together, all but vanishes from it."""
    # Suspension (20 kg) on a soft spring (about 27 Hz), pad (1 kg) stiffly on it; force on the pad.
    k_susp, k_pad = 6.0e5, 1.0e7
    k = np.array([[k_pad, -k_pad], [-k_pad, k_pad + k_susp]])
    m = np.diag([1.0, 20.0])
    system = _Linear(m, 1e-5 * k + 10.0 * m, k, [1.0, 0.0])
    rng = np.random.default_rng(5)
    q = 8
    force = rng.standard_normal(int(32 * 2048 * q))
    f_rec, (a_pad, a_susp), fs = _record(system, force, q)
    ds = to_velocity(relative_h1(f_rec, a_pad, a_susp, fs, segment=4.0))
    f = ds.frequency.values
    band = (f > 10) & (f < 800)
    rec = system.frf(f[band])
    exact = 2j * np.pi * f[band] * (rec[:, 0] - rec[:, 1])
    err = np.abs(ds.frf.values[band] - exact) / np.abs(exact)
    assert np.median(err) < 0.02
    # Same answer from the two FRFs (Eq. 5.21) subtracted.
    pad = h1_estimate(f_rec, a_pad, fs, segment=4.0)
    susp = h1_estimate(f_rec, a_susp, fs, segment=4.0)
    diff = to_velocity(relative_frf(pad, susp))
    np.testing.assert_allclose(diff.frf.values, ds.frf.values, rtol=1e-8, atol=1e-15)
    f_susp = math.sqrt(k_susp / 21.0) / (2 * math.pi)
    i = np.argmin(np.abs(f - f_susp))
    pad_v = to_velocity(pad)
    assert abs(ds.frf.values[i]) < 0.1 * abs(pad_v.frf.sel(frequency=f[i]).item())


# --------------------------------------------------------------------------- files


def test_uff58_binary_and_csv_round_trips(tmp_path):
    h = _noisy(_frf(EQ_5_23), seed=9)
    ds = frf_dataset(FREQ, h, response="velocity", coherence=np.full(FREQ.size, 0.99))
    write_uff58(tmp_path / "b.uff", ds, binary=True)
    back = read_frf(tmp_path / "b.uff")
    np.testing.assert_array_equal(back.frf.values, h)
    np.testing.assert_allclose(back.frequency.values, FREQ, rtol=1e-9)
    write_frf_csv(tmp_path / "h.csv", ds)
    back = read_frf(tmp_path / "h.csv")
    np.testing.assert_array_equal(back.frf.values, h)
    np.testing.assert_array_equal(back.coherence.values, 0.99)
    assert back.attrs["response"] == "velocity"


def test_csv_units_and_errors(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("frequency [Hz],real,imag\n10,1e-4,2e-4\n20,3e-4,4e-4\n")
    ds = read_frf(p)
    assert ds.attrs["response"] == "velocity" and ds.frf.values[0] == 1e-4 + 2e-4j
    p.write_text(
        "frequency [rad/s],real [mm/s^2/N],imag [mm/s^2/N]\n62.83185307179586,1,2\n100,3,4\n"
    )
    ds = read_frf(p)
    assert ds.attrs["response"] == "acceleration"
    assert ds.frequency.values[0] == pytest.approx(10.0)
    assert ds.frf.values[0] == pytest.approx(1e-3 + 2e-3j)
    p.write_text("frequency [Hz],real [g/N],imag [g/N]\n1,1,0\n2,1,0\n")
    assert read_frf(p).frf.values[0] == pytest.approx(9.80665)
    for text, message in [
        ("frequency [Hz],real\n1,2\n2,3\n", "missing column 'imag'"),
        ("frequency [Hz],real,imag\n1,2,3\n2,nan,4\n", "NaN"),
        ("frequency [Hz],real,imag\n2,2,3\n1,1,4\n", "increasing"),
        ("frequency [Hz],real [m/s],imag [m/s]\n1,2,3\n2,1,4\n", "not an FRF"),
    ]:
        p.write_text(text)
        with pytest.raises(ParameterError, match=re.escape(message)):
            read_frf(p)


# --------------------------------------------------------------------------- model file


def test_written_modes_load_as_a_modal_model_and_simulate():
    """The [[modes]] text drops into a modal model file; with identified modes the real-brake
    model groans like the one with the modes of Eq. 5.23."""
    h = _noisy(_frf(EQ_5_23), seed=2)
    fit = fit_frf(FREQ, h, n_modes=4)
    text = modes_toml(fit.modes, ["test"])
    base = dump_model(cg.load_preset("real-brake"))
    without = re.sub(r"\[\[modes\]\]\n(?:[a-z]+ = .*\n)+\n?", "", base)
    model = loads_model(without + "\n" + text, source="identified.toml")
    assert isinstance(model.structure, Modal) and len(model.structure.modes) == 4
    for got, m in zip(model.structure.modes, fit.modes, strict=True):
        assert (got.alpha, got.damping, got.stiffness) == (m.alpha, m.damping, m.stiffness)
    true = cg.load_preset("real-brake")
    assert with_modes(true, fit.modes).structure == model.structure
    a = cg.simulate(model, 0.3, rtol=1e-7)
    b = cg.simulate(true, 0.3, rtol=1e-7)
    late = a.time.values > 0.15
    amp_a = np.ptp(a.torsion_angle.values[late])
    amp_b = np.ptp(b.torsion_angle.values[late])
    assert amp_a == pytest.approx(amp_b, rel=0.02)
    assert a.stick.values[late].any() and b.stick.values[late].any()


def test_negative_alpha_cannot_go_into_a_model():
    with pytest.raises(ParameterError, match="alpha"):
        IdentifiedMode(-0.01, 10.0, 1e4).to_mode()


# --------------------------------------------------------------------------- CLI


def _one_error_line(capsys, where: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and where in err[0], err[0]
    return err[0]


def test_cli_pad_minus_suspension_to_modes_file(tmp_path, capsys, cli):
    """Two accelerances in one UFF (pad, suspension); --minus forms Eq. 5.22. The suspension
    carries the same 27.5 Hz mode as the pad (it moves with it) and drops out."""
    truth = EQ_5_23
    s = 2j * np.pi * FREQ
    susp_mode = (0.05, 20.0, (2 * np.pi * 27.5) ** 2)
    common = _frf([susp_mode])
    pad = _noisy(_frf(truth), seed=8) + common
    path = tmp_path / "hammer.uff"
    write_uff58(path, frf_dataset(FREQ, pad * s, response="acceleration"), description="pad")
    write_uff58(
        path,
        frf_dataset(FREQ, common * s, response="acceleration"),
        description="susp",
        append=True,
    )
    assert len(list_uff58(path)) == 2
    out, plot, chart = tmp_path / "modes.toml", tmp_path / "fit.png", tmp_path / "chart.png"
    code = cli(
        [
            *("fit-frf", str(path), "--index", "0", "--minus", "1", "--reduce", "5%"),
            *("--out", str(out), "--plot", str(plot), "--chart", str(chart)),
        ]
    )
    assert code == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert "wrote" in printed and "fit-frf: lscf" in printed
    model = loads_model(
        re.sub(
            r"\[\[modes\]\]\n(?:[a-z]+ = .*\n)+\n?", "", dump_model(cg.load_preset("real-brake"))
        )
        + out.read_text()
    )
    fitted = [IdentifiedMode(m.alpha, m.damping, m.stiffness) for m in model.structure.modes]
    _check_modes(fitted, truth)
    assert plot.stat().st_size > 10_000 and chart.stat().st_size > 10_000


@pytest.mark.parametrize(
    "extra,where",
    [
        (["--modes", "0"], "--modes"),
        (["--band", "900:100"], "--band"),
        (["--method", "polymax"], "--method"),
        (["--reduce", "abc"], "--reduce"),
        (["--reduce", "1"], "--reduce"),  # no mode has an H2 norm above 1
        (["--method", "rfp", "--modes", "4", "--chart", "c.png"], "--chart"),
    ],
)
def test_cli_bad_input_one_line_no_output(tmp_path, capsys, cli, extra, where):
    path = tmp_path / "pad.csv"
    write_frf_csv(path, frf_dataset(FREQ, _frf(EQ_5_23)))
    out = tmp_path / "modes.toml"
    code = cli(["fit-frf", str(path), "--out", str(out), *extra])
    assert code == 2
    _one_error_line(capsys, where)
    assert not out.exists()


def test_cli_file_errors(tmp_path, capsys, cli):
    out = tmp_path / "modes.toml"
    assert cli(["fit-frf", str(tmp_path / "none.uff"), "--out", str(out)]) == 2
    _one_error_line(capsys, "no such file")
    two = tmp_path / "two.uff"
    for i in range(2):
        write_uff58(two, frf_dataset(FREQ, _frf(EQ_5_23)), append=bool(i))
    assert cli(["fit-frf", str(two), "--out", str(out)]) == 2
    assert "choose one by index" in _one_error_line(capsys, "two.uff")
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency [Hz],real,imag\n1,2,3\n2,nan,4\n")
    assert cli(["fit-frf", str(bad), "--out", str(out)]) == 2
    _one_error_line(capsys, "NaN")
    assert not out.exists()
