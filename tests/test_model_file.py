"""Model files, units and presets: every bad input is one clear ParameterError."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import pytest

from creepgroan.errors import ParameterError, SuspiciousParameterWarning
from creepgroan.friction import FRICTION_LAWS, Bristle, Coulomb
from creepgroan.io.model_file import (
    apply_overrides,
    dump_model,
    friction_keys,
    load_model,
    loads_model,
)
from creepgroan.io.presets import (
    list_presets,
    load_preset,
    preset_summary,
    preset_text,
    resolve_model,
)
from creepgroan.io.units import KEY_UNITS, convert, convert_key
from creepgroan.models import BrakeModel, Chain, Modal, OneDof, Schedule, TwoDof

BASE = """\
[model]
type = "two-dof"
friction = "coulomb"

[shaft]
inertia = 1.0
stiffness = 100.0
damping = 1.0
radius = 1.0

[pad]
mass = 0.1
stiffness = 1000.0
damping = 10.0

[friction]
mu_static = 0.35
mu_dynamic = 0.3

[operating]
speed = 0.01
normal_force = 5.0
"""


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.fixture
def write(tmp_path, monkeypatch):
    """Write a model file ``model.toml`` in a temporary working directory."""
    monkeypatch.chdir(tmp_path)

    def _write(text: str, name: str = "model.toml") -> str:
        (tmp_path / name).write_text(text, encoding="utf-8")
        return name

    return _write


def load_error(path: str) -> str:
    with pytest.raises(ParameterError) as info:
        load_model(path)
    message = str(info.value)
    assert "\n" not in message
    return message


# ------------------------------------------------------------------ the good case


def test_base_file_loads(write):
    model = load_model(write(BASE))
    assert isinstance(model, BrakeModel)
    assert isinstance(model.structure, TwoDof)
    assert model.friction == Coulomb(0.35, 0.3)
    assert model.name == "model"  # the file stem
    assert model.operating.normal_force == Schedule.constant(5.0)
    assert model.pressure_area is None


def test_meta_is_kept_in_notes_and_name_precedence(write):
    text = '[meta]\ntitle = "x"\nrevision = 3\nname = "mine"\n\n' + BASE
    model = load_model(write(text))
    assert model.notes == {"title": "x", "revision": "3"}
    assert model.name == "mine"
    assert load_model("model.toml", name="given").name == "given"
    assert loads_model(BASE).name == ""


# ------------------------------------------------------------------ bad input, one row each


def test_missing_key(write):
    msg = load_error(write(edit(BASE, "radius = 1.0\n", "")))
    assert msg.startswith("model.toml: shaft: missing key radius")
    assert "(required: inertia, stiffness, damping, radius)" in msg


def test_missing_section(write):
    msg = load_error(
        write(edit(BASE, "[pad]\nmass = 0.1\nstiffness = 1000.0\ndamping = 10.0\n", ""))
    )
    assert msg.startswith("model.toml: pad: missing section [pad] for a two-dof model")
    assert "mass, stiffness, damping" in msg


def test_unknown_key_with_did_you_mean(write):
    msg = load_error(write(edit(BASE, "stiffness = 100.0", "stifness = 100.0")))
    assert msg == (
        'model.toml: shaft.stifness: unknown key; did you mean "stiffness"? '
        "(allowed: inertia, stiffness, damping, radius)"
    )


def test_unknown_section_with_did_you_mean(write):
    msg = load_error(write(BASE + "\n[operatin]\nspeed = 1.0\n"))
    assert msg.startswith('model.toml: operatin: unknown section; did you mean "operating"?')
    assert "(allowed: meta, model, shaft, pad, chain, modes, friction, brake, operating)" in msg


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ("mass = 0.1", "mass = 0.0", "pad.mass"),
        ("mass = 0.1", "mass = -0.1", "pad.mass"),
        ("stiffness = 1000.0", "stiffness = 0", "pad.stiffness"),
        ("stiffness = 100.0", "stiffness = -100.0", "shaft.stiffness"),
        ("inertia = 1.0", "inertia = 0.0", "shaft.inertia"),
        ("inertia = 1.0", "inertia = -1.0", "shaft.inertia"),
        ("radius = 1.0", "radius = 0.0", "shaft.radius"),
        ("radius = 1.0", "radius = -0.15", "shaft.radius"),
    ],
)
def test_zero_or_negative_parameter(write, old, new, where):
    msg = load_error(write(edit(BASE, old, new)))
    assert msg.startswith(f"model.toml: {where}: must be > 0")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_parameter(write, value):
    msg = load_error(write(edit(BASE, "damping = 1.0", f"damping = {value}")))
    assert msg.startswith("model.toml: shaft.damping: must be finite")


@pytest.mark.parametrize("value", ["2.5", "-0.1"])
def test_friction_coefficient_outside_range(write, value):
    msg = load_error(write(edit(BASE, "mu_dynamic = 0.3", f"mu_dynamic = {value}")))
    assert msg.startswith(
        "model.toml: friction.mu_dynamic: friction coefficient must lie in [0, 2]"
    )


def test_unit_that_does_not_convert(write):
    msg = load_error(write(edit(BASE, "damping = 1.0", 'damping = "2 kg"')))
    assert (
        msg == 'model.toml: shaft.damping: "2 kg" does not convert to N*m*s (a torsional damping)'
    )


def test_unknown_unit(write):
    msg = load_error(write(edit(BASE, "radius = 1.0", 'radius = "150 mmm"')))
    assert msg.startswith('model.toml: shaft.radius: "150 mmm" is not a quantity with a unit')
    assert "expected m" in msg


def test_unreadable_file(write):
    msg = load_error("no-such-model.toml")
    assert msg.startswith("no-such-model.toml: cannot read the model file")


def test_directory_is_unreadable(tmp_path):
    with pytest.raises(ParameterError, match="cannot read the model file"):
        load_model(tmp_path)


def test_toml_syntax_error_names_file_and_line(write):
    msg = load_error(write(edit(BASE, "mass = 0.1", "mass = = 0.1")))
    assert msg.startswith("model.toml: TOML syntax error:")
    assert "line 12" in msg


def test_swapped_coefficients_warn_but_load(write):
    text = edit(
        edit(BASE, "mu_static = 0.35", "mu_static = 0.3"), "mu_dynamic = 0.3", "mu_dynamic = 0.35"
    )
    with pytest.warns(SuspiciousParameterWarning, match=r"model\.toml: .*swapped"):
        model = load_model(write(text))
    assert model.friction.mu_static == 0.3
    assert model.friction.mu_dynamic == 0.35


def test_unknown_model_type_and_friction_law(write):
    msg = load_error(write(edit(BASE, 'type = "two-dof"', 'type = "two_dof"')))
    assert "model.toml: model.type: unknown model type 'two_dof'; did you mean \"two-dof\"?" in msg
    assert "(allowed: one-dof, two-dof, chain, modal)" in msg
    msg = load_error(write(edit(BASE, 'friction = "coulomb"', 'friction = "bristel"')))
    assert 'did you mean "bristle"?' in msg
    assert "coulomb, stribeck, dahl, bristle, tomlinson, none" in msg


def test_missing_friction_keys_of_the_law(write):
    msg = load_error(write(edit(BASE, 'friction = "coulomb"', 'friction = "bristle"')))
    assert msg.startswith(
        "model.toml: friction: missing keys stribeck_velocity, stribeck_exponent, "
        "bristle_stiffness, bristle_damping of the bristle law"
    )
    assert "optional: viscous_damping" in msg


def test_unknown_friction_key(write):
    msg = load_error(write(edit(BASE, "mu_dynamic = 0.3", "mu_dynamic = 0.3\nmu_statik = 0.2")))
    assert msg.startswith('model.toml: friction.mu_statik: unknown key; did you mean "mu_static"?')


def test_keys_of_other_laws_are_ignored(write):
    text = edit(BASE, "mu_dynamic = 0.3", "mu_dynamic = 0.3\nbristle_stiffness = 5e4")
    assert load_model(write(text)).friction == Coulomb(0.35, 0.3)


def test_both_or_no_load(write):
    msg = load_error(write(edit(BASE, "normal_force = 5.0", "normal_force = 5.0\npressure = 9.0")))
    assert "give exactly one of pressure [bar] and normal_force [N], got both" in msg
    msg = load_error(write(edit(BASE, "normal_force = 5.0", "")))
    assert "got neither" in msg


def test_pressure_needs_area(write):
    msg = load_error(write(edit(BASE, "normal_force = 5.0", "pressure = 9.0")))
    assert msg.startswith("model.toml: brake.pressure_area: a load given as pressure needs")


def test_key_outside_a_section(write):
    msg = load_error(write("speed = 1.0\n" + BASE))
    assert msg.startswith("model.toml: speed: a key outside any section")


def test_mode_errors_name_the_mode(write):
    text = edit(
        edit(BASE, 'type = "two-dof"', 'type = "modal"'),
        "[friction]",
        "[[modes]]\nalpha = 0.01\ndamping = 150.0\nstiffness = 3e5\n\n"
        "[[modes]]\nalpha = -0.07\ndamping = 359.3\nstiffness = 6.4e6\n\n[friction]",
    )
    msg = load_error(write(text))
    assert msg.startswith("model.toml: modes[1].alpha: must be > 0")


def test_sections_the_model_does_not_use_are_ignored(write):
    model = load_model(write(edit(BASE, 'type = "two-dof"', 'type = "one-dof"')))
    assert model.structure == OneDof(model.structure.shaft)


# ------------------------------------------------------------------ schedules, chain, units


def test_schedule_table(write):
    text = edit(BASE, "speed = 0.01", "speed = { time = [0, 10], value = [0.0, 0.7] }")
    model = load_model(write(text))
    assert model.operating.speed == Schedule((0.0, 10.0), (0.0, 0.7))
    text = edit(BASE, "speed = 0.01", "speed = { time = [0, 10], valeu = [0.0, 0.7] }")
    assert 'operating.speed.valeu: unknown key; did you mean "value"?' in load_error(write(text))
    text = edit(BASE, "speed = 0.01", "speed = { time = [1, 0], value = [0.0, 0.7] }")
    assert "operating.speed.time: must be strictly increasing" in load_error(write(text))


def test_chain_model(write):
    text = edit(BASE, 'type = "two-dof"', 'type = "chain"') + (
        '\n[chain]\nmasses = [1.5, "2000 g", 40.0]\nstiffnesses = [1e6, 2e6, 3e5]\n'
        "beta = 1e-4\npad_index = 0\nsuspension_index = 1\n"
    )
    model = load_model(write(text))
    assert isinstance(model.structure, Chain)
    assert model.structure.masses == (1.5, 2.0, 40.0)
    assert loads_model(dump_model(model)) == model


@pytest.mark.parametrize(
    ("key", "text", "plain"),
    [
        ("pressure", '"0.9 MPa"', 9.0),
        ("pressure", '"9 bar"', 9.0),
    ],
)
def test_unit_strings_equal_plain_numbers_operating(write, key, text, plain):
    base = (
        edit(BASE, "normal_force = 5.0", f"{key} = {plain}") + "\n[brake]\npressure_area = 2.8e-3\n"
    )
    with_unit = edit(base, f"{key} = {plain}", f"{key} = {text}")
    assert load_model(write(with_unit)) == load_model(write(base))


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("radius = 1.0", 'radius = "1000 mm"'),
        ("damping = 1.0", 'damping = "1 N*m*s"'),
        ("stiffness = 100.0", 'stiffness = "100 N*m/rad"'),
        ("mass = 0.1", 'mass = "100 g"'),
        ("normal_force = 5.0", 'normal_force = "5 N"'),
        ("speed = 0.01", 'speed = "0.01 rad/s"'),
    ],
)
def test_unit_strings_equal_plain_numbers(write, old, new):
    assert load_model(write(edit(BASE, new=new, old=old))) == load_model(write(BASE))


def test_convert_examples():
    assert convert_key("operating.pressure", "0.9 MPa") == pytest.approx(9.0)
    assert convert_key("shaft.radius", "150 mm") == pytest.approx(0.15)
    assert convert_key("shaft.damping", "2 N*m*s") == 2.0
    assert convert_key("operating.speed", "60 rpm") == pytest.approx(2 * math.pi)
    assert convert("0.25", "m", "x") == 0.25  # a quoted plain number
    with pytest.raises(ParameterError, match="expected a number"):
        convert(True, "m", "x")


def test_every_friction_field_has_a_unit():
    assert set(friction_keys()) <= {
        k.split(".", 1)[1] for k in KEY_UNITS if k.startswith("friction.")
    }


# ------------------------------------------------------------------ overrides


def test_set_switches_model_type():
    model = load_preset("idealized-brake", ["model.type=one-dof"])
    assert isinstance(model.structure, OneDof)
    assert model.structure.shaft == load_preset("idealized-brake").structure.shaft


def test_set_friction_law_on_bristle_preset():
    model = load_preset("idealized-brake", ["model.friction=coulomb"])
    assert model.friction == Coulomb(0.334, 0.325)


def test_set_values_parsed_as_toml():
    model = load_preset(
        "idealized-brake",
        [
            "shaft.damping=2.5",
            "operating.pressure=0.5 MPa",
            "operating.speed={time=[0, 5], value=[0, 0.7]}",
        ],
    )
    assert model.structure.shaft.damping == 2.5
    assert model.operating.pressure == Schedule.constant(5.0)
    assert model.operating.speed == Schedule((0.0, 5.0), (0.0, 0.7))
    model = load_preset("real-brake", ["modes[3].alpha=0.05"])
    assert model.structure.modes[3].alpha == 0.05


@pytest.mark.parametrize(
    ("item", "match"),
    [
        ("shaft.damping", "expected section.key=value"),
        ("damping=2", "expected section.key=value"),
        ("shaft.dampng=2", 'unknown key; did you mean "damping"'),
        ("shafts.damping=2", 'unknown section; did you mean "shaft"'),
        ("modes.alpha=2", r"write modes\[i\]\.key"),
        ("modes[9].alpha=2", "out of range"),
        ("operating.speed.time=[0, 1]", "operating.speed is not a table"),
    ],
)
def test_bad_overrides(item, match):
    with pytest.raises(ParameterError, match=match) as info:
        load_preset("real-brake", [item])
    assert str(info.value).startswith("--set ")


def test_apply_overrides_does_not_modify_the_tree():
    tree = tomllib.loads(BASE)
    out = apply_overrides(tree, ["shaft.damping=3"])
    assert tree["shaft"]["damping"] == 1.0
    assert out["shaft"]["damping"] == 3


def test_override_error_inside_the_model_is_located():
    with pytest.raises(ParameterError, match=r"^preset idealized-brake: pad\.mass: must be > 0"):
        load_preset("idealized-brake", ["pad.mass=0"])


# ------------------------------------------------------------------ presets

EXPECTED = {
    # Reading guide "Parameter tables" (Table 3.1, errata 1: mu_s = 0.35, mu_d = 0.3).
    "table-3.1-coulomb": dict(
        kind="two-dof",
        law="coulomb",
        I=1.0,
        k=100.0,
        d=1.0,
        r=1.0,
        m=0.1,
        kx=1000.0,
        dx=10.0,
        mu_s=0.35,
        mu_d=0.3,
        speed=0.01,
        normal_force=5.0,
    ),
    # Table 3.2 = Table 3.1 + v_s = 0.005 m/s, sigma0 = 5e4 N/m, sigma1 = 100 N s/m.
    "table-3.2-bristle": dict(
        kind="two-dof",
        law="bristle",
        I=1.0,
        k=100.0,
        d=1.0,
        r=1.0,
        m=0.1,
        kx=1000.0,
        dx=10.0,
        mu_s=0.35,
        mu_d=0.3,
        v_s=0.005,
        sigma0=5e4,
        sigma1=100.0,
        alpha=1.0,
        speed=0.01,
        normal_force=5.0,
    ),
    # Tables 4.1 + 4.3, alpha = 1; pad mass chosen: k_x / (2 pi 200 Hz)^2.
    "idealized-brake": dict(
        kind="two-dof",
        law="bristle",
        I=0.2025,
        k=1.036e4,
        d=2.0,
        r=0.15,
        m=6.25,
        kx=9.87e6,
        dx=3e3,
        mu_s=0.325 + 0.009,
        mu_d=0.325,
        v_s=0.025,
        sigma0=3.97e8,
        sigma1=3.84e5,
        alpha=1.0,
        speed=0.2,
        pressure=9.0,
    ),
    # Table 4.1 with the Coulomb identification mu_d = 0.325, mu_s - mu_d = 0.0125.
    "idealized-brake-coulomb": dict(
        kind="two-dof",
        law="coulomb",
        I=0.2025,
        k=1.036e4,
        d=2.0,
        r=0.15,
        m=6.25,
        kx=9.87e6,
        dx=3e3,
        mu_s=0.325 + 0.0125,
        mu_d=0.325,
        speed=0.2,
        pressure=9.0,
    ),
    # Table 5.1 + Eq. 5.23.
    "real-brake": dict(
        kind="modal",
        law="bristle",
        I=0.225,
        k=9.38e3,
        d=1.8,
        r=0.15,
        mu_s=0.335 + 0.03,
        mu_d=0.335,
        v_s=0.0547,
        sigma0=8.88e8,
        sigma1=8.88e5,
        alpha=1.0,
        speed=0.31,
        pressure=8.0,
        modes=[
            (0.01028, 150.0, 3.234e5),
            (0.07617, 359.3, 6.434e6),
            (0.1334, 144.9, 1.432e7),
            (0.06125, 543.7, 1.475e8),
        ],
    ),
}


def _calibrated(base: str, name: str) -> dict:
    """A calibrated preset: its base's thesis values, the fitted ones from its record."""
    import tomllib

    from creepgroan.io.presets import preset_text

    fitted = tomllib.loads(preset_text(name))["calibration"]["parameters"]
    names = {"friction.mu_static": "mu_s", "friction.stribeck_velocity": "v_s"}
    e = dict(EXPECTED[base])
    e.update({names[k]: v["estimate"] for k, v in fitted.items() if k in names})
    return e


for _base in ("idealized-brake", "real-brake"):
    EXPECTED[f"{_base}-calibrated"] = _calibrated(_base, f"{_base}-calibrated")


def test_the_expected_presets_ship():
    assert sorted(EXPECTED) == list_presets()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_preset_values_equal_thesis_tables(name):
    e = EXPECTED[name]
    model = load_preset(name)
    assert model.name == name
    s = model.structure
    assert s.kind == e["kind"]
    assert model.friction.name == e["law"]
    approx = pytest.approx
    shaft = s.shaft
    assert (shaft.inertia, shaft.stiffness, shaft.damping, shaft.radius) == approx(
        (e["I"], e["k"], e["d"], e["r"]), rel=1e-12
    )
    if e["kind"] == "two-dof":
        assert (s.pad.mass, s.pad.stiffness, s.pad.damping) == approx((e["m"], e["kx"], e["dx"]))
    if e["kind"] == "modal":
        assert isinstance(s, Modal)
        assert [(md.alpha, md.damping, md.stiffness) for md in s.modes] == e["modes"]
    f = model.friction
    assert f.mu_static == approx(e["mu_s"], rel=1e-12)
    assert f.mu_dynamic == approx(e["mu_d"], rel=1e-12)
    if e["law"] == "bristle":
        assert isinstance(f, Bristle)
        assert (f.stribeck_velocity, f.bristle_stiffness, f.bristle_damping) == approx(
            (e["v_s"], e["sigma0"], e["sigma1"]), rel=1e-12
        )
        assert f.stribeck_exponent == e["alpha"]
        assert f.viscous_damping == 0.0
    op = model.operating
    assert op.speed == Schedule.constant(e["speed"])
    if "pressure" in e:
        assert op.pressure == Schedule.constant(e["pressure"])
        # The value itself is checked against its calibration in test_stability.py.
        assert model.pressure_area is not None
    else:
        assert op.normal_force == Schedule.constant(e["normal_force"])
    assert model.notes["title"] == preset_summary(name)["title"] != ""


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_dump_round_trips_every_preset(name):
    model = load_preset(name)
    text = dump_model(model)
    tomllib.loads(text)  # valid TOML
    again = loads_model(text)
    assert again == model
    assert again.notes == model.notes
    assert dump_model(again) == text


def test_preset_comments_cite_sources():
    text = preset_text("idealized-brake")
    assert "calibrated" in text and "docs/calibration.md" in text
    assert "200 Hz" in text  # the pad-mass justification


def test_unknown_preset():
    with pytest.raises(ParameterError) as info:
        load_preset("idealized-brak")
    msg = str(info.value)
    assert msg.startswith('idealized-brak: unknown preset; did you mean "idealized-brake"?')
    assert all(name in msg for name in list_presets())


def test_resolve_model_name_or_path(write):
    assert resolve_model("real-brake") == load_preset("real-brake")
    path = write(BASE, "mine.toml")
    assert resolve_model(path).name == "mine"
    assert resolve_model(path, ["shaft.damping=4"]).structure.shaft.damping == 4.0
    with pytest.raises(ParameterError, match="unknown preset"):
        resolve_model("mine")
    with pytest.raises(ParameterError, match="cannot read the model file"):
        resolve_model("missing.toml")


def test_every_friction_law_round_trips():
    """Each law of the registry can be written in [friction] and read back."""
    values = {
        "mu_static": 0.35,
        "mu_dynamic": 0.3,
        "stribeck_velocity": 0.01,
        "stribeck_exponent": 1.0,
        "bristle_stiffness": 1e5,
        "bristle_damping": 10.0,
        "viscous_damping": 0.0,
        "corrugation_length": 1e-5,
        "contact_stiffness": 1e6,
        "tip_damping": 1.0,
    }
    base = loads_model(BASE)
    for law in FRICTION_LAWS.values():
        fields = {f.name: values[f.name] for f in dataclasses.fields(law)}
        model = base.replace(friction=law(**fields))
        assert loads_model(dump_model(model)) == model
