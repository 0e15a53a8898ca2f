"""Critical points of the calibrated rig presets next to the thesis' measurements.

Prints the Markdown table of ``docs/map.md``. Run:
``python examples/thesis_comparison.py``
"""

from __future__ import annotations

import creepgroan as cg
from creepgroan.analysis.limit_cycle import cycle_boundary
from creepgroan.analysis.stability import critical_normal_force, critical_speed

BAR = 1e5


def rows():
    ideal = cg.load_preset("idealized-brake")
    damped = cg.load_preset("idealized-brake", ["shaft.damping=2.5"])
    real = cg.load_preset("real-brake")

    def p_c23(model, speed):
        return critical_normal_force(model, speed) / (BAR * model.pressure_area)

    def w_c23(model, pressure):
        return critical_speed(model, float(model.pressure_to_force(pressure)), 0.05, 2.0)

    yield ("idealized, d = 2", "p_c23 at 0.2 rad/s [bar]", 2.9, p_c23(ideal, 0.2), "calibration")
    yield (
        "idealized, d = 2",
        "p_c12 at 0.2 rad/s [bar]",
        2.3,
        cycle_boundary(ideal, (1.0, 2.9), speed=0.2),
        "",
    )
    yield ("idealized, d = 2", "Omega_c23 at 8 bar [rad/s]", 0.42, w_c23(ideal, 8.0), "")
    yield (
        "idealized, d = 2",
        "Omega_c12 at 8 bar [rad/s]",
        0.62,
        cycle_boundary(ideal, (0.3, 1.0), pressure=8.0),
        "",
    )
    yield ("idealized, d = 2.5", "Omega_c23 at 8 bar [rad/s]", 0.35, w_c23(damped, 8.0), "6.2")
    yield (
        "idealized, d = 2.5",
        "Omega_c12 at 8 bar [rad/s]",
        float("nan"),
        cycle_boundary(damped, (0.3, 1.0), pressure=8.0),
        "not measured",
    )
    yield ("real brake", "p_c23 at 0.31 rad/s [bar]", 2.0, p_c23(real, 0.31), "calibration")
    yield (
        "real brake",
        "p_c12 at 0.31 rad/s [bar]",
        1.2,
        cycle_boundary(real, (0.3, 2.0), speed=0.31),
        "",
    )


def main() -> None:
    print("| rig | critical point | measured | model | difference | note |")
    print("|---|---|---|---|---|---|")
    for rig, what, measured, model, note in rows():
        diff = "" if measured != measured else f"{(model - measured) / measured:+.0%}"
        meas = "-" if measured != measured else f"{measured:g}"
        print(f"| {rig} | {what} | {meas} | {model:.3g} | {diff} | {note} |")


if __name__ == "__main__":
    main()
