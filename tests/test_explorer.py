"""``creepgroan explore``: the page in headless Chromium, driven as a person would.

One explorer process (the real command, a 4 x 4 coarse and 10 x 10 refined map) serves
every test of this module; the last tests stop it with SIGTERM, and another with SIGINT,
and check that none of the map's worker processes is left behind.
Screenshots go to ``out/screenshots/`` for a person to look at.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest

from creepgroan.errors import ParameterError
from creepgroan.explorer import Explorer
from creepgroan.io.model_file import loads_model

ARGS = ["idealized-brake", "--speed", "0.05:1.0", "--pressure", "0.5:12", "--coarse", "4",
        "--fine", "10", "--duration", "0.4"]  # fmt: skip


def _start(*extra: str, preexec_fn=None) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "creepgroan.cli.main", "explore", *ARGS, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=preexec_fn,
    )
    line = proc.stdout.readline()  # "explore: NAME at URL (Ctrl-C to stop)"
    if " at http" not in line:
        proc.kill()
        pytest.fail(f"no URL printed: {line!r} {proc.stderr.read()}")
    return proc, line.split(" at ")[1].split()[0]


def _pool_workers(pid: int, family: list) -> list:
    """The map's worker processes among ``family``: not the pool's helpers (the fork server
    the workers are forked from, multiprocessing's resource tracker), children of ``pid``."""

    def helper(p: psutil.Process) -> bool:
        try:
            line = " ".join(p.cmdline())
            return p.ppid() == pid and ("forkserver" in line or "resource_tracker" in line)
        except psutil.NoSuchProcess:
            return False

    return [p for p in family if not helper(p)]


def _workers(proc: subprocess.Popen, count: int = 1, timeout: float = 120.0) -> tuple:
    """The server's child processes, and its map workers among them, once there are
    ``count`` workers."""
    end = time.monotonic() + timeout
    while True:
        family = psutil.Process(proc.pid).children(recursive=True)
        workers = _pool_workers(proc.pid, family)
        if len(workers) >= count or time.monotonic() > end or proc.poll() is not None:
            return family, workers
        time.sleep(0.1)


def _stop(proc: subprocess.Popen, sig: int, workers: int) -> tuple[int, str, list]:
    # All of the pool's workers: they are started one after the other, and a signal sent
    # once the first is seen would leave the later ones unchecked.
    children, pool = _workers(proc, workers)
    assert len(pool) == workers, "the map's worker processes never started"
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    # The pool's helpers (fork server, resource tracker) end once they see the server gone:
    # on a busy machine that may be a moment after its exit.
    psutil.wait_procs(children, timeout=30)
    return proc.returncode, err, [c for c in children if _alive(c)]


def _alive(process: psutil.Process) -> bool:
    try:  # it may end between the two questions
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def server():
    proc, url = _start()
    yield proc, url
    if proc.poll() is None:  # a -k subset without the SIGTERM test: stop it the same way
        family = psutil.Process(proc.pid).children(recursive=True)
        proc.terminate()
        try:
            proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            for child in family:
                if child.is_running():
                    child.kill()  # else they hold its pipes open
            proc.kill()
    proc.communicate()  # reaps it and closes its pipes


def _wait(browser, condition, timeout=120.0):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(browser, timeout, poll_frequency=0.2).until(lambda d: condition(d))


def _map_done(browser, generation: int):
    text = browser.find_element("id", "progress-text").text
    drawn = browser.execute_script(
        "const gd = document.querySelector('#map .js-plotly-plot');"
        "return !!(gd && gd.data && gd.data.length && gd.layout.title.text.includes('fine'));"
    )
    return text == f"map {generation}: done" and drawn


def _type(browser, ident: str, text: str) -> None:
    """Replace the text of an input as a person does (select all, type)."""
    from selenium.webdriver.common.keys import Keys

    box = browser.find_element("id", ident)
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(Keys.DELETE)
    box.send_keys(text)
    assert box.get_attribute("value") == text


def _regions(browser) -> np.ndarray:
    z = browser.execute_script("return document.querySelector('#map .js-plotly-plot').data[0].z;")
    return np.array(z, dtype=int)


@pytest.fixture(scope="module")
def page(server, browser):
    _, url = server
    browser.get(url)
    _wait(browser, lambda d: _map_done(d, 1))
    return browser


def test_url_is_loopback_with_the_real_port(server):
    _, url = server
    assert url.startswith("http://127.0.0.1:") and not url.startswith("http://127.0.0.1:0/")


def test_page_loads_and_the_map_renders(page, screenshot_dir):
    title = page.execute_script(
        "return document.querySelector('#map .js-plotly-plot').layout.title.text;"
    )
    assert "fine, 10 x 10" in title
    z = _regions(page)
    assert z.shape == (10, 10)
    # the thesis' map (Fig. 4.9): region III at low speed and high pressure, I at high speed
    assert z[-1, 0] == 3 and z[0, -1] == 1
    assert page.find_elements("css selector", "#map .heatmaplayer")
    page.save_screenshot(str(screenshot_dir / "explorer-map.png"))


def test_clicking_a_cell_shows_its_time_history(page, screenshot_dir):
    from selenium.webdriver.common.action_chains import ActionChains

    # the point of the recorded creep groan: 0.2 rad/s, 9 bar (region III)
    dx, dy = page.execute_script(
        "const gd = document.querySelector('#map .js-plotly-plot');"
        "const L = gd._fullLayout, r = gd.getBoundingClientRect();"
        "const x = L.xaxis._offset + L.xaxis.l2p(0.2), y = L.yaxis._offset + L.yaxis.l2p(9.0);"
        "return [x - r.width / 2, y - r.height / 2];"
    )
    target = page.find_element("css selector", "#map .js-plotly-plot")
    ActionChains(page).move_to_element_with_offset(target, int(dx), int(dy)).pause(0.5).click(
    ).perform()  # fmt: skip
    _wait(page, lambda d: d.find_element("id", "point-status").text.startswith("time history"))
    status = page.find_element("id", "point-status").text
    speed = float(status.split(" at ")[1].split(" rad/s")[0])
    pressure = float(status.split(", ")[1].split(" bar")[0])
    assert abs(speed - 0.2) < 0.06 and abs(pressure - 9.0) < 0.7  # the cell under the click
    data = page.execute_script(
        "const d = document.querySelector('#point .js-plotly-plot').data;"
        "return [d[0].x.length, d[2].x, d[2].y];"
    )
    assert data[0] > 100
    freq, amp = np.array(data[1]), np.array(data[2])
    peak = freq[np.argmax(np.where(freq > 5, amp, 0))]
    assert 25 < peak < 50  # stick-slip near the shaft's eigenfrequency, 36 Hz
    page.save_screenshot(str(screenshot_dir / "explorer-cell.png"))


def test_more_shaft_damping_shrinks_regions_ii_and_iii(page, screenshot_dir):
    """Thesis 6.2: with more shaft damping the regions II and III get smaller."""
    before = _regions(page)
    _type(page, "in-damping", "4.0")
    page.find_element("id", "apply").click()
    _wait(page, lambda d: _map_done(d, 2))
    after = _regions(page)
    assert page.find_element("id", "error").text == ""
    assert np.isin(after, (2, 3)).sum() < np.isin(before, (2, 3)).sum()
    assert np.all(np.isin(after, (2, 3)) <= np.isin(before, (2, 3)))  # only shrinks
    page.save_screenshot(str(screenshot_dir / "explorer-damping.png"))


def test_a_bad_value_shows_the_cli_error_and_the_app_keeps_running(
    page, server, cli, capsys, screenshot_dir
):
    _type(page, "in-damping", "-1")
    page.find_element("id", "apply").click()
    _wait(page, lambda d: d.find_element("id", "error").text.startswith("error:"))
    shown = page.find_element("id", "error").text
    page.save_screenshot(str(screenshot_dir / "explorer-error.png"))
    argv = ["map", "idealized-brake", "--speed", "0.2:0.3:2", "--pressure", "1:2:2"]
    assert cli([*argv, "--set", "shaft.damping=-1"]) == 2
    assert shown == capsys.readouterr().err.strip()
    # still serving, the last good map still shown; a good value is taken again
    proc, _ = server
    assert proc.poll() is None
    _type(page, "in-damping", "2.0")
    page.find_element("id", "apply").click()
    _wait(page, lambda d: _map_done(d, 3))
    assert page.find_element("id", "error").text == ""


def test_the_download_is_the_current_model_as_a_model_file(page):
    _type(page, "in-delta_mu", "0.015")
    page.find_element("id", "apply").click()
    _wait(page, lambda d: _map_done(d, 4))
    page.find_element("id", "download-button").click()
    path = page.download_dir / "idealized-brake-explored.toml"
    _wait(page, lambda d: path.is_file() and path.stat().st_size > 0, timeout=30)
    model = loads_model(path.read_text(), "downloaded")
    assert model.structure.shaft.damping == 2.0  # the last good value of the page
    assert model.friction.mu_static - model.friction.mu_dynamic == pytest.approx(0.015)


#: The server's map worker processes: one per core, at most one per speed line of the
#: 10 x 10 map; none on one core (the map is computed in the server).
SERVER_WORKERS = min(os.cpu_count() or 1, 10) if (os.cpu_count() or 1) > 1 else 0


def test_the_map_runs_in_one_worker_process_per_core(server):
    proc, _ = server
    _, workers = _workers(proc, SERVER_WORKERS)
    assert len(workers) == SERVER_WORKERS


def test_sigterm_ends_the_server_cleanly(server):
    proc, _ = server
    code, err, left = _stop(proc, signal.SIGTERM, SERVER_WORKERS)
    assert code == 0 and "explore: stopped" in err and "Traceback" not in err
    assert left == []


def test_sigint_ends_the_server_cleanly():
    """While the map is computed in worker processes: none is left behind."""
    proc, _ = _start("--coarse", "3", "--fine", "3", "--workers", "2")
    code, err, left = _stop(proc, signal.SIGINT, 2)
    assert code == 0 and "explore: stopped" in err and "Traceback" not in err
    assert left == []


def test_sigint_ends_the_server_even_when_started_with_sigint_ignored():
    """A parent that ignores SIGINT (a shell's background job, some test runners) passes
    that on through exec; the explorer still stops on Ctrl-C as it says it does."""
    proc, _ = _start(
        "--coarse", "3", "--fine", "3", "--workers", "2",
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )  # fmt: skip
    code, err, left = _stop(proc, signal.SIGINT, 2)
    assert code == 0 and "explore: stopped" in err and "Traceback" not in err
    assert left == []


def test_parameters_are_set_as_the_model_file_says_and_download_as_toml():
    ex = Explorer("idealized-brake", coarse=2, fine=2)
    base = ex.values()
    assert base["delta_mu"] == pytest.approx(0.009)
    model = ex.overrides_for({"delta_mu": "0.02", "damping": "2.5", "pad_stiffness": ""})
    assert model == ("shaft.damping=2.5", f"friction.mu_static={0.325 + 0.02!r}")
    ex.model = ex.base  # no map thread: apply() is the page's path, tested above
    from creepgroan.io.presets import resolve_model

    ex.model = resolve_model("idealized-brake", model)
    back = loads_model(ex.model_toml(), "downloaded")
    assert back.structure.shaft.damping == 2.5
    assert back.friction.mu_static - back.friction.mu_dynamic == pytest.approx(0.02)
    with pytest.raises(ParameterError, match="mu_static - mu_dynamic"):
        ex.overrides_for({"delta_mu": "lots"})


def test_port_out_of_range_is_refused(cli, capsys):
    assert cli(["explore", "idealized-brake", "--port", "70000"]) == 2
    assert capsys.readouterr().err.startswith("error: --port:")


def test_help_loads_no_web_library():
    """``--help`` lists ``explore`` and ``report`` without importing Dash or Plotly (start-up
    of the light commands)."""
    code = (
        "import contextlib, io, sys\n"
        "from creepgroan.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "    try:\n"
        "        main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "assert 'explore' in out.getvalue() and 'report' in out.getvalue()\n"
        "print(','.join(m for m in ('dash', 'plotly', 'flask', 'selenium') if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ""
