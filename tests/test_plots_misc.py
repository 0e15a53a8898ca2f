"""Pictures draw what the analysis computed (data on the axes, not only a file)."""

from __future__ import annotations

import numpy as np

import creepgroan as cg
from creepgroan.analysis import bifurcation
from creepgroan.analysis.averaging import SlipOscillator, averaging_sweep
from creepgroan.friction import Coulomb, Stribeck
from creepgroan.plot.averaging import plot_analytic_boundary, plot_slip_amplitude_orders
from creepgroan.plot.bifurcation import plot_bifurcation
from creepgroan.plot.friction import plot_friction_curves


def test_friction_curves_show_the_laws():
    laws = {"c": Coulomb(0.35, 0.3), "s": Stribeck(0.35, 0.3, 0.01, 1.0)}
    fig = plot_friction_curves(laws, 10.0, 0.05)
    lines = fig.axes[0].get_lines()
    c, s = lines[0], lines[1]
    v = c.get_xdata()
    np.testing.assert_allclose(c.get_ydata(), 0.3 * np.sign(v))
    np.testing.assert_allclose(
        s.get_ydata(), np.sign(v) * (0.3 + 0.05 * np.exp(-np.abs(v) / 0.01)), rtol=1e-12
    )


def test_averaging_pictures_carry_the_sweep():
    one = cg.load_preset("idealized-brake", ["model.type=one-dof"])
    sweep = averaging_sweep(SlipOscillator.from_model(one), [0.2, 0.4], np.linspace(50, 900, 9))
    fig = plot_slip_amplitude_orders(sweep)
    exact = fig.axes[0].get_lines()[len(sweep.order)]
    np.testing.assert_array_equal(exact.get_ydata(), sweep.slip_amplitude_exact.values[0])
    fig2 = plot_analytic_boundary(sweep)
    np.testing.assert_array_equal(
        fig2.axes[0].get_lines()[0].get_ydata(), sweep.boundary_normal_force_exact.values
    )


def test_bifurcation_picture_shows_eigenvalue_and_amplitude():
    model = cg.load_preset("idealized-brake")
    ds = bifurcation(model, speeds=np.array([0.2, 0.5, 0.9]), pressures=8.0)
    assert list(ds.region.values) == [3, 2, 1]
    fig = plot_bifurcation(ds)
    np.testing.assert_array_equal(
        fig.axes[0].get_lines()[0].get_ydata(), ds.max_real_eigenvalue.values
    )
    np.testing.assert_array_equal(fig.axes[1].get_lines()[0].get_ydata(), ds.amplitude.values)
