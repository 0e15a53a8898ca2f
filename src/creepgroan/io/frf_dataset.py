"""The FRF Dataset: one frequency response function with its units and provenance.

An FRF is an :class:`xarray.Dataset` with dimension ``frequency`` [Hz] and

* ``frf``: complex, response per force, with ``units`` ``m/N``, ``m/s/N`` (= s/kg, the
  thesis' unit of Eq. 5.8) or ``m/s^2/N``;
* ``coherence`` (optional): ordinary coherence ``|G_fx|^2 / (G_ff G_xx)`` [-];
* attributes ``response`` (``displacement`` | ``velocity`` | ``acceleration``), ``estimator``,
  ``averages``, ``exponential_tau`` [s] (0: no exponential window) and ``source``.

The file readers and writers (:mod:`creepgroan.io.frf_files`) and the estimators
(:mod:`creepgroan.identify.frf`) both build it with :func:`frf_dataset`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError

__all__ = ["FRF_UNITS", "RESPONSES", "check_response", "frf_dataset"]

#: Response kinds and the SI unit of their FRF per newton.
FRF_UNITS: dict[str, str] = {
    "displacement": "m/N",
    "velocity": "m/s/N",
    "acceleration": "m/s^2/N",
}
RESPONSES = tuple(FRF_UNITS)


def check_response(where: str, kind: str) -> str:
    """``kind`` if it is a response kind of :data:`FRF_UNITS`, else a located error."""
    if kind not in FRF_UNITS:
        raise ParameterError(where, f"unknown response {kind!r} (allowed: {', '.join(RESPONSES)})")
    return kind


def frf_dataset(
    frequency,
    frf,
    *,
    response: str = "velocity",
    coherence=None,
    estimator: str = "given",
    averages: int = 0,
    exponential_tau: float = 0.0,
    source: str = "",
) -> xr.Dataset:
    """Wrap an FRF as the Dataset described in the module docstring.

    Parameters
    ----------
    frequency : array_like
        [Hz], strictly increasing, >= 0.
    frf : array_like
        Complex values in the SI unit of ``response`` per newton (:data:`FRF_UNITS`).
    response : {"displacement", "velocity", "acceleration"}
    coherence : array_like, optional
        [-], same length.
    estimator, averages, exponential_tau, source
        Attributes (how it was measured; ``exponential_tau`` [s], 0 for none).

    Returns
    -------
    xarray.Dataset
    """
    check_response("response", response)
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(frf, dtype=complex)
    if f.ndim != 1 or h.shape != f.shape:
        raise ParameterError(
            "frf", f"frequency and FRF must be 1-d of equal length, got {f.shape}, {h.shape}"
        )
    if f.size < 2:
        raise ParameterError("frf", "needs at least 2 frequencies")
    if not np.all(np.isfinite(f)):
        raise ParameterError("frequency", "must be finite (no NaN or inf)")
    if np.any(np.diff(f) <= 0) or f[0] < 0:
        raise ParameterError("frequency", "must be >= 0 and strictly increasing")
    if not np.all(np.isfinite(h)):
        raise ParameterError("frf", "values must be finite (no NaN or inf)")
    ds = xr.Dataset(
        {
            "frf": (
                "frequency",
                h,
                {"units": FRF_UNITS[response], "long_name": f"{response} per force"},
            )
        },
        coords={"frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"})},
        attrs={
            "response": response,
            "estimator": estimator,
            "averages": int(averages),
            "exponential_tau": float(exponential_tau),
            "source": source,
        },
    )
    if coherence is not None:
        c = np.asarray(coherence, dtype=float)
        if c.shape != f.shape or not np.all(np.isfinite(c)):
            raise ParameterError("coherence", f"expected {f.size} finite values")
        ds["coherence"] = ("frequency", c, {"units": "1", "long_name": "ordinary coherence"})
    return ds
