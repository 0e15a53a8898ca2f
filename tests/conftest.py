"""Shared fixtures of the suite."""

from __future__ import annotations

import pytest

import creepgroan.cli.main

#: The test files that take longest, longest first (their share of a whole run's time, roughly;
#: order only, no timing is checked). pytest-xdist's ``--dist loadfile --no-loadscope-reorder``
#: (``make test``) hands whole files to the workers in collection order: starting with the
#: longest keeps both workers busy to the end, where the default order (most tests first) left
#: a long file with few tests to run alone at the end.
LONGEST_FIRST = (
    "test_explorer.py",
    "test_reliability_processes.py",
    "test_identify_methods.py",
    "test_ramps.py",
    "test_manoeuvres.py",
    "test_readme.py",
    "test_maps.py",
    "test_startup.py",
    "test_identify_bristle.py",
    "test_report.py",
    "test_dither.py",
    "test_plot_simulation.py",
    "test_robustness_cli.py",
    "test_reliability.py",
    "test_switch_coulomb.py",
    "test_experimental_map.py",
    "test_units_formats.py",
    "test_rodas.py",
    "test_frf.py",
    "test_cli_simulate.py",
    "test_validation.py",
    "test_fuzz.py",
    "test_events.py",
    "test_continuation_cli.py",
)


def pytest_collection_modifyitems(session, config, items):
    """The files of :data:`LONGEST_FIRST` first, in its order; each file's tests in order."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


@pytest.fixture
def cli():
    """The command line's entry point: ``cli(argv) -> exit code``, as ``creepgroan argv``."""
    return creepgroan.cli.main.main


# ----------------------------------------------------------------------------------------
# A real browser: the distribution's headless Chromium, driven by selenium
# ----------------------------------------------------------------------------------------

_BROWSER_SKIPS: list[str] = []


def browser_paths() -> tuple[str, str] | None:
    """(chromium, chromedriver) as installed by apt-get, or None."""
    import shutil

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (chromium, driver) if chromium and driver else None


def _no_browser(why: str):
    import os

    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"CI=true and {why}: the browser tests must run in CI (.ci/run installs it)")
    _BROWSER_SKIPS.append(why)
    pytest.skip(f"NO BROWSER: {why}")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """A headless Chromium (selenium WebDriver) with the DevTools performance log on.

    Skipped loudly without ``chromium`` and ``chromedriver``; with ``CI=true`` their absence
    fails the test instead.
    """
    paths = browser_paths()
    if paths is None:
        _no_browser("chromium and chromedriver are not installed (apt-get install chromium "
                    "chromium-driver)")  # fmt: skip
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _no_browser("selenium is not installed (pip install -e '.[test]')")
    options = webdriver.ChromeOptions()
    options.binary_location = paths[0]
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1400,1100",
        f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    downloads = tmp_path_factory.mktemp("downloads")
    options.add_experimental_option(
        "prefs",
        {"download.default_directory": str(downloads), "download.prompt_for_download": False},
    )
    driver = webdriver.Chrome(service=Service(executable_path=paths[1]), options=options)
    driver.set_page_load_timeout(60)
    driver.download_dir = downloads  # where the page's downloads land
    try:
        yield driver
    finally:
        driver.quit()


@pytest.fixture(scope="session")
def screenshot_dir():
    """Where the browser tests leave their screenshots for a person to look at."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "out" / "screenshots"
    path.mkdir(parents=True, exist_ok=True)
    return path


def pytest_terminal_summary(terminalreporter):
    if _BROWSER_SKIPS:
        bar = "!" * 78
        terminalreporter.write_line(bar, red=True, bold=True)
        terminalreporter.write_line(
            f"BROWSER TESTS SKIPPED ({len(_BROWSER_SKIPS)}): {_BROWSER_SKIPS[0]}",
            red=True,
            bold=True,
        )
        terminalreporter.write_line(bar, red=True, bold=True)
