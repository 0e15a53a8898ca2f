"""``creepgroan report``: the study file, the computed report, the HTML in a real browser.

The small study here (a 6 x 6 map, one measured point, a short run) keeps the suite fast;
``examples/studies/idealized-rig.toml`` is the full chapter.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from creepgroan.analysis.stability import max_real_eigenvalues
from creepgroan.errors import ParameterError
from creepgroan.io.presets import load_preset
from creepgroan.report import build as report_build
from creepgroan.report import build_report, load_study, loads_study

STUDY = """
[study]
title = "small idealized study"
description = "a test <study> & its map"

[model]
file = "idealized-brake"

[map]
speed = [0.1, 0.8, 6]
pressure = [1.0, 10.0, 6]

[measured]
points = "points.csv"

[[bifurcation]]
sweep = "pressure"
values = [1.0, 6.0, 4]
speed = 0.2

[[points]]
label = "groan"
speed = 0.2
pressure = 9.0
duration = 0.4
sample_rate = 4000
"""

POINTS = "boundary,speed [rad/s],pressure [bar],ramp,source\nII/III,0.2,3.2,pressure,test\n"


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    (d / "points.csv").write_text(POINTS)
    (d / "study.toml").write_text(STUDY)
    calls = []
    report = build_report(
        load_study(d / "study.toml"),
        command_line="creepgroan report study.toml --out r.html",
        progress=lambda done, total: calls.append((done, total)),
    )
    out = d / "report.html"
    out.write_text(report.html, encoding="utf-8")
    return report, out, calls


def test_critical_point_is_where_steady_sliding_loses_stability(small):
    """The table's p_c23 is a root of the largest real eigenvalue (an independent routine)."""
    report, _, _ = small
    (cp,) = report.critical_points
    assert cp.point.measured == 3.2
    model = load_preset("idealized-brake")
    forces = model.pressure_to_force(np.array([cp.model * 0.99, cp.model * 1.01]))
    below, above = max_real_eigenvalues(model.structure.mechanics(), model.friction, 0.2, forces)
    assert below < 0 < above
    assert cp.error == pytest.approx((cp.model - 3.2) / 3.2)


def test_map_and_marked_point_agree_with_physics(small):
    report, _, calls = small
    ds = report.maps["study model"]
    assert ds.region.shape == (6, 6)
    # the map's II/III boundary at 0.2 rad/s brackets the table's value between grid lines
    cp = report.critical_points[0]
    loads = ds.pressure.values
    line = ds.sel(speed=0.24, method="nearest")
    assert set(line.region.values[loads > 1.5 * cp.model].tolist()) <= {3}
    # stick-slip at the marked point: near the shaft's torsional eigenfrequency (36 Hz)
    model = load_preset("idealized-brake")
    f_shaft = math.sqrt(model.structure.shaft.stiffness / model.structure.shaft.inertia)
    run = report.simulations["groan"]
    half = run.isel(time=slice(run.sizes["time"] // 2, None))
    assert 0.05 < float(half.stick.mean()) < 0.95
    html = report.html
    freq = float(
        html.split('dominant frequency of the torsion rate [Hz]</td><td class="num">')[1].split(
            "<"
        )[0]
    )
    assert freq == pytest.approx(f_shaft / (2 * math.pi), rel=0.1)
    # progress: counted up to the total, never down
    assert calls[-1][0] == calls[-1][1]
    assert all(b[0] >= a[0] for a, b in itertools.pairwise(calls))


def test_html_is_self_contained_and_escaped(small):
    report, _, _ = small
    html = report.html
    assert "Content-Security-Policy" in html and "default-src 'none'" in html
    for attr in ('src="http', 'href="http', 'src="//', "<script", "<link"):
        assert attr not in html
    assert "a test &lt;study&gt; &amp; its map" in html
    for ident in (
        "map-0",
        "critical-points-table",
        "bifurcation-0",
        "point-0-time",
        "point-0-phase",
        "point-0-spectrum",
        "parameters-table",
        "provenance-table",
    ):
        assert f'id="{ident}"' in html, ident  # fmt: skip
    assert "creepgroan report study.toml --out r.html" in html
    assert "[friction]" in html and "bristle_stiffness" in html  # model TOML and parameters


def test_continuation_section_only_where_the_module_exists(tmp_path, monkeypatch):
    text = '[model]\nfile = "idealized-brake"\n[continuation]\nparameter = "shaft.damping"\n'
    study = loads_study(text, tmp_path / "s.toml")
    monkeypatch.setattr(report_build, "continuation_available", lambda: False)
    report = build_report(study)
    assert "continuation" not in report.sections
    assert "creepgroan.analysis.continuation not installed" in report.html


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        ('[model]\nfile = "idealized-brake"\n[mapp]\n', "[mapp]", "unknown section"),
        ("[study]\ntitle = 'x'\n", "[model] file", "required"),
        ('[model]\nfile = "idealized-brake"\n[map]\nspeed = [1, 0.5, 4]\npressure = [0, 1, 3]\n',
         "[map] speed", "stop > start"),
        ('[model]\nfile = "idealized-brake"\n[[points]]\nspeed = 0.2\n', "[[points]] 1",
         "pressure"),
        ('[model]\nfile = "idealized-brake"\n[measured]\npoints = "nope.csv"\n',
         "[measured] points", "no such file"),
    ],
)  # fmt: skip
def test_bad_study_is_located(tmp_path, text, where, what):
    with pytest.raises(ParameterError) as err:
        loads_study(text, tmp_path / "s.toml")
    assert where in str(err.value) and what in str(err.value)


def test_cli_bad_study_exits_2_and_leaves_no_file(tmp_path, cli, capsys):
    study = tmp_path / "s.toml"
    study.write_text('[model]\nfile = "idealized-brak"\n')
    out = tmp_path / "r.html"
    assert cli(["report", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert list(tmp_path.iterdir()) == [study]


def test_report_in_headless_chromium_makes_no_request(small, browser, screenshot_dir):
    """The file opened in Chromium: the map drawn, the table found, no network request."""
    from selenium.webdriver.common.by import By

    _, path, _ = small
    browser.get_log("performance")  # drop earlier entries
    browser.get(path.as_uri())
    img = browser.find_element(By.CSS_SELECTOR, "#map-0 img")
    assert (
        browser.execute_script("return arguments[0].complete && arguments[0].naturalWidth", img)
        > 300
    )
    rows = browser.find_elements(By.CSS_SELECTOR, "#critical-points-table tbody tr")
    assert len(rows) == 1 and "p_c23" in rows[0].text
    browser.save_screenshot(str(screenshot_dir / "report.png"))
    urls = []
    for entry in browser.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    assert path.as_uri() in urls, "the performance log missed the page's own request"
    # the browser's own pages (chrome://, its new-tab page's chrome-untrusted://) are not
    # the document's
    own = ("file", "data", "chrome", "chrome-untrusted")
    remote = [u for u in urls if u.split(":")[0] not in own]
    assert remote == []


def test_frf_and_identification_sections_recover_synthetic_truth(tmp_path):
    """[frf]: two modes of known frequency and damping come back in the modes table;
    [identification]: the record of a model against that same model differs by nothing."""
    from creepgroan.io.frf_dataset import frf_dataset
    from creepgroan.io.frf_files import write_uff58
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.models.serialize import dump_model
    from creepgroan.simulation import simulate

    f = np.arange(5.0, 800.0, 0.5)
    s = 2j * np.pi * f
    truth = [(100.0, 0.02), (300.0, 0.01)]  # [Hz], damping ratio
    h = 0
    for fn, zeta in truth:
        wn = 2 * math.pi * fn
        h = h + 0.05 * s / (s * s + 2 * zeta * wn * s + wn**2)
    write_uff58(tmp_path / "hammer.uff", frf_dataset(f, h))
    model = load_preset("idealized-brake")
    (tmp_path / "identified.toml").write_text(dump_model(model))
    write_netcdf(simulate(model, 0.1, sample_rate=4000), tmp_path / "record.nc")
    text = (
        '[model]\nfile = "idealized-brake"\n[frf]\nfile = "hammer.uff"\nmodes = 2\n'
        '[identification]\nrecord = "record.nc"\nmodel = "identified.toml"\n'
    )
    report = build_report(loads_study(text, tmp_path / "s.toml"))
    assert {"frf", "identification"} <= set(report.sections)
    table = report.html.split('id="frf-modes"')[1].split("</table>")[0]
    cells = [c.split("<")[0] for c in table.split('<td class="num">')[1:]]
    rows = [cells[i : i + 6] for i in range(0, len(cells), 6)]
    assert len(rows) == 2
    for row, (fn, zeta) in zip(rows, truth, strict=True):
        assert float(row[1]) == pytest.approx(fn, rel=1e-3)
        assert float(row[2]) == pytest.approx(zeta, rel=1e-2)
    ident = report.html.split('id="identified"')[1].split("</table>")[0]
    assert "+0.0 %" in ident and "%" not in ident.replace("+0.0 %", "")
    assert 'id="identification-fit"' in report.html


def test_identification_runs_from_the_sample_recording_and_brackets_the_truth(tmp_path):
    """[identification] with a recording runs `identify friction` as the README does on
    examples/data/rig.csv, a noisy synthetic record of the idealized-brake preset: the
    report's 95 % intervals of mu_d and mu_s - mu_d hold the preset's values."""
    import re
    from pathlib import Path

    data = Path(__file__).resolve().parents[1] / "examples" / "data"
    text = (
        '[model]\nfile = "idealized-brake"\n[identification]\n'
        f"recording = '{data / 'rig.csv'}'\nchannels = '{data / 'channels.toml'}'\n"
        'method = "ga"\nmax_evaluations = 60\nwindow = "0:0.05"\nworkers = 1\n'
        'label = "identified from the rig"\n'
    )
    report = build_report(loads_study(text, tmp_path / "s.toml"))
    assert "identification" in report.sections
    table = report.html.split('id="identification-estimates"')[1].split("</table>")[0]
    rows = {}
    for row in re.findall(r"<tr>(.*?)</tr>", table)[1:]:
        cells = [re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td[^>]*>.*?</td>", row)]
        rows[cells[0]] = cells
    truth = load_preset("idealized-brake").friction
    for symbol, value in (
        ("mu_d", truth.mu_dynamic),
        ("mu_s - mu_d", truth.mu_static - truth.mu_dynamic),
    ):
        lo, hi = float(rows[symbol][3]), float(rows[symbol][4])
        assert lo < value < hi, (symbol, lo, value, hi)
    assert len(rows) == 5 and 'id="identification-fit"' in report.html
    assert 'id="identified"' in report.html  # against the study model's law


@pytest.mark.parametrize(
    ("extra", "where"),
    [
        ('recording = "nope.csv"\n', "[identification] recording"),
        ('record = "x.nc"\nmodel = "m.toml"\nmethod = "ga"\n', "[identification] method"),
    ],
)
def test_bad_identification_request_is_located(tmp_path, extra, where):
    with pytest.raises(ParameterError) as err:
        loads_study('[model]\nfile = "idealized-brake"\n[identification]\n' + extra,
                    tmp_path / "s.toml")  # fmt: skip
    assert where in str(err.value)


def test_continuation_section_calls_the_module_where_it_exists(tmp_path, monkeypatch):
    """With a stand-in module: the section's keys reach continuation(model, ...) as they are."""
    import sys
    import types

    import xarray as xr

    seen = {}

    class Branch:
        def summary(self):
            return "branch: 3 orbits"

        def to_dataset(self):
            return xr.Dataset(
                {"amplitude": ("speed", [0.0, 1.0, 2.0])}, coords={"speed": [1, 2, 3]}
            )

    def continuation(model, **kwargs):
        seen.update(kwargs, name=model.name)
        return Branch()

    fake = types.ModuleType(report_build.CONTINUATION_MODULE)
    fake.continuation = continuation
    monkeypatch.setitem(sys.modules, report_build.CONTINUATION_MODULE, fake)
    monkeypatch.setattr(report_build, "continuation_available", lambda: True)
    text = (
        '[model]\nfile = "idealized-brake"\n'
        '[continuation]\nparameter = "speed"\nlo = 0.1\nhi = 0.6\npressure = 8.0\n'
    )
    report = build_report(loads_study(text, tmp_path / "s.toml"))
    assert seen == {"parameter": "speed", "lo": 0.1, "hi": 0.6, "pressure": 8.0,
                    "name": "idealized-brake"}  # fmt: skip
    assert "continuation" in report.sections and "branch: 3 orbits" in report.html
    assert 'id="continuation-plot"' in report.html


def test_cli_writes_the_report_and_records_its_command_line(tmp_path, cli, capsys, monkeypatch):
    study = tmp_path / "s.toml"
    study.write_text('[study]\ntitle = "parameters only"\n[model]\nfile = "idealized-brake"\n')
    out = tmp_path / "r.html"
    argv = ["report", str(study), "--out", str(out)]
    monkeypatch.setattr("sys.argv", ["creepgroan", *argv])
    assert cli(argv) == 0
    printed = capsys.readouterr().out
    assert "report: parameters only" in printed and f"wrote {out}" in printed
    html = out.read_text(encoding="utf-8")
    assert f"creepgroan report {study} --out {out}" in html
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html", "s.toml"]


def test_a_missing_browser_fails_in_ci_and_skips_loudly_elsewhere(monkeypatch):
    import conftest

    monkeypatch.setattr(conftest, "_BROWSER_SKIPS", [])
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI=true"):
        conftest._no_browser("no chromium")
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="NO BROWSER: no chromium"):
        conftest._no_browser("no chromium")
    assert conftest._BROWSER_SKIPS == ["no chromium"]  # for the loud line at the end
