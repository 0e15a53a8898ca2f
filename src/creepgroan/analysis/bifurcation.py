"""Bifurcation diagram along speed or load (thesis Fig. 3.13).

Along one parameter: the largest real part of the eigenvalues of steady
sliding (stability, the II/III criterion) and the stick-slip cycle started from
stick (existence, amplitude, frequency): together they show the regions in
sequence, e.g. III, II, I with rising speed for alpha = 1 and II, III, II, I
for alpha = 2.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from creepgroan.analysis.limit_cycle import CycleSettings, cycle_on_system, region_of
from creepgroan.analysis.maps import LOAD_UNITS
from creepgroan.analysis.stability import max_real_eigenvalues
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, Schedule
from creepgroan.solvers.smooth import CompiledSystem


def bifurcation(
    model: BrakeModel,
    *,
    speeds=None,
    pressures=None,
    normal_forces=None,
    settings: CycleSettings | None = None,
) -> xr.Dataset:
    """Stability and stick-slip cycle along speeds (one load) or along loads (one speed).

    Exactly one of the three arguments is an array (the swept parameter); a
    scalar or None for the others (None: the model's operating value).

    Returns
    -------
    xarray.Dataset
        dim ``speed`` [rad/s], ``pressure`` [bar] or ``normal_force`` [N];
        ``max_real_eigenvalue`` [1/s], ``stick_slip``, ``amplitude`` [rad],
        ``rate_amplitude`` [rad/s], ``frequency`` [Hz], ``stick_fraction``, ``region``.
    """
    if model.friction.set_valued:
        raise ParameterError("model.friction", "the bifurcation diagram needs a smooth law")
    args = {"speed": speeds, "pressure": pressures, "normal_force": normal_forces}
    swept = [k for k, v in args.items() if v is not None and np.ndim(v) == 1]
    if len(swept) != 1:
        raise ParameterError("bifurcation", "sweep exactly one of speed, pressure, normal_force")
    name = swept[0]
    values = np.asarray(args[name], dtype=float)
    if values.size < 2 or np.any(~np.isfinite(values)):
        raise ParameterError(name, "needs at least two finite values")
    op = model.operating
    speed0 = float(op.speed(0.0)) if speeds is None else speeds
    if name != "speed" and np.ndim(speed0):
        raise ParameterError("speed", "give one speed when sweeping the load")

    def force_of(pressure=None, force=None):
        if force is not None:
            return float(force)
        if pressure is not None:
            return float(model.pressure_to_force(pressure))
        return float(model.normal_force_schedule()(0.0))

    if name == "speed":
        if np.any(values <= 0):
            raise ParameterError("speed", "must be > 0 rad/s")
        force = force_of(pressures, normal_forces)
        points = [(float(w), force) for w in values]
        unit = "rad/s"
    else:
        if np.any(values < 0):
            raise ParameterError(name, "must be >= 0")
        w = float(speed0)
        forces = values if name == "normal_force" else np.asarray(model.pressure_to_force(values))
        points = [(w, float(f)) for f in forces]
        unit = LOAD_UNITS[name]
    mech = model.structure.mechanics()
    maxre = np.empty(len(points))
    fields = {k: np.full(len(points), np.nan) for k in ("amplitude", "rate_amplitude", "frequency")}
    stick_fraction = np.zeros(len(points))
    exists = np.zeros(len(points), dtype=bool)
    for i, (w, f) in enumerate(points):
        maxre[i] = max_real_eigenvalues(mech, model.friction, w, [f])[0]
        sysc = CompiledSystem.from_parts(
            mech, model.friction, Schedule.constant(w), Schedule.constant(f)
        )
        c = cycle_on_system(sysc, model.structure.shaft, "stick", settings)
        exists[i] = c.exists
        fields["amplitude"][i] = c.amplitude
        fields["rate_amplitude"][i] = c.rate_amplitude
        fields["frequency"][i] = c.frequency
        stick_fraction[i] = c.stick_fraction
    region = np.array(
        [region_of(bool(m > 0), bool(e)) for m, e in zip(maxre, exists, strict=True)],
        dtype=np.int8,
    )
    dim = (name,)
    ds = xr.Dataset(
        {
            "max_real_eigenvalue": (dim, maxre, {"units": "1/s"}),
            "stick_slip": (dim, exists),
            "amplitude": (dim, fields["amplitude"], {"units": "rad", "long_name": "peak-to-peak"}),
            "rate_amplitude": (dim, fields["rate_amplitude"], {"units": "rad/s"}),
            "frequency": (dim, fields["frequency"], {"units": "Hz"}),
            "stick_fraction": (dim, stick_fraction, {"units": "1"}),
            "region": (dim, region, {"flag_meanings": "failed I II III pure_slip_cycle"}),
        },
        coords={name: (name, values, {"units": unit})},
    )
    ds.attrs.update(
        {
            "model_name": model.name,
            "swept": name,
            "speed": float(points[0][0]) if name != "speed" else np.nan,
            "normal_force": float(points[0][1]) if name == "speed" else np.nan,
        }
    )
    return ds
