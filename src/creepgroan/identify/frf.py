"""Frequency response functions from hammer tests (thesis 5.3, Eq. 5.21-5.22).

An FRF is an :class:`xarray.Dataset` with dimension ``frequency`` [Hz] and

* ``frf``: complex, response per force, with ``units`` ``m/N``, ``m/s/N`` (= s/kg, the
  thesis' unit of Eq. 5.8) or ``m/s^2/N``;
* ``coherence`` (optional): ordinary coherence ``|G_fx|^2 / (G_ff G_xx)`` [-];
* attributes ``response`` (``displacement`` | ``velocity`` | ``acceleration``), ``estimator``,
  ``averages``, ``exponential_tau`` [s] (0: no exponential window) and ``source``.

Estimators (``F`` the force spectrum, ``X`` the response spectrum of one average):

* :func:`h1_estimate`: Welch-averaged ``H1 = G_fx / G_ff`` for continuous (random, burst)
  excitation, with ``G_fx = <conj(F) X>``, ``G_ff = <|F|^2>``. ``H1`` is unbiased by noise on
  the response channel; noise on the force biases it low.
* :func:`impact_h1`: one block per hammer hit (found by a force threshold), a force window
  (samples outside the pulse set to zero) and an optional exponential window
  ``exp(-(t - t0)/tau)`` applied to force *and* response. Then the averaged ``H1`` is exactly
  ``H(s + 1/tau)``: the FRF of the same system with every pole moved ``1/tau`` to the left
  (the residues unchanged), which :func:`creepgroan.identify.modal_reduction.fit_frf` undoes
  (``exponential_tau``).

The relative FRF of the thesis (Eq. 5.21-5.22): with ``H_{x1-xN,F} = F(x1')/F(F_in)`` for the
pad and ``H_{xL-xN,F} = F(xL')/F(F_in)`` for the suspension,
``H_{x1-xL,F} = F(x1' - xL')/F(F_in) = H_{x1-xN,F} - H_{xL-xN,F}`` by linearity
(:func:`relative_frf`, or :func:`relative_h1` straight from the two acceleration records);
a suspension mode in which pad and suspension move together drops out of it.

Measured accelerations give an accelerance; :func:`to_velocity` divides by ``j omega``
(the time integration of 5.3 done in the frequency domain) and drops ``f = 0``.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal
import xarray as xr

from creepgroan._validate import positive
from creepgroan.errors import ParameterError
from creepgroan.io.frf_dataset import FRF_UNITS, RESPONSES, check_response, frf_dataset

__all__ = [
    "FRF_UNITS",
    "RESPONSES",
    "acceleration_to_velocity",
    "find_impacts",
    "frf_dataset",
    "h1_estimate",
    "impact_h1",
    "relative_frf",
    "relative_h1",
    "select_band",
    "to_velocity",
]

_POWER = {"displacement": 0, "velocity": 1, "acceleration": 2}
_response = check_response


def _records(force, responses, sample_rate) -> tuple[np.ndarray, list[np.ndarray], float]:
    fs = positive("sample_rate", sample_rate, " Hz")
    f = np.asarray(getattr(force, "values", force), dtype=float)
    if f.ndim != 1:
        raise ParameterError("force", f"expected a 1-d record, got shape {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ParameterError("force", "all samples must be finite (no NaN or inf)")
    out = []
    for name, r in responses:
        x = np.asarray(getattr(r, "values", r), dtype=float)
        if x.shape != f.shape:
            raise ParameterError(
                name, f"expected {f.size} samples like the force, got shape {x.shape}"
            )
        if not np.all(np.isfinite(x)):
            raise ParameterError(name, "all samples must be finite (no NaN or inf)")
        out.append(x)
    return f, out, fs


def h1_estimate(
    force,
    response,
    sample_rate: float,
    *,
    response_kind: str = "acceleration",
    segment: float | None = None,
    overlap: float = 0.5,
    window: str = "hann",
) -> xr.Dataset:
    """Welch-averaged ``H1 = G_fx / G_ff`` and coherence from force and response records.

    Parameters
    ----------
    force : array_like
        Excitation force [N], uniformly sampled.
    response : array_like
        Response in SI units of ``response_kind`` (m, m/s or m/s^2), same samples.
    sample_rate : float
        [Hz].
    response_kind : {"acceleration", "velocity", "displacement"}
    segment : float, optional
        Segment length [s] (default: an eighth of the record, at least 256 samples).
    overlap : float
        Fraction of a segment shared with the next, in [0, 1).
    window : str
        scipy window name (default Hann).

    Returns
    -------
    xarray.Dataset
        ``frf`` and ``coherence`` over ``frequency`` (0 to Nyquist).
    """
    _response("response_kind", response_kind)
    f, (x,), fs = _records(force, [("response", response)], sample_rate)
    nper = (
        max(256, f.size // 8) if segment is None else round(positive("segment", segment, " s") * fs)
    )
    if nper > f.size:
        raise ParameterError("segment", f"{nper} samples is longer than the record ({f.size})")
    if nper < 16:
        raise ParameterError("segment", f"needs at least 16 samples, got {nper}")
    if not 0.0 <= overlap < 1.0:
        raise ParameterError("overlap", f"must lie in [0, 1), got {overlap!r}")
    nover = round(overlap * nper)
    kw = dict(fs=fs, window=window, nperseg=nper, noverlap=nover, detrend="constant")
    freq, gff = scipy.signal.welch(f, **kw)
    _, gxx = scipy.signal.welch(x, **kw)
    _, gfx = scipy.signal.csd(f, x, **kw)  # <conj(F) X>
    if np.any(gff <= 0):
        gff = np.where(gff > 0, gff, np.finfo(float).tiny)
    h = gfx / gff
    with np.errstate(invalid="ignore", divide="ignore"):
        coh = np.where(gxx > 0, np.abs(gfx) ** 2 / (gff * gxx), 0.0)
    averages = 1 + (f.size - nper) // (nper - nover)
    return frf_dataset(
        freq,
        h,
        response=response_kind,
        coherence=np.clip(coh, 0.0, 1.0),
        estimator="H1 (Welch)",
        averages=averages,
    )


def find_impacts(
    force, sample_rate: float, *, threshold: float = 0.2, dead_time: float
) -> np.ndarray:
    """Sample indices where hammer hits start: ``|F|`` rises above ``threshold x max|F|``.

    Parameters
    ----------
    force : array_like
        [N].
    sample_rate : float
        [Hz].
    threshold : float
        Fraction of the largest force magnitude (0..1).
    dead_time : float
        [s]: a crossing closer than this to the previous hit is the same hit (or a double hit).

    Returns
    -------
    numpy.ndarray
        Indices of the first sample above the threshold of each hit.
    """
    f = np.abs(np.asarray(force, dtype=float))
    if not 0.0 < threshold < 1.0:
        raise ParameterError("threshold", f"must lie in (0, 1), got {threshold!r}")
    above = f > threshold * f.max()
    starts = np.flatnonzero(above & ~np.concatenate([[False], above[:-1]]))
    hits: list[int] = []
    gap = round(dead_time * sample_rate)
    for i in starts:
        if not hits or i - hits[-1] >= gap:
            hits.append(int(i))
    return np.asarray(hits, dtype=int)


def impact_h1(
    force,
    response,
    sample_rate: float,
    *,
    block: float,
    response_kind: str = "acceleration",
    pretrigger: float = 0.01,
    force_window: float = 0.005,
    exponential_tau: float | None = None,
    threshold: float = 0.2,
) -> xr.Dataset:
    """``H1`` averaged over hammer hits, with force and exponential windows.

    Each hit (:func:`find_impacts`) opens a block of ``block`` seconds starting
    ``pretrigger`` seconds before the threshold crossing; a hit with another pulse less than a
    block away (a double hit, or hits too close) is rejected. In each block the mean of the
    first half of the pre-trigger is removed from both channels (the offsets; the half next to
    the hit may hold the pre-ringing of a linear-phase anti-aliasing filter), the force is set
    to zero from ``force_window`` seconds after the crossing on (the force window: the rest is
    sensor noise), and both channels are multiplied by ``exp(-(t - t0)/tau)`` when
    ``exponential_tau`` is given (so the response decays inside the block; the FRF becomes
    ``H(s + 1/tau)``, see the module docstring).

    Parameters
    ----------
    force, response : array_like
        Records [N] and [m, m/s or m/s^2], same length.
    sample_rate : float
        [Hz].
    block : float
        Block length [s]; the frequency resolution is ``1/block``. Hits must be at least a
        block apart.
    response_kind : {"acceleration", "velocity", "displacement"}
    pretrigger : float
        [s] kept before each crossing.
    force_window : float
        [s] after the crossing during which the force is kept.
    exponential_tau : float, optional
        Time constant [s] of the exponential window (none by default).
    threshold : float
        Trigger level, a fraction of the largest force.

    Returns
    -------
    xarray.Dataset
        ``frf`` and ``coherence`` over ``frequency`` (0 to Nyquist); attributes
        ``exponential_tau`` [s] (0 without window), ``averages`` (hits used) and
        ``rejected_hits``.
    """
    _response("response_kind", response_kind)
    f, (x,), fs = _records(force, [("response", response)], sample_rate)
    nblock = round(positive("block", block, " s") * fs)
    npre = round(max(float(pretrigger), 0.0) * fs)
    nforce = round(positive("force_window", force_window, " s") * fs)
    # Every pulse; a hit counts if no other pulse lies within a block of it (double hits and
    # hits too close together are rejected) and its block lies inside the record.
    pulses = find_impacts(f, fs, threshold=threshold, dead_time=force_window)
    gaps = np.diff(pulses)
    spacing = nblock - npre
    alone = np.ones(pulses.size, dtype=bool)
    alone[1:] &= gaps >= spacing
    alone[:-1] &= gaps >= spacing
    inside = (pulses - npre >= 0) & (pulses - npre + nblock <= f.size)
    hits = pulses[alone & inside]
    rejected = int(np.count_nonzero(inside & ~alone))
    if hits.size == 0:
        raise ParameterError(
            "force",
            f"no complete, single hammer hit found (threshold {threshold:g} x max|F|, "
            f"block {block:g} s, {rejected} double or too close hits rejected)",
        )
    t = np.arange(nblock) / fs
    expw = (
        np.ones(nblock)
        if not exponential_tau
        else np.exp(-t / positive("exponential_tau", exponential_tau, " s"))
    )
    # Offsets from the first half of the pre-trigger: the half next to the hit may already
    # hold the pre-ringing of a linear-phase anti-aliasing filter.
    noff = npre // 2
    gff = gxx = 0.0
    gfx = 0.0j
    for i in hits:
        i0 = i - npre
        fb = f[i0 : i0 + nblock].copy()
        xb = x[i0 : i0 + nblock].copy()
        if noff > 0:
            fb -= fb[:noff].mean()
            xb -= xb[:noff].mean()
        fb[npre + nforce :] = 0.0
        fspec = np.fft.rfft(fb * expw)
        xspec = np.fft.rfft(xb * expw)
        gff = gff + np.abs(fspec) ** 2
        gxx = gxx + np.abs(xspec) ** 2
        gfx = gfx + np.conj(fspec) * xspec
    freq = np.fft.rfftfreq(nblock, 1.0 / fs)
    h = gfx / np.where(gff > 0, gff, np.finfo(float).tiny)
    with np.errstate(invalid="ignore", divide="ignore"):
        coh = np.where(gxx > 0, np.abs(gfx) ** 2 / (gff * gxx), 0.0)
    ds = frf_dataset(
        freq,
        h,
        response=response_kind,
        coherence=np.clip(coh, 0.0, 1.0),
        estimator="H1 (impacts)",
        averages=int(hits.size),
        exponential_tau=float(exponential_tau or 0.0),
    )
    ds.attrs["rejected_hits"] = rejected
    return ds


def to_velocity(ds: xr.Dataset) -> xr.Dataset:
    """The velocity FRF [m/s/N = s/kg]: accelerance / (j omega), receptance x (j omega).

    ``f = 0`` is dropped (an accelerance cannot be integrated there). Coherence is kept.

    Parameters
    ----------
    ds : xarray.Dataset
        An FRF Dataset (attribute ``response``).

    Returns
    -------
    xarray.Dataset
    """
    kind = _response("response", ds.attrs.get("response", "velocity"))
    if kind == "velocity":
        return ds
    keep = ds.frequency.values > 0
    out = ds.isel(frequency=keep)
    jw = 2j * np.pi * out.frequency.values
    values = out.frf.values * jw ** (1 - _POWER[kind])
    out = out.copy()
    out["frf"] = (
        "frequency",
        values,
        {"units": FRF_UNITS["velocity"], "long_name": "velocity per force"},
    )
    out.attrs["response"] = "velocity"
    out.attrs["estimator"] = f"{ds.attrs.get('estimator', '')}, {kind} -> velocity".lstrip(", ")
    return out


def acceleration_to_velocity(ds: xr.Dataset) -> xr.Dataset:
    """Accelerance to mobility: divide by ``j omega`` (see :func:`to_velocity`)."""
    if ds.attrs.get("response") != "acceleration":
        raise ParameterError(
            "response", f"expected an acceleration FRF, got {ds.attrs.get('response')!r}"
        )
    return to_velocity(ds)


def relative_frf(pad: xr.Dataset, suspension: xr.Dataset) -> xr.Dataset:
    """``H_{x1-xL,F} = H_{x1-xN,F} - H_{xL-xN,F}`` (Eq. 5.22): pad minus suspension.

    Parameters
    ----------
    pad, suspension : xarray.Dataset
        FRFs of the pad and of the suspension to the same hammer force, on the same
        frequencies and of the same response kind.

    Returns
    -------
    xarray.Dataset
        Without coherence (use :func:`relative_h1` on the records for that).
    """
    if pad.attrs.get("response") != suspension.attrs.get("response"):
        raise ParameterError(
            "relative FRF",
            f"pad is {pad.attrs.get('response')!r}, "
            f"suspension {suspension.attrs.get('response')!r}",
        )
    fp, fsu = pad.frequency.values, suspension.frequency.values
    if fp.shape != fsu.shape or not np.allclose(fp, fsu, rtol=1e-9, atol=0.0):
        raise ParameterError("relative FRF", "pad and suspension FRFs need the same frequencies")
    return frf_dataset(
        fp,
        pad.frf.values - suspension.frf.values,
        response=pad.attrs.get("response", "velocity"),
        estimator=f"{pad.attrs.get('estimator', 'given')}, pad minus suspension",
        averages=int(pad.attrs.get("averages", 0)),
        exponential_tau=float(pad.attrs.get("exponential_tau", 0.0)),
        source=str(pad.attrs.get("source", "")),
    )


def relative_h1(
    force, pad_response, suspension_response, sample_rate: float, *, impacts: bool = False, **kwargs
) -> xr.Dataset:
    """Eq. 5.22 from the records: ``H1`` of ``x1 - xL`` per hammer force, with coherence.

    Parameters
    ----------
    force : array_like
        Hammer force [N].
    pad_response, suspension_response : array_like
        Pad and suspension responses (same kind, e.g. both accelerations [m/s^2]).
    sample_rate : float
        [Hz].
    impacts : bool
        Use :func:`impact_h1` (hammer hits) instead of :func:`h1_estimate` (Welch).
    **kwargs
        Passed on to the estimator.

    Returns
    -------
    xarray.Dataset
    """
    _, (a, b), _ = _records(
        force,
        [("pad_response", pad_response), ("suspension_response", suspension_response)],
        sample_rate,
    )
    estimator = impact_h1 if impacts else h1_estimate
    ds = estimator(force, a - b, sample_rate, **kwargs)
    ds.attrs["estimator"] += ", pad minus suspension"
    return ds


def select_band(ds: xr.Dataset, f_min: float, f_max: float) -> xr.Dataset:
    """The FRF between ``f_min`` and ``f_max`` [Hz] (inclusive)."""
    if not (math.isfinite(f_min) and math.isfinite(f_max) and f_max > f_min):
        raise ParameterError("band", f"needs finite F1 < F2, got {f_min}:{f_max}")
    f = ds.frequency.values
    keep = (f >= f_min) & (f <= f_max)
    if np.count_nonzero(keep) < 8:
        raise ParameterError(
            "band",
            f"only {np.count_nonzero(keep)} frequencies in {f_min:g}:{f_max:g} Hz "
            f"(the FRF covers {f[0]:g}:{f[-1]:g} Hz)",
        )
    return ds.isel(frequency=keep)
