"""The countermeasure studies behind ``creepgroan countermeasure``, one function each.

Each takes the model and plain values (speeds and loads as sequences: one value holds the
operating point, several span a map axis), makes the experiment's decisions (a voltage ramp
or maps; the ramp's top voltage), and returns a result with the protocol of every result of
the package: ``summary()`` (the text the command prints), ``to_dataset()`` (what it writes)
and ``plot()`` (the picture, matplotlib loaded on the call). The defaults are these
functions' own; the command line shows and uses the same.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import xarray as xr

from creepgroan.analysis.maps import MapGrid, MapOptions
from creepgroan.countermeasures.design import (
    Envelope,
    damping_study,
    damping_summary,
    parameter_sweep,
    parse_variations,
    sweep_table,
)
from creepgroan.countermeasures.dither import (
    ActivePad,
    VoltageRampResult,
    amplitude_map,
    amplitude_map_summary,
    dither_maps,
    dither_maps_summary,
    excitation_study,
    excitation_summary,
    voltage_ramp,
)
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel
from creepgroan.progress import Progress

__all__ = ["StudyResult", "damping", "dither", "excite", "sweep"]


@dataclass(frozen=True)
class StudyResult:
    """A study's Dataset, its text and its picture.

    Attributes
    ----------
    dataset : xarray.Dataset
    text : str
    picture : str
        Name of the function of :mod:`creepgroan.plot.countermeasures` that draws it.
    """

    dataset: xr.Dataset = field(repr=False)
    text: str
    picture: str

    def summary(self) -> str:
        return self.text

    def to_dataset(self) -> xr.Dataset:
        return self.dataset

    def plot(self):
        from creepgroan.plot import countermeasures

        return getattr(countermeasures, self.picture)(self.dataset)


def _load(pressure, normal_force) -> tuple[str, tuple[float, ...]]:
    if (pressure is None) == (normal_force is None):
        raise ParameterError("pressure", "give exactly one of pressure [bar] and normal_force [N]")
    kind = "pressure" if pressure is not None else "normal_force"
    return kind, tuple(float(x) for x in (pressure if pressure is not None else normal_force))


def dither(
    model: BrakeModel,
    speed: Sequence[float],
    pressure: Sequence[float] | None = None,
    normal_force: Sequence[float] | None = None,
    *,
    direction: str = "out-of-plane",
    gain: float = 1.0e-3,
    frequency: float = 20.0e3,
    amplitudes: Sequence[float] | None = None,
    u_max: float | None = None,
    ramp_time: float = 30.0,
    hold: float = 0.0,
    steps: int = 200,
    disturbance: float = 1e-3,
    seed: int = 0,
    workers: int | None = None,
    progress: Progress | None = None,
) -> VoltageRampResult | StudyResult:
    """The averaged active pad or carrier (thesis 6.1).

    Without ``amplitudes``: a voltage ramp (:func:`~creepgroan.countermeasures.dither.voltage_ramp`)
    at the one operating point, ``u_max`` by default 1.5 times the averaged ``U_c1``. With
    ``amplitudes``: maps over (speed, load) at each amplitude when both have several values
    (:func:`~creepgroan.countermeasures.dither.dither_maps`), else the amplitude map over the
    one that has (:func:`~creepgroan.countermeasures.dither.amplitude_map`).
    """
    pad = ActivePad(direction, gain, frequency)
    speeds = tuple(float(x) for x in speed)
    kind, loads = _load(pressure, normal_force)
    if amplitudes is not None:
        amps = tuple(float(x) for x in amplitudes)
        if direction == "out-of-plane" and max(amps) > 1:
            raise ParameterError("amplitudes", "alpha lies in [0, 1] (Eq. 6.7)")
        if len(speeds) > 1 and len(loads) > 1:
            grid = MapGrid(speeds, loads, kind)
            ds = dither_maps(model, grid, amps, pad=pad, workers=workers)
            return StudyResult(ds, dither_maps_summary(ds, pad), "plot_dither_maps")
        if len(amps) < 2 or (len(speeds) == 1 and len(loads) == 1):
            raise ParameterError(
                "amplitudes",
                "an amplitude map needs N >= 2 amplitudes and the speed or the load as a range",
            )
        by_speed = len(speeds) > 1
        axes = {"speed": list(speeds) if by_speed else speeds[0]}
        axes[kind] = loads[0] if by_speed else list(loads)
        ds = amplitude_map(model, amps, pad=pad, **axes)
        return StudyResult(ds, amplitude_map_summary(ds, pad), "plot_amplitude_map")
    if len(speeds) != 1 or len(loads) != 1:
        raise ParameterError(
            "speed" if len(speeds) != 1 else kind,
            "a voltage ramp holds one operating point: give numbers (ranges need amplitudes)",
        )
    return voltage_ramp(
        model,
        pad,
        u_max,
        ramp_time,
        speed=speeds[0],
        **{kind: loads[0]},
        hold=hold,
        steps=steps,
        disturbance=disturbance,
        seed=seed,
        progress=progress,
    )


def excite(
    model: BrakeModel,
    speed: Sequence[float],
    pressure: Sequence[float] | None = None,
    normal_force: Sequence[float] | None = None,
    *,
    frequencies: Sequence[float],
    bracket: tuple[float, float],
    direction: str = "out-of-plane",
    iterations: int = 6,
    duration: float = 1.5,
    corrugation_length: float | None = None,
) -> StudyResult:
    """The actual kHz excitation in the time domain against the averaged model
    (:func:`~creepgroan.countermeasures.dither.excitation_study`) at one operating point."""
    kind, loads = _load(pressure, normal_force)
    ds = excitation_study(
        model,
        direction,
        frequencies,
        bracket,
        speed=float(speed[0]),
        **{kind: loads[0]},
        corrugation_length=corrugation_length,
        iterations=iterations,
        duration=duration,
    )
    return StudyResult(ds, excitation_summary(ds), "plot_excitation_study")


def _grid(speed, pressure, normal_force) -> MapGrid:
    kind, loads = _load(pressure, normal_force)
    return MapGrid(tuple(float(x) for x in speed), loads, kind)


def damping(
    model: BrakeModel,
    envelope: Envelope,
    speed: Sequence[float],
    pressure: Sequence[float] | None = None,
    normal_force: Sequence[float] | None = None,
    *,
    dampings: Sequence[float] = (2.0, 2.5),
    critical_pressure: float | None = 8.0,
    options: MapOptions | None = None,
    workers: int | None = None,
) -> StudyResult:
    """Shaft damping as a countermeasure (thesis 6.2, Fig. 6.9, 6.11):
    :func:`~creepgroan.countermeasures.design.damping_study` on the grid of the axes."""
    grid = _grid(speed, pressure, normal_force)
    ds = damping_study(
        model,
        grid,
        envelope,
        dampings,
        options=options,
        workers=workers,
        critical_pressure=critical_pressure,
    )
    return StudyResult(ds, damping_summary(ds), "plot_variant_maps")


def sweep(
    model: BrakeModel,
    envelope: Envelope,
    speed: Sequence[float],
    pressure: Sequence[float] | None = None,
    normal_force: Sequence[float] | None = None,
    *,
    vary: Sequence[str],
    options: MapOptions | None = None,
    workers: int | None = None,
) -> StudyResult:
    """Design variants ranked by the groan area (``vary``: ``KEY=V1,V2,...`` items,
    :func:`~creepgroan.countermeasures.design.parse_variations`)."""
    parameters = parse_variations(model, vary)
    grid = _grid(speed, pressure, normal_force)
    ds = parameter_sweep(model, parameters, grid, envelope, options=options, workers=workers)
    return StudyResult(ds, "\n".join(sweep_table(ds)), "plot_tornado")
