"""Coulomb: the two regions of Fig. 3.4 and the basin boundary of Fig. 3.5 (thesis 3.1.1)."""

from __future__ import annotations

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.analysis.basin import basin_boundary
from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
from creepgroan.analysis.maps import MapGrid, creep_groan_map
from creepgroan.cli.main import main
from creepgroan.solvers.switch import solve_switch

ONE_DOF = cg.load_preset("table-3.1-coulomb", ["model.type=one-dof"])


def returns_to_stick(model: cg.BrakeModel, speed: float, force: float) -> bool:
    """Independent closed form: does the slip after break-away reach dtheta_dot = Omega0 again?

    Break-away at k dtheta + d Omega0 = mu_s N r with dtheta_dot = Omega0; the slip phase
    is Eq. 3.6 about dtheta_e = N r mu_d / k. Stick returns iff the rate climbs back to
    Omega0 after its first minimum (evaluated densely on the closed form).
    """
    s, law = model.structure.shaft, model.friction
    i, k, d, r = s.inertia, s.stiffness, s.damping, s.radius
    th_e = force * r * law.mu_dynamic / k
    th0 = (law.mu_static * force * r - d * speed) / k
    dlt = d / (2 * i)
    w_d = np.sqrt(k / i - dlt**2)
    c1 = th0 - th_e
    c2 = (speed + dlt * c1) / w_d
    t = np.linspace(0, 2.5 * np.pi / w_d, 200_001)[1:]
    rate = (
        (w_d * c2 - dlt * c1) * np.cos(w_d * t) - (w_d * c1 + dlt * c2) * np.sin(w_d * t)
    ) * np.exp(-dlt * t)
    first_min = np.argmin(rate[: rate.size // 2])
    return bool(rate[first_min:].max() >= speed)


@pytest.mark.parametrize("force", [2.0, 5.0, 8.0])
def test_coulomb_cycle_existence_matches_the_closed_form(force):
    speeds = np.linspace(0.002, 0.05, 13)
    for w in speeds:
        exists = find_stick_slip_cycle(ONE_DOF, speed=float(w), normal_force=force).exists
        assert exists == returns_to_stick(ONE_DOF, float(w), force), (w, force)


def test_coulomb_map_has_only_regions_one_and_two():
    grid = MapGrid.linspace((0.002, 0.05, 8), (1.0, 10.0, 8), "normal_force")
    ds = creep_groan_map(ONE_DOF, grid, workers=1)
    assert set(np.unique(ds.region.values)) == {1, 2}
    assert np.all(ds.max_real_eigenvalue.values < 0)  # constant mu_d: always stable
    for j, w in enumerate(grid.speeds):
        for i, n in enumerate(grid.loads):
            assert (ds.region.values[j, i] == 2) == returns_to_stick(ONE_DOF, w, n)


def test_basin_boundary_separates_the_attractors():
    """Start in slip just inside / just outside the critical trajectory (Fig. 3.5)."""
    ds = basin_boundary(ONE_DOF)
    assert ds.attrs["region"] == 2
    w = ds.attrs["speed"]
    # the boundary starts at the critical point (dtheta_e, Omega0) and ends on the stick line
    assert ds.boundary_angle.values[0] == pytest.approx(ds.attrs["critical_angle"], rel=1e-12)
    assert ds.boundary_rate.values[0] == pytest.approx(w, rel=1e-12)
    assert ds.boundary_rate.values[-1] == pytest.approx(w, rel=1e-9)
    # a point on the boundary's lowest part, nudged inwards (towards the equilibrium) and outwards
    k = int(np.argmin(ds.boundary_rate.values))
    th_b, rate_b = float(ds.boundary_angle[k]), float(ds.boundary_rate[k])
    center = ds.attrs["critical_angle"]
    mech = ONE_DOF.structure.mechanics()
    law = ONE_DOF.friction
    n = ds.attrs["normal_force"]
    for factor, sticks in ((0.97, False), (1.03, True)):
        y0 = np.array([center + factor * (th_b - center), factor * rate_b])
        res = solve_switch(mech, law, w, n, y0, False, 0.0, 40.0, np.linspace(0, 40, 401))
        assert (res.n_slip_stick_transitions > 0) == sticks


def test_basin_cli_and_bad_model(tmp_path, capsys):
    png = tmp_path / "b.png"
    assert (
        main(["basin", "table-3.1-coulomb", "--set", "model.type=one-dof", "--plot", str(png)]) == 0
    )
    assert "region II" in capsys.readouterr().out
    assert png.stat().st_size > 0
    assert main(["basin", "idealized-brake"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: basin:")
