"""The extension contracts: a friction law and a structure defined here, registered by one line
each, run through the model file, simulate, stability and a map.

Independent truth: each new part is a re-parameterisation of equations the package already
solves (the law: the bristle kernel with a fixed damping ratio and a lubricated Stribeck
curve; the structure: the 2-DOF shaft plus pad), so every result must equal the built-in
part's with the same equations, and the frictionless structure must ring at ``sqrt(k/m)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.analysis.stability import stability
from creepgroan.friction import FRICTION_LAWS, KERNEL_BRISTLE, Bristle, FrictionLaw
from creepgroan.io.model_file import dump_model, loads_model, sections
from creepgroan.models import (
    STRUCTURES,
    BrakeModel,
    LinearMechanics,
    Operating,
    Pad,
    Schedule,
    Shaft,
    Structure,
    TwoDof,
)
from creepgroan.models.tables import Table, TableKey

# ------------------------------------------------------------------------------ a new law


@dataclass(frozen=True)
class DampedContact(FrictionLaw):
    """A LuGre contact written by its damping ratio: ``sigma1 = 2 zeta sqrt(sigma0 m_ref)``."""

    mu_static: float
    mu_dynamic: float
    stribeck_velocity: float
    contact_stiffness: float
    damping_ratio: float
    reference_mass: float = 1.0

    name: ClassVar[str] = "damped-contact"
    kernel_id: ClassVar[int] = KERNEL_BRISTLE

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("contact_deflection",)

    @property
    def state_long_names(self) -> tuple[str, ...]:
        return ("elastic deflection of the contact",)

    def state_scales(self, friction_force: float) -> np.ndarray:
        return np.array([friction_force / self.contact_stiffness])

    @property
    def damping(self) -> float:
        return 2.0 * self.damping_ratio * math.sqrt(self.contact_stiffness * self.reference_mass)

    def kernel_params(self) -> np.ndarray:
        return self.equivalent().kernel_params()

    def equivalent(self) -> Bristle:
        """The built-in law with the same equations (for the checks)."""
        return Bristle(
            self.mu_static,
            self.mu_dynamic,
            self.stribeck_velocity,
            2.0,
            self.contact_stiffness,
            self.damping,
        )

    def steady_friction(self, v, normal_force):
        return self.equivalent().steady_friction(v, normal_force)

    def steady_states(self, v, normal_force):
        return self.equivalent().steady_states(v, normal_force)

    def stick_states(self, friction_force, normal_force):
        return self.equivalent().stick_states(friction_force, normal_force)

    def break_away_force(self, normal_force):
        return self.mu_static * float(normal_force)


# ------------------------------------------------------------------------- a new structure


@dataclass(frozen=True)
class SpringPad(Structure):
    """The shaft plus a pad on a spring, read from a ``[spring]`` table of its own."""

    shaft: Shaft
    mass: float
    stiffness: float
    damping: float = 0.0

    kind: ClassVar[str] = "spring-pad"
    tables: ClassVar[tuple[Table, ...]] = (
        Table(
            "spring",
            {
                "mass": TableKey("kg", "a mass"),
                "stiffness": TableKey("N/m", "a stiffness"),
                "damping": TableKey("N*s/m", "a damping", required=False),
            },
        ),
    )

    def twin(self) -> TwoDof:
        """The built-in structure with the same equations (for the checks)."""
        return TwoDof(self.shaft, Pad(self.mass, self.stiffness, self.damping))

    def mechanics(self) -> LinearMechanics:
        return self.twin().mechanics()

    def to_tables(self) -> dict[str, Any]:
        out = self.shaft_table()
        out["spring"] = {"mass": self.mass, "stiffness": self.stiffness, "damping": self.damping}
        return out


@pytest.fixture
def registered(monkeypatch):
    """The one registry line of each (undone after the test)."""
    monkeypatch.setitem(FRICTION_LAWS, DampedContact.name, DampedContact)
    monkeypatch.setitem(STRUCTURES, SpringPad.kind, SpringPad)


BASE = cg.load_preset("idealized-brake")
LAW = DampedContact(0.334, 0.325, 0.025, 3.97e8, 0.4, reference_mass=1.0)
STRUCTURE = SpringPad(BASE.structure.shaft, 6.25, 9.87e6, 3e3)


def _pair(speed=0.2, pressure=9.0):
    op = Operating(Schedule.constant(speed), pressure=Schedule.constant(pressure))
    new = BrakeModel(STRUCTURE, LAW, op, BASE.pressure_area, name="contract")
    twin = BrakeModel(STRUCTURE.twin(), LAW.equivalent(), op, BASE.pressure_area, name="twin")
    return new, twin


def test_model_file_round_trip_with_the_new_law_and_structure(registered):
    new, _ = _pair()
    text = dump_model(new)
    assert "[spring]" in text and 'friction = "damped-contact"' in text
    assert "spring" in sections()
    again = loads_model(text)
    assert again == new
    # Units come from the structure's declaration; an optional key may be left out.
    edited = text.replace("mass = 6.25", 'mass = "6250 g"').replace("damping = 3000.0\n", "")
    got = loads_model(edited)
    assert got.structure.mass == pytest.approx(6.25) and got.structure.damping == 0.0
    # Unknown keys of the new table get the usual did-you-mean error.
    with pytest.raises(cg.ParameterError, match=r"spring\.stifness: unknown key"):
        loads_model(text.replace("stiffness = 9870000.0", "stifness = 9870000.0"))
    start = text.index("[spring]")
    without = text[:start] + text[text.index("[friction]") :]
    with pytest.raises(cg.ParameterError, match=r"missing section \[spring\] for a spring-pad"):
        loads_model(without)


def test_simulate_with_the_new_parts_equals_the_built_in_twin(registered):
    new, twin = _pair()
    a = cg.simulate(new, 0.05)
    b = cg.simulate(twin, 0.05)
    np.testing.assert_allclose(a.torsion_angle.values, b.torsion_angle.values, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.friction_force.values, b.friction_force.values, atol=1e-6)
    # The law's internal state appears under its own name and unit.
    assert a["contact_deflection"].attrs["units"] == "m"
    assert a["contact_deflection"].attrs["long_name"] == "elastic deflection of the contact"
    np.testing.assert_array_equal(a["contact_deflection"].values, b["bristle_deflection"].values)
    assert a.attrs["structure"] == "spring-pad" and a.attrs["friction_law"] == "damped-contact"
    assert loads_model(a.attrs["model_toml"]) == new  # provenance through the registry


def test_stability_and_a_tiny_map_of_the_new_parts(registered):
    new, twin = _pair()
    s_new = stability(new, speed=0.2, pressure=6.0)
    s_twin = stability(twin, speed=0.2, pressure=6.0)
    np.testing.assert_allclose(
        np.sort_complex(s_new.eigenvalues), np.sort_complex(s_twin.eigenvalues), rtol=1e-10
    )
    grid = MapGrid((0.1, 0.6), (3.0, 9.0))
    options = MapOptions()
    m_new = creep_groan_map(new, grid, options, workers=1)
    m_twin = creep_groan_map(twin, grid, options, workers=1)
    np.testing.assert_array_equal(m_new.region.values, m_twin.region.values)
    assert m_new.attrs["structure"] == "spring-pad"


def test_the_frictionless_new_structure_rings_at_its_own_frequency(registered):
    """Independent of any twin: an undamped pad on its spring rings at sqrt(k/m)."""
    structure = SpringPad(BASE.structure.shaft, 2.0, 8e6, 0.0)
    lam = np.linalg.eigvals(structure.mechanics().state_matrix)
    assert np.min(np.abs(np.abs(lam.imag) - 2000.0)) < 1e-6 * 2000.0


def test_the_result_protocol_of_a_stability_result(registered):
    """summary() is the command's text, to_dataset() holds the same numbers, plot() draws them."""
    new, _ = _pair()
    s = stability(new, speed=0.2, pressure=6.0)
    assert s.summary() == s.report() and "steady sliding is" in s.summary()
    ds = s.to_dataset()
    np.testing.assert_array_equal(ds["eigenvalue_real"].values, s.eigenvalues.real)
    assert list(ds["state"].values)[-1] == "contact_deflection"  # the new law's state name
    assert ds.attrs["max_real_eigenvalue"] == s.max_real_eigenvalue
    fig = s.plot()
    assert (
        len(fig.axes) == 1 and len(fig.axes[0].collections[0].get_offsets()) == s.eigenvalues.size
    )


def test_one_progress_signature_that_never_changes_the_result():
    """progress(done, total) in simulated seconds: monotone, ends at total, and the run is the
    same with or without it (the chunking does not depend on it)."""
    calls = []
    record = lambda done, total: calls.append((done, total))  # noqa: E731
    with_bar = cg.simulate(BASE, 2.5, sample_rate=2000.0, progress=record)
    without = cg.simulate(BASE, 2.5, sample_rate=2000.0)
    np.testing.assert_array_equal(with_bar.torsion_angle.values, without.torsion_angle.values)
    assert {total for _, total in calls} == {2.5}
    done = [d for d, _ in calls]
    assert done == sorted(done) and done[-1] == pytest.approx(2.5) and len(done) == 3


def test_progress_of_a_piece_maps_onto_the_whole():
    from creepgroan.progress import part

    seen = []
    piece = part(lambda d, t: seen.append((d, t)), 1.0, 2.0, 3.0)
    piece(0.25, 1.0)
    piece(5.0, 5.0)
    assert seen == [(1.25, 3.0), (2.0, 3.0)]
    assert part(None, 0.0, 1.0, 1.0) is None


# ------------------------------------------------------------------------- the result protocol

#: The protocol of docs/architecture.md and the older names that mark a result class.
PROTOCOL = ("summary", "to_dataset", "plot")
MARKERS = (*PROTOCOL, "lines", "report", "fit_dataset")


def _public_result_classes() -> dict[str, type]:
    """Every public class below the pictures and the commands that has any result method."""
    import importlib
    import inspect
    import pkgutil

    found = {}
    for info in pkgutil.walk_packages(cg.__path__, "creepgroan."):
        parts = info.name.split(".")
        if parts[1] in ("cli", "plot", "report", "explorer") or any(
            p.startswith("_") for p in parts[1:]
        ):
            continue
        module = importlib.import_module(info.name)
        for name, cls in vars(module).items():
            if name.startswith("_") or not inspect.isclass(cls) or cls.__module__ != info.name:
                continue
            if any(m in vars(cls) for m in MARKERS):
                found[f"{info.name}.{name}"] = cls
    return found


def test_every_public_result_class_offers_summary_to_dataset_and_plot_without_arguments():
    import inspect

    classes = _public_result_classes()
    # the walk finds the results of every layer that has them (a guard against a silent walk)
    for expected in ("Stability", "RampResult", "Detection", "BristleIdentification"):
        assert any(k.endswith("." + expected) for k in classes), expected
    bad = []
    for qualname, cls in sorted(classes.items()):
        for method in PROTOCOL:
            f = getattr(cls, method, None)
            if not callable(f):
                bad.append(f"{qualname}: no {method}()")
                continue
            params = list(inspect.signature(f).parameters.values())[1:]
            required = [
                p.name
                for p in params
                if p.default is p.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
            ]
            if required:
                bad.append(f"{qualname}.{method}() requires {', '.join(required)}")
    assert not bad, "\n".join(bad)


# ------------------------------------------------------------- the same defaults in both places

DEFAULTS = [
    # (argv, library function, {argparse dest: library keyword}) -- a consistency guard
    (
        ["observe", "rec.nc", "--model", "idealized-brake"],
        "creepgroan.identify.observation:observe_record",
        {"outputs": "outputs", "discretization": "discretization",
         "stick_tolerance": "stick_tolerance"},
    ),
    (
        ["map-experimental", "points.csv"],
        "creepgroan.identify.experimental_map:map_from_measurements",
        {"degree": "degree", "confidence": "confidence"},
    ),
    (
        ["fit-frf", "frf.uff", "--out", "m.toml"],
        "creepgroan.identify.frf_modes:identify_modes",
        {"method": "method", "modes": "n_modes", "weighting": "weighting"},
    ),
    (
        ["ramp", "idealized-brake", "--pressure", "1:8"],
        "creepgroan.analysis.ramps:ramp_experiment",
        {"ramp_time": "ramp_time", "hold": "hold", "disturbance": "disturbance",
         "seed": "seed", "threshold": "threshold", "sample_rate": "sample_rate",
         "rtol": "rtol"},
    ),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "function", "keys"), DEFAULTS, ids=[d[0][0] for d in DEFAULTS])
def test_a_command_and_its_library_function_have_the_same_defaults(argv, function, keys):
    """A consistency guard (no physics): the shell and Python run the same experiment."""
    import importlib
    import inspect

    from creepgroan.cli.main import build_parser

    module, name = function.split(":")
    signature = inspect.signature(getattr(importlib.import_module(module), name)).parameters
    args = build_parser(argv).parse_args(argv)
    for dest, keyword in keys.items():
        default = signature[keyword].default
        given = getattr(args, dest)
        shown = type(default)(given) if not isinstance(default, str) else given
        assert shown == default, f"{argv[0]} --{dest}: {given!r} vs {keyword}={default!r}"
