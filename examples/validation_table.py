"""The table of measured versus predicted numbers: writes docs/validation.md.

    python examples/validation_table.py [--check]

Every number the thesis measured on its two rigs that the model can predict: the critical
points of the map (thesis 4.2, 5.4, 6.2), the stick-slip frequency at the rigs' operating
points (2.1, 2.2), the regions of the operating points of chapter 6, and the trends of the
stick-slip frequency with pressure and speed (Figs. 4.14/4.15, 5.14/5.15). Each preset's
column says whether the number was used to fit it. ``--check`` compares with the committed
file instead of writing it (exit 1 when they differ); ``tests/test_validation.py`` runs it.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

import creepgroan as cg
from creepgroan.analysis.limit_cycle import classify, find_stick_slip_cycle
from creepgroan.identify.calibration import predict_points
from creepgroan.io.calibration_points import read_calibration_points

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "validation.md"
DATA = ROOT / "examples" / "data"

RIGS = {
    "idealized": {
        "points": "idealized-brake-points.csv",
        "presets": ("idealized-brake", "idealized-brake-calibrated"),
        "fitted": {"idealized-brake": {"p_c23 at 0.2 rad/s"}},
        "frequency": (0.2, 9.0, 36.25, "2.1, Fig. 2.7: 36.25 Hz at 0.2 rad/s, 9 bar"),
        "regions": [
            (0.2, 6.0, "III", "6.1, Fig. 6.4: groan without excitation at 0.2 rad/s, 6 bar"),
            (0.3, 10.0, "III", "6.1, Fig. 6.6: groan without excitation at 0.3 rad/s, 10 bar"),
        ],
        "pressure_trend": (0.2, (3.0, 4.0, 5.0), "4.2, Fig. 4.14 (b): falls with pressure"),
        "speed_trend": (8.0, (0.1, 0.2, 0.3), "4.2, Fig. 4.15 (b): rises with speed"),
    },
    "real": {
        "points": "real-brake-points.csv",
        "presets": ("real-brake", "real-brake-calibrated"),
        "fitted": {"real-brake": {"p_c23 at 0.31 rad/s"}},
        "frequency": (0.31, 8.0, 30.0, "2.2, Fig. 2.13; 5.4, Fig. 5.8: 30 Hz at 0.31 rad/s, 8 bar"),
        "regions": [
            (0.2, 6.0, "III", "6.1, Fig. 6.7: groan without excitation at 0.2 rad/s, 6 bar"),
        ],
        "pressure_trend": (0.31, (3.0, 4.0, 5.0), "5.4, Fig. 5.14 (b): falls with pressure"),
        "speed_trend": (8.0, (0.1, 0.2, 0.3), "5.4, Fig. 5.15 (b): rises with speed"),
    },
}


def _fitted_on(preset: str, model, rig: dict) -> set[str]:
    if model.calibration:
        out = set()
        for p in model.calibration.get("points", []):
            cond = (
                f"at {p['speed']:g} rad/s"
                if p["ramp"] != "speed"
                else f"at {p.get('pressure', p.get('normal_force')):g} "
                + ("bar" if "pressure" in p else "N")
            )
            if p.get("set"):
                cond += " (" + ", ".join(p["set"]) + ")"
            out.add(f"{p['quantity']} {cond}")
        return out
    return rig["fitted"].get(preset, set())


def _loo(model, name: str) -> float:
    for p in (model.calibration or {}).get("points", []):
        cond = name.split(" ", 1)[1]
        if name.startswith(p["quantity"]) and (
            f"{p['speed']:g} rad/s" in cond or f"{p.get('pressure', -1):g} bar" in cond
        ):
            if bool(p.get("set")) == ("(" in name):
                value = p.get("loo_model")
                return float(value) if isinstance(value, float) else math.nan
    return math.nan


def _pct(model_value: float, measured: float) -> str:
    if not math.isfinite(model_value):
        return "none"
    pct = 100 * (model_value - measured) / measured
    return f"{pct if abs(pct) >= 0.5 else 0.0:+.0f} %"


def rows_for(rig_name: str) -> list[str]:
    rig = RIGS[rig_name]
    presets = rig["presets"]
    models = {p: cg.load_preset(p) for p in presets}
    points = read_calibration_points(DATA / rig["points"])
    head = "| quantity | measured | thesis | " + " | ".join(f"`{p}`" for p in presets) + " |"
    lines = [head, "|---|---|---|" + "---|" * len(presets)]
    preds = {p: predict_points(m, points) for p, m in models.items()}
    for i, pt in enumerate(points):
        cells = []
        for p, m in models.items():
            y = preds[p][i]
            fitted = pt.name in _fitted_on(p, m, rig)
            cell = f"{y:.3g} ({_pct(y, pt.measured)})"
            if fitted:
                loo = _loo(m, pt.name)
                cell += (
                    f", fitted; left out: {loo:.3g} ({_pct(loo, pt.measured)})"
                    if math.isfinite(loo)
                    else ", fitted"
                )
            cells.append(cell)
        lines.append(
            f"| {pt.quantity} {pt.condition} | {pt.measured:g} {pt.unit} | {pt.source} | "
            + " | ".join(cells)
            + " |"
        )
    w, p, f_meas, src = rig["frequency"]
    cells = []
    for m in models.values():
        c = find_stick_slip_cycle(m, speed=w, pressure=p)
        cells.append(f"{c.frequency:.4g} Hz ({_pct(c.frequency, f_meas)})" if c.exists else "none")
    lines.append(
        f"| stick-slip frequency at {w:g} rad/s, {p:g} bar | {f_meas:g} Hz | {src} | "
        + " | ".join(cells)
        + " |"
    )
    for w, p, region, src in rig["regions"]:
        cells = [classify(m, speed=w, pressure=p).name for m in models.values()]
        cells = [f"{c} ({'agrees' if c == region else 'differs'})" for c in cells]
        lines.append(
            f"| region at {w:g} rad/s, {p:g} bar | {region} | {src} | " + " | ".join(cells) + " |"
        )
    w, pressures, src = rig["pressure_trend"]
    cells = []
    for m in models.values():
        f = [find_stick_slip_cycle(m, speed=w, pressure=q).frequency for q in pressures]
        cells.append(_trend(f, "Hz", falls=True))
    lines.append(
        f"| frequency over {', '.join(f'{q:g}' for q in pressures)} bar at {w:g} rad/s "
        f"| falls | {src} | " + " | ".join(cells) + " |"
    )
    p, speeds, src = rig["speed_trend"]
    cells = []
    for m in models.values():
        f = [find_stick_slip_cycle(m, speed=q, pressure=p).frequency for q in speeds]
        shaft = m.structure.shaft
        f_n = shaft.natural_frequency / (2 * np.pi)
        cells.append(_trend(f, "Hz", falls=False) + f"; shaft {f_n:.3g} Hz")
    lines.append(
        f"| frequency over {', '.join(f'{q:g}' for q in speeds)} rad/s at {p:g} bar "
        f"| rises | {src} | " + " | ".join(cells) + " |"
    )
    return lines


def _trend(values, unit: str, falls: bool) -> str:
    v = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(v)):
        return "no cycle at every point"
    d = np.diff(v)
    word = "falls" if np.all(d < 0) else ("rises" if np.all(d > 0) else "not monotone")
    ok = (word == "falls") == falls and word != "not monotone"
    text = " -> ".join(f"{x:.4g}" for x in v)
    return f"{text} {unit}: {word} ({'agrees' if ok else 'differs'})"


HEADER = """# Validation: measured numbers of the thesis against the model

Generated by `examples/validation_table.py`; `tests/test_validation.py` regenerates it and
fails when it differs, so the table cannot go stale. Do not edit by hand.

Each row is a number measured on one of the thesis' two rigs that the model can predict.
The columns are the presets: the one-point preset (its pressure area fitted on `p_c23`
alone, `docs/calibration.md`) and the calibrated one (fitted on all the rig's critical
points of `examples/data/`). "fitted" marks a number the preset was fitted on: for those the
honest figure is the leave-one-out prediction ("left out": refitted without that point, then
predicted), where the calibration could do one. Critical points are the model's boundaries
at the measured held coordinate; the frequency is that of the stick-slip cycle from stick.

"""


def build() -> str:
    parts = [HEADER]
    for rig, title in (("idealized", "Idealized brake rig"), ("real", "Real brake rig")):
        parts.append(f"## {title}\n\n" + "\n".join(rows_for(rig)) + "\n\n")
    parts.append(NOTES)
    return "".join(parts)


NOTES = """## Reading the table

* The stick-slip frequency trends are from the cycle of the model at the listed points
  (region II or III). Where the model disagrees with a measured trend the table says
  "differs"; the reason is discussed in `docs/calibration.md` (frequency trends).
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    text = build()
    if args.check:
        if not OUT.is_file() or OUT.read_text(encoding="utf-8") != text:
            print(f"{OUT} is stale: run python examples/validation_table.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
