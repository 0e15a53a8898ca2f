"""The thesis' figures reproduced with creepgroan , as PNGs.

Run ``python examples/gallery.py [OUTDIR]`` (default ``out/gallery``); about a minute or
two on two cores. Each picture is made through the public API; the file names say which
thesis figure it corresponds to. The "measurements" of chapter 4/5 are synthetic here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import creepgroan as cg
from creepgroan.analysis import (
    MapGrid,
    basin_boundary,
    bifurcation,
    creep_groan_map,
    ramp_experiment,
)
from creepgroan.analysis.averaging import SlipOscillator, averaging_sweep
from creepgroan.analysis.continuation import continuation
from creepgroan.friction import Bristle, Coulomb
from creepgroan.plot.averaging import plot_analytic_boundary, plot_slip_amplitude_orders
from creepgroan.plot.basin import plot_basin
from creepgroan.plot.bifurcation import plot_bifurcation
from creepgroan.plot.continuation import plot_bifurcation_with_branch
from creepgroan.plot.friction import plot_friction_curves
from creepgroan.plot.maps import plot_map
from creepgroan.plot.simulation import plot_phase_portrait, plot_time_histories


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    def save(fig, name):
        path = out / name
        fig.savefig(path, dpi=130)
        print(path)

    # Fig. 3.2 / 3.7: Coulomb stick-slip cycle (Table 3.1, 2-DOF)
    t31 = cg.load_preset("table-3.1-coulomb")
    ds = cg.simulate(t31, 12.0, sample_rate=2000)
    save(plot_phase_portrait(ds), "fig-3.7-coulomb-cycle.png")
    save(plot_time_histories(ds), "fig-3.8-3.9-coulomb-signals.png")

    # Fig. 3.5: basin boundary of region II (1-DOF Coulomb)
    save(plot_basin(basin_boundary(t31.replace(structure=cg.models.OneDof(t31.structure.shaft)))),
         "fig-3.5-basin-boundary.png")  # fmt: skip

    # Fig. 3.12: friction curves alpha = 1 and 2
    ideal = cg.load_preset("idealized-brake")
    law1 = ideal.friction
    law2 = Bristle(**{**law1.to_dict(), "stribeck_exponent": 2.0})
    coul = Coulomb(law1.mu_static, law1.mu_dynamic)
    save(
        plot_friction_curves(
            {"bristle alpha = 1": law1, "bristle alpha = 2": law2, "Coulomb": coul}, 1000.0, 0.15
        ),
        "fig-3.12-friction-curves.png",
    )

    # Fig. 3.13: bifurcation along speed, alpha = 1 and alpha = 2
    for alpha in (1, 2):
        model = cg.load_preset("idealized-brake", [f"friction.stribeck_exponent={alpha}"])
        bif = bifurcation(model, speeds=np.geomspace(0.005, 1.2, 48), pressures=8.0)
        save(plot_bifurcation(bif), f"fig-3.13-bifurcation-alpha{alpha}.png")
        if alpha == 1:
            # the same with the continued branch: the unstable cycle from the Hopf point
            # to the fold, where it meets the stable stick-slip cycle (the I/II boundary)
            branch = continuation(model, "speed", 0.005, 1.2, pressure=8.0)
            save(plot_bifurcation_with_branch(bif, branch), "fig-3.13-continuation-alpha1.png")
            save(branch.plot(), "continuation-speed-branch.png")

    # Fig. 3.14 / 3.23 / 4.9: maps of creep groan (1-DOF and 2-DOF)
    grid = MapGrid.linspace((0.05, 1.0, 48), (0.0, 12.0, 48), "pressure")
    map2 = creep_groan_map(ideal, grid)
    save(plot_map(map2), "fig-4.9-map-idealized-brake.png")
    one = cg.load_preset("idealized-brake", ["model.type=one-dof"])
    grid_n = MapGrid.linspace((0.05, 1.0, 48), (10.0, 3000.0, 48), "normal_force")
    map1 = creep_groan_map(one, grid_n)
    save(plot_map(map1), "fig-3.14-map-one-dof.png")

    # Fig. 3.17 / 3.19: averaging orders, analytic boundary over the numerical map
    osc = SlipOscillator.from_model(one)
    sweep = averaging_sweep(osc, np.linspace(0.05, 1.0, 48), np.linspace(10.0, 3000.0, 120))
    save(plot_slip_amplitude_orders(sweep, speed_index=8), "fig-3.17-averaging-orders.png")
    save(plot_analytic_boundary(sweep, map1), "fig-3.19-analytic-vs-numeric-map.png")

    # Fig. 3.20-3.22: bristle stick-slip cycle and signals (idealized brake)
    ds = cg.simulate(ideal, 0.5)
    save(plot_phase_portrait(ds), "fig-3.20-bristle-cycle.png")
    save(plot_time_histories(ds, time_range=(0.3, 0.45)), "fig-3.21-3.22-bristle-signals.png")

    # Fig. 3.24 / 4.12: pressure ramp with hysteresis and its STFT
    ramp = ramp_experiment(ideal, "pressure", 1.0, 5.0, 60.0, fixed=0.2)
    save(ramp.plot(), "fig-4.12-pressure-ramp.png")

    # Fig. 5.9: real-brake cycle, Fig. 5.10: its map
    real = cg.load_preset("real-brake")
    ds = cg.simulate(real, 0.5)
    save(plot_phase_portrait(ds), "fig-5.9-real-brake-cycle.png")
    grid_r = MapGrid.linspace((0.05, 1.0, 40), (0.0, 10.0, 40), "pressure")
    save(plot_map(creep_groan_map(real, grid_r)), "fig-5.10-map-real-brake.png")

    # Fig. 6.9: shaft damping 2 vs 2.5 N m s
    damped = cg.load_preset("idealized-brake", ["shaft.damping=2.5"])
    save(plot_map(creep_groan_map(damped, grid)), "fig-6.9-map-damping-2.5.png")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/gallery"))
