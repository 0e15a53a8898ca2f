"""``creepgroan countermeasure``: dither, shaft damping and design sweeps (thesis 6.1, 6.2).

Subcommands:

* ``dither MODEL --speed W --pressure P --gain G``: a voltage ramp up and down with the
  averaged active pad (Eq. 6.7) or carrier (Eq. 6.13); prints ``U_c1`` and ``U_c2``
  (Fig. 6.4). With ``--amplitudes A:B:N``: maps instead, over (speed, pressure) at each
  amplitude when both are ranges ``A:B:N``, over (amplitude, pressure or speed) when one is.
* ``excite MODEL --speed W --pressure P --frequencies F1,F2 --bracket A:B``: the actual kHz
  excitation in the time domain; the critical amplitude per frequency beside the averaged one.
* ``damping MODEL --damping 2,2.5 --speed A:B:N --pressure A:B:M``: maps overlaid
  (Fig. 6.9), the groan area II + III inside the envelope and the critical speeds at
  ``--critical-at`` bar (Fig. 6.11).
* ``sweep MODEL --vary KEY=V1,V2 ... --speed A:B:N --pressure A:B:M``: design variants
  ranked by the groan area (table, tornado picture).

Registered in ``creepgroan.cli.main.COMMANDS`` as
``"countermeasure": "creepgroan.cli.countermeasure"``.
"""

from __future__ import annotations

import argparse
import os
import sys

from creepgroan.cli._common import number
from creepgroan.errors import ParameterError


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a model-file value (repeatable)",
    )
    p.add_argument("--out", metavar="FILE.nc", help="write the result as NetCDF")
    p.add_argument("--plot", metavar="FILE.png", help="write the picture")


def _map_grid_args(p: argparse.ArgumentParser, *, scalar: bool) -> None:
    what = "A:B:N or a number" if scalar else "A:B:N"
    p.add_argument("--speed", metavar=what, required=True, help="motor speeds [rad/s]")
    load = p.add_mutually_exclusive_group(required=True)
    load.add_argument("--pressure", metavar=what, help="brake pressures [bar]")
    load.add_argument("--normal-force", metavar=what, help="normal forces [N]")


def _envelope_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--envelope-speed", metavar="A:B", help="operating envelope: speeds [rad/s] (the grid's)"
    )
    p.add_argument(
        "--envelope-load",
        metavar="A:B",
        help="operating envelope: pressures [bar] or forces [N] (the grid's)",
    )
    p.add_argument(
        "--envelope",
        metavar="W,P;W,P;...",
        help="operating envelope as a polygon of (speed, load) corners (instead of a rectangle)",
    )
    p.add_argument("--workers", metavar="K", help="local worker processes per map (all cores)")
    p.add_argument("--exhaustive", action="store_true", help="full cycle search at every map cell")


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "countermeasure",
        help="countermeasures: dither (active pad), shaft damping, design sweeps",
        description=(
            "Countermeasures against creep groan (thesis 6.1, 6.2): the averaged active pad "
            "or carrier (voltage ramps, maps), the actual kHz excitation in the time domain, "
            "shaft damping (maps overlaid, groan area, critical speeds) and sweeps of any "
            "model parameter ranked by the area of regions II + III in an operating envelope."
        ),
    )
    measures = p.add_subparsers(dest="measure", metavar="MEASURE", parser_class=type(p))
    measures.required = True

    d = measures.add_parser(
        "dither",
        help="active pad/carrier: voltage ramp with U_c1, U_c2 (or maps with --amplitudes)",
        description=(
            "Averaged dither: mu_s = mu_s0 (1 - alpha) out of plane (Eq. 6.7) or "
            "|J0(beta)| mu_s0 in plane (Eq. 6.13), alpha or beta = gain x U_p. Without "
            "--amplitudes: the voltage goes 0 -> --max-voltage -> 0 at the held speed and "
            "pressure and U_c1 (groan stops on the way up) and U_c2 (restarts on the way "
            "down) are detected. With --amplitudes A:B:N: maps over (speed, pressure) at each "
            "amplitude if both are ranges, over (amplitude, the ranged one) otherwise."
        ),
    )
    _common(d)
    _map_grid_args(d, scalar=True)
    d.add_argument(
        "--direction", default="out-of-plane", help="out-of-plane (active pad) or in-plane"
    )
    d.add_argument("--gain", metavar="G", default="1e-3", help="amplitude per volt [1/V] (1e-3)")
    d.add_argument("--frequency", metavar="HZ", default="20000", help="excitation [Hz] (20000)")
    d.add_argument(
        "--max-voltage", metavar="U", help="top of the ramp [V] (default 1.5 x averaged U_c1)"
    )
    d.add_argument("--ramp-time", metavar="T", default="30", help="time per leg [s] (30)")
    d.add_argument("--hold", metavar="T", default="0", help="time at the top [s] (0)")
    d.add_argument("--steps", metavar="K", default="200", help="staircase steps per leg (200)")
    d.add_argument("--disturbance", metavar="X", default="1e-3", help="load ripple RMS (1e-3)")
    d.add_argument("--seed", metavar="K", default="0", help="seed of the load ripple (0)")
    d.add_argument("--amplitudes", metavar="A:B:N", help="maps at these alpha or beta values")
    d.add_argument("--workers", metavar="K", help="worker processes per (speed, pressure) map")
    d.set_defaults(run=run_dither)

    e = measures.add_parser(
        "excite",
        help="the actual kHz excitation in the time domain vs the averaged model",
        description=(
            "Simulate the brake with the actual high-frequency excitation (out of plane: "
            "N (1 + a_n sin 2 pi f t); in plane: contact displacement b sin 2 pi f t) and "
            "bisect the amplitude above which the groan started from stick dies out, at each "
            "frequency; print it beside the averaged model's critical amplitude."
        ),
    )
    _common(e)
    e.add_argument("--speed", metavar="W", required=True, help="motor speed [rad/s]")
    load = e.add_mutually_exclusive_group(required=True)
    load.add_argument("--pressure", metavar="P", help="brake pressure [bar]")
    load.add_argument("--normal-force", metavar="N", help="normal force [N]")
    e.add_argument("--direction", default="out-of-plane", help="out-of-plane or in-plane")
    e.add_argument("--frequencies", metavar="F1,F2,...", required=True, help="[Hz]")
    e.add_argument(
        "--bracket",
        metavar="A:B",
        required=True,
        help="amplitudes searched: a_n [-] out of plane, b [m] in plane",
    )
    e.add_argument("--iterations", metavar="K", default="6", help="bisection steps (6)")
    e.add_argument("--duration", metavar="T", default="1.5", help="each run [s] (1.5)")
    e.add_argument(
        "--corrugation-length", metavar="A", help="in plane: corrugation a [m] for Eq. 6.13"
    )
    e.set_defaults(run=run_excite)

    m = measures.add_parser(
        "damping",
        help="shaft damping: maps overlaid, groan area, critical speeds (Fig. 6.9, 6.11)",
        description=(
            "Maps of creep groan for several shaft dampings on one grid (the first is the "
            "baseline), the area of regions II + III inside the operating envelope and its "
            "change, and the critical speeds Omega_c23, Omega_c12 at --critical-at."
        ),
    )
    _common(m)
    _map_grid_args(m, scalar=False)
    m.add_argument(
        "--damping", metavar="D1,D2,...", default="2,2.5", help="shaft dampings [N m s] (2,2.5)"
    )
    m.add_argument(
        "--critical-at",
        metavar="P",
        default="8",
        help="pressure [bar] (force [N] for a force grid) of the critical speeds (8); 'none'",
    )
    _envelope_args(m)
    m.set_defaults(run=run_damping)

    s = measures.add_parser(
        "sweep",
        help="rank design variants by the groan area (table, tornado picture)",
        description=(
            "Change one model parameter at a time (model-file keys as in --set, and "
            "friction.mu_difference = mu_s - mu_d), compute each variant's map and rank the "
            "variants by the area of regions II + III inside the operating envelope."
        ),
    )
    _common(s)
    _map_grid_args(s, scalar=False)
    s.add_argument(
        "--vary",
        metavar="KEY=V1,V2,...",
        action="append",
        required=True,
        help="a parameter and its values (repeatable), e.g. shaft.damping=1.5,2.5",
    )
    _envelope_args(s)
    s.set_defaults(run=run_sweep)
    return p


# ---------------------------------------------------------------------------------------------
# argument helpers


def _range_or_number(option: str, text: str) -> tuple[float, float, int]:
    from creepgroan.cli.map import parse_range

    if ":" in text:
        return parse_range(option, text)
    x = number(option, text, nonnegative=True)
    return x, x, 1


def _values(r: tuple[float, float, int]) -> tuple[float, ...]:
    import numpy as np

    return tuple(np.linspace(*r)) if r[2] > 1 else (r[0],)


def _pair(option: str, text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise ParameterError(option, f"expected A:B, got {text!r}")
    a = number(option, parts[0], nonnegative=True)
    b = number(option, parts[1], nonnegative=True)
    if not b > a:
        raise ParameterError(option, f"needs A < B, got {text!r}")
    return a, b


def _list(option: str, text: str, **kw) -> list[float]:
    parts = [t for t in text.split(",") if t.strip()]
    if not parts:
        raise ParameterError(option, f"expected comma-separated numbers, got {text!r}")
    return [number(option, t.strip(), **kw) for t in parts]


def _workers(text: str | None) -> int | None:
    return None if text is None else int(number("--workers", text, positive=True))


def _check_outputs(args) -> None:
    from creepgroan.cli.ramp import _check_plot_path
    from creepgroan.io.netcdf import check_writable

    if args.out:
        check_writable(args.out, "--out")
        if not args.out.lower().endswith(".nc"):
            raise ParameterError("--out", f"expected a .nc file name, got {args.out!r}")
    if args.plot:
        _check_plot_path(args.plot)


def _write(args, ds, make_figure) -> None:
    """PNG to a temporary file, NetCDF atomically, then the PNG renamed into place."""
    from pathlib import Path

    from creepgroan.cli.ramp import _render
    from creepgroan.io.netcdf import write_netcdf

    tmp_png = None
    try:
        if args.plot:
            tmp_png = _render(make_figure(), Path(args.plot))
        if args.out:
            write_netcdf(ds, args.out)
        if tmp_png is not None:
            os.replace(tmp_png, args.plot)
            tmp_png = None
    finally:
        if tmp_png is not None and os.path.exists(tmp_png):
            os.unlink(tmp_png)


def _grid(args, *, allow_scalar: bool):
    from creepgroan.analysis.maps import MapGrid

    speed = _range_or_number("--speed", args.speed)
    if args.pressure is not None:
        kind, load = "pressure", _range_or_number("--pressure", args.pressure)
    else:
        kind, load = "normal_force", _range_or_number("--normal-force", args.normal_force)
    if not allow_scalar and (speed[2] < 2 or load[2] < 2):
        raise ParameterError(
            "--speed" if speed[2] < 2 else f"--{kind.replace('_', '-')}",
            "a map needs a range A:B:N with N >= 2",
        )
    if speed[0] <= 0:
        raise ParameterError("--speed", "speeds must be > 0 rad/s")
    return speed, kind, load, MapGrid


def _envelope(args, kind: str, speeds, loads):
    from creepgroan.countermeasures.design import Envelope

    if args.envelope is not None:
        if args.envelope_speed is not None or args.envelope_load is not None:
            raise ParameterError(
                "--envelope", "give a polygon or --envelope-speed/--envelope-load, not both"
            )
        corners = []
        for item in args.envelope.split(";"):
            xy = item.split(",")
            if len(xy) != 2:
                raise ParameterError(
                    "--envelope", f"expected W,P;W,P;... corners, got {args.envelope!r}"
                )
            corners.append(
                (
                    number("--envelope", xy[0], nonnegative=True),
                    number("--envelope", xy[1], nonnegative=True),
                )
            )
        env = Envelope(tuple(corners), kind)
    else:
        ws = _pair("--envelope-speed", args.envelope_speed) or (speeds[0], speeds[-1])
        ps = _pair("--envelope-load", args.envelope_load) or (loads[0], loads[-1])
        env = Envelope.rectangle(ws, **{kind: ps})
    w_lo, w_hi, p_lo, p_hi = env.bounds
    eps = 1e-9
    if (
        w_lo < speeds[0] - eps
        or w_hi > speeds[-1] + eps
        or p_lo < loads[0] - eps
        or (p_hi > loads[-1] + eps)
    ):
        raise ParameterError("--envelope", "the operating envelope must lie inside the map grid")
    return env


# ---------------------------------------------------------------------------------------------
# subcommands


def run_dither(args) -> int:
    import math

    from creepgroan.countermeasures.dither import (
        DIRECTIONS,
        ActivePad,
        amplitude_map,
        critical_amplitudes,
        dither_maps,
        voltage_ramp,
    )
    from creepgroan.io.presets import resolve_model

    if args.direction not in DIRECTIONS:
        raise ParameterError(
            "--direction", f"unknown {args.direction!r}; allowed: {', '.join(DIRECTIONS)}"
        )
    gain = number("--gain", args.gain, positive=True)
    frequency = number("--frequency", args.frequency, positive=True)
    pad = ActivePad(args.direction, gain, frequency)
    speed, kind, load, map_grid = _grid(args, allow_scalar=True)
    workers = _workers(args.workers)
    if args.amplitudes is not None:
        from creepgroan.cli.map import parse_range

        amps = parse_range("--amplitudes", args.amplitudes)
        if args.direction == "out-of-plane" and amps[1] > 1:
            raise ParameterError("--amplitudes", "alpha lies in [0, 1] (Eq. 6.7)")
        _check_outputs(args)
        model = resolve_model(args.model, args.set)
        if kind == "pressure" and model.pressure_area is None:
            raise ParameterError("--pressure", "the model has no [brake] pressure_area")
        amplitudes = _values(amps)
        if speed[2] > 1 and load[2] > 1:
            grid = map_grid(_values(speed), _values(load), kind)
            ds = dither_maps(model, grid, amplitudes, pad=pad, workers=workers)
            from creepgroan.plot.countermeasures import plot_dither_maps

            _write(args, ds, lambda: plot_dither_maps(ds))
            for a in amplitudes:
                sel = ds.sel(dither_amplitude=a)
                counts = {k: int((sel.region.values == k).sum()) for k in (1, 2, 3, 4)}
                print(
                    f"{pad.symbol} = {a:.4g} ({pad.voltage(a):.4g} V): "
                    f"I {counts[1]}, II {counts[2]}, III {counts[3]}, 4 {counts[4]} cells"
                )
            return 0
        if len(amplitudes) < 2:
            raise ParameterError("--amplitudes", "an amplitude map needs N >= 2")
        if speed[2] == 1 and load[2] == 1:
            raise ParameterError(
                "--amplitudes", "give --speed or the load as a range A:B:N for the second axis"
            )
        by_speed = speed[2] > 1
        kw = {
            "speed": list(_values(speed)) if by_speed else speed[0],
            kind: load[0] if by_speed else list(_values(load)),
        }
        ds = amplitude_map(model, amplitudes, pad=pad, **kw)
        from creepgroan.plot.countermeasures import plot_amplitude_map

        _write(args, ds, lambda: plot_amplitude_map(ds))
        axis = "speed" if speed[2] > 1 else kind
        for v, a12, a23 in zip(
            ds[axis].values, ds["amplitude_c12"].values, ds["amplitude_c23"].values, strict=True
        ):
            print(
                f"{axis} {v:.4g}: {pad.symbol}_c12 = {a12:.4g} (U_c1 {pad.voltage(a12):.4g} V), "
                f"{pad.symbol}_c23 = {a23:.4g} (U_c2 {pad.voltage(a23):.4g} V)"
            )
        return 0

    # voltage ramp
    if speed[2] != 1 or load[2] != 1:
        raise ParameterError(
            "--speed" if speed[2] != 1 else f"--{kind.replace('_', '-')}",
            "a voltage ramp holds one operating point: give numbers (ranges need --amplitudes)",
        )
    ramp_time = number("--ramp-time", args.ramp_time, positive=True)
    hold = number("--hold", args.hold, nonnegative=True)
    steps = number("--steps", args.steps, positive=True)
    if steps != int(steps) or steps < 10:
        raise ParameterError("--steps", f"must be an integer >= 10, got {args.steps!r}")
    disturbance = number("--disturbance", args.disturbance, nonnegative=True)
    if disturbance >= 0.1:
        raise ParameterError("--disturbance", f"must lie in [0, 0.1), got {args.disturbance!r}")
    try:
        seed = int(args.seed)
    except ValueError:
        raise ParameterError("--seed", f"expected an integer, got {args.seed!r}") from None
    u_max = None
    if args.max_voltage is not None:
        u_max = number("--max-voltage", args.max_voltage, positive=True)
        if args.direction == "out-of-plane" and gain * u_max > 1:
            raise ParameterError(
                "--max-voltage", f"gain x U = {gain * u_max:g} > 1: alpha lies in [0, 1]"
            )
    _check_outputs(args)
    model = resolve_model(args.model, args.set)
    if kind == "pressure" and model.pressure_area is None:
        raise ParameterError("--pressure", "the model has no [brake] pressure_area")
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"voltage ramps need a smooth law, {model.friction.name!r} is set-valued "
            "(--set model.friction=bristle)",
        )
    op = {"speed": speed[0], kind: load[0]}
    predicted = critical_amplitudes(model, direction=args.direction, **op)
    if u_max is None:
        u1, _ = predicted.voltages(pad)
        if not math.isfinite(u1):
            raise ParameterError(
                "--max-voltage",
                "the averaged model shows no critical voltage at this operating point (it does "
                "not groan without dither); give --max-voltage",
            )
        u_max = 1.5 * u1
        if args.direction == "out-of-plane":
            u_max = min(u_max, 1.0 / gain)
    bar = _Progress() if 2 * ramp_time + hold >= 5 else None
    try:
        result = voltage_ramp(
            model,
            pad,
            u_max,
            ramp_time,
            hold=hold,
            steps=int(steps),
            disturbance=disturbance,
            seed=seed,
            predict=False,
            progress=bar,
            **op,
        )
    finally:
        if bar is not None:
            bar.close()
    import dataclasses

    result = dataclasses.replace(result, predicted=predicted)
    _write(args, result.to_dataset(), result.plot)
    for line in result.lines():
        print(line)
    return 0


def run_excite(args) -> int:
    import math

    from creepgroan.countermeasures.dither import DIRECTIONS, excitation_study
    from creepgroan.io.presets import resolve_model

    if args.direction not in DIRECTIONS:
        raise ParameterError(
            "--direction", f"unknown {args.direction!r}; allowed: {', '.join(DIRECTIONS)}"
        )
    speed = number("--speed", args.speed, positive=True)
    if args.pressure is not None:
        load = {"pressure": number("--pressure", args.pressure, nonnegative=True)}
    else:
        load = {"normal_force": number("--normal-force", args.normal_force, nonnegative=True)}
    freqs = _list("--frequencies", args.frequencies, positive=True)
    lo, hi = _pair("--bracket", args.bracket)
    if args.direction == "out-of-plane" and hi >= 1:
        raise ParameterError("--bracket", "the relative normal-force amplitude must stay < 1")
    iterations = number("--iterations", args.iterations, nonnegative=True)
    if iterations != int(iterations) or iterations > 30:
        raise ParameterError("--iterations", "must be an integer in [0, 30]")
    duration = number("--duration", args.duration, positive=True)
    if duration <= 0.4:
        raise ParameterError("--duration", "must be > 0.4 s (the last 0.3 s are observed)")
    corrugation = None
    if args.corrugation_length is not None:
        corrugation = number("--corrugation-length", args.corrugation_length, positive=True)
    _check_outputs(args)
    model = resolve_model(args.model, args.set)
    if "pressure" in load and model.pressure_area is None:
        raise ParameterError("--pressure", "the model has no [brake] pressure_area")
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"the time domain needs a smooth law, {model.friction.name!r} is set-valued",
        )
    ds = excitation_study(
        model,
        args.direction,
        freqs,
        (lo, hi),
        speed=speed,
        corrugation_length=corrugation,
        iterations=int(iterations),
        duration=duration,
        **load,
    )
    from creepgroan.plot.countermeasures import plot_excitation_study

    _write(args, ds, lambda: plot_excitation_study(ds))
    unit = "" if args.direction == "out-of-plane" else " m"
    for f, a, b_lo, b_hi in zip(
        ds["frequency"].values,
        ds["critical_amplitude"].values,
        ds["bracket_low"].values,
        ds["bracket_high"].values,
        strict=True,
    ):
        if math.isnan(a):
            text = f"groan persists up to {b_hi:.4g}{unit}"
        elif a == 0:
            text = f"no groan even at {b_lo:.4g}{unit}"
        else:
            text = f"groan dies out above {a:.4g}{unit} (bracket {b_lo:.4g}..{b_hi:.4g})"
        print(f"f = {f:g} Hz: {text}")
    a12 = float(ds["averaged_amplitude_c12"])
    sym = "alpha" if args.direction == "out-of-plane" else "beta"
    print(f"averaged model: {sym}_c12 = {a12:.4g} (Eq. {'6.7' if sym == 'alpha' else '6.13'})")
    return 0


def _maps_setup(args):
    from creepgroan.analysis.limit_cycle import CycleSettings
    from creepgroan.analysis.maps import MapOptions
    from creepgroan.io.presets import resolve_model

    speed, kind, load, map_grid = _grid(args, allow_scalar=False)
    grid = map_grid(_values(speed), _values(load), kind)
    env = _envelope(args, kind, grid.speeds, grid.loads)
    workers = _workers(args.workers)
    options = MapOptions(exhaustive=args.exhaustive, cycle=CycleSettings())
    return grid, env, workers, options, resolve_model


def run_damping(args) -> int:
    import math

    from creepgroan.countermeasures.design import damping_study

    dampings = _list("--damping", args.damping, nonnegative=True)
    if len(set(dampings)) != len(dampings):
        raise ParameterError("--damping", "the damping values must differ")
    critical = None
    if args.critical_at.strip().lower() != "none":
        critical = number("--critical-at", args.critical_at, positive=True)
    grid, env, workers, options, resolve_model = _maps_setup(args)
    _check_outputs(args)
    model = resolve_model(args.model, args.set)
    if grid.load_kind == "pressure" and model.pressure_area is None:
        raise ParameterError("--pressure", "the model has no [brake] pressure_area")
    from creepgroan.countermeasures.design import variant

    for d in dampings:  # validate every variant before the maps
        variant(model, "shaft.damping", d)
    ds = damping_study(
        model,
        grid,
        env,
        dampings,
        options=options,
        workers=workers,
        critical_pressure=critical,
    )
    from creepgroan.plot.countermeasures import plot_variant_maps

    _write(args, ds, lambda: plot_variant_maps(ds))
    unit = ds["groan_area"].attrs["units"]
    for k, label in enumerate(ds["variant"].values):
        sel = ds.isel(variant=k)
        rel = float(sel["relative_change"])
        line = (
            f"{label}: groan area II + III {float(sel['groan_area']):.4g} {unit} "
            f"({100 * float(sel['groan_fraction']):.1f} % of the envelope"
            + ("" if k == 0 or math.isnan(rel) else f", {100 * rel:+.1f} %")
            + ")"
        )
        if critical is not None:
            u = ds.attrs["critical_load_units"]
            line += (
                f"; at {critical:g} {u}: Omega_c23 {float(sel['omega_c23']):.4g} rad/s, "
                f"Omega_c12 {float(sel['omega_c12']):.4g} rad/s"
            )
        print(line)
    return 0


def run_sweep(args) -> int:
    from creepgroan.countermeasures.design import parameter_sweep, sweep_table, variant

    parameters: dict[str, list[float]] = {}
    for item in args.vary:
        if "=" not in item:
            raise ParameterError("--vary", f"expected KEY=V1,V2,..., got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key or "." not in key:
            raise ParameterError("--vary", f"expected section.key=values, got {item!r}")
        if key in parameters:
            raise ParameterError("--vary", f"{key} is given twice")
        parameters[key] = _list(f"--vary {key}", text)
    grid, env, workers, options, resolve_model = _maps_setup(args)
    _check_outputs(args)
    model = resolve_model(args.model, args.set)
    if grid.load_kind == "pressure" and model.pressure_area is None:
        raise ParameterError("--pressure", "the model has no [brake] pressure_area")
    for key, values in parameters.items():  # every variant valid before any map
        for v in values:
            try:
                variant(model, key, v)
            except ParameterError as exc:
                raise ParameterError(f"--vary {key}={v:g}", exc.what) from None
    ds = parameter_sweep(model, parameters, grid, env, options=options, workers=workers)
    from creepgroan.plot.countermeasures import plot_tornado

    _write(args, ds, lambda: plot_tornado(ds))
    for line in sweep_table(ds):
        print(line)
    return 0


class _Progress:
    """A tqdm bar on stderr fed with the fraction done."""

    def __init__(self) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=1000,
            desc="voltage ramp",
            unit="‰",
            file=sys.stderr,
            leave=False,
            disable=None if os.environ.get("CI") is None else True,
        )
        self._done = 0

    def __call__(self, fraction: float) -> None:
        n = int(fraction * 1000)
        self._bar.update(n - self._done)
        self._done = n

    def close(self) -> None:
        self._bar.close()
