"""`python -m compare explore`: the computation behind the page, the command, and the page in a
real headless browser (Debian's chromium driven by Selenium through chromedriver)."""

import os
import re
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from compare import cli
from compare.studies import explore
from firetruck_core import NAMES, nominal

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


def test_every_slider_starts_at_its_nominal_value_inside_its_range():
    p = nominal()
    for name in NAMES:
        start, end, step = explore.slider_range(name)
        assert start < p[name] < end and 0 < step < (end - start) / 50, name
    assert explore.slider_range("s_rs")[0] >= 0.8  # no slider reaches the stiff exponents


def test_one_update_runs_both_models_and_measures_their_agreement():
    u = explore.compute()
    assert u.time.size == explore.RECORD.n_samples == 1001
    assert u.agreement < 1e-6 and u.series < 1e-4  # exact against exact: the numerics only
    assert u.estimate is not None and "agreement: " in u.summary()
    small = explore.compute(kinematics="small-angle")
    # the modelling difference appears: of the order phi_max^2 / 2
    assert small.phi_max ** 2 / 200 < small.agreement < 10 * small.phi_max ** 2
    assert np.array_equal(small.mbs, u.mbs)
    # a second update at another speed takes well under a second per model here
    faster = explore.compute({"v": 70.0})
    assert faster.rms["mbs"] != u.rms["mbs"] and faster.walls["analytic"] < 1.0


def test_a_failed_run_is_shown_with_its_reason():
    u = explore.Update(time=None, analytic=None, mbs=None, rms={"analytic": None, "mbs": None},
                       agreement=None, series=None, estimate=None, phi_max=None,
                       walls={"analytic": 0.1, "mbs": 0.2},
                       reasons={"analytic": "", "mbs": "diverged at t = 3 s"})
    assert "mbs: diverged at t = 3 s" in u.summary() and "mbs failed" in u.details()


def test_bad_port_is_a_usage_error(capsys):
    assert cli.main(["explore", "--port", "70000"]) == 2
    assert "--port" in capsys.readouterr().err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server():
    """`python -m compare explore --port N` in a subprocess, until it serves (then stopped)."""
    pytest.importorskip("panel", reason="the explorer needs Panel (the extra `explore`)")
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "compare", "explore", "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=dict(os.environ, BOKEH_LOG_LEVEL="warn"))
    try:
        deadline = time.monotonic() + 120
        lines = []
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "serving on" in line or not line and proc.poll() is not None:
                break
        assert "serving on" in "".join(lines), "".join(lines)
        yield f"http://127.0.0.1:{port}/"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def browser():
    if not (CHROMIUM and CHROMEDRIVER):
        pytest.skip("no chromium / chromedriver on PATH (apt-get install chromium "
                    "chromium-driver; .ci/run installs them)")
    webdriver = pytest.importorskip("selenium.webdriver",
                                    reason="selenium is not installed (the extra `test`)")
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1400,1000"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()


# The page's Bokeh document, read in the browser: the agreement pane's text, the plotted
# series, the slider's value and its handle, the response plot's element.
MODEL = ("const m = [...Bokeh.documents[0].all_models].find(m => m.css_classes && "
         "m.css_classes.includes(arguments[0]));")
AGREEMENT = MODEL + "return m ? m.text : null;"
SLIDER_VALUE = MODEL + "return m.value;"
HANDLE = MODEL + "return Bokeh.index.find_one(m).shadow_el.querySelector('.noUi-handle');"
SERIES = ("const s = Bokeh.documents[0].get_model_by_name('series'); "
          "return Array.from(s.data.mbs).slice(0, 1001);")
PLOT = ("const f = Bokeh.documents[0].get_model_by_name('response'); "
        "return Bokeh.index.find_one(f).el;")


def _agreement(driver) -> float | None:
    text = driver.execute_script(AGREEMENT, "agreement") or ""
    found = re.search(r"agreement: ([0-9.]+e[-+][0-9]+)", text)
    return float(found[1]) if found else None


def _wait(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


@pytest.mark.slow
def test_moving_a_slider_updates_the_plot_and_the_agreement(server, browser):
    from selenium.webdriver.common.action_chains import ActionChains

    browser.get(server)
    _wait(lambda: browser.execute_script("return typeof Bokeh !== 'undefined' && "
                                         "Bokeh.documents.length > 0")
          and _agreement(browser) is not None, 60, "the page and its first update")
    before = _agreement(browser)
    series_before = browser.execute_script(SERIES)
    plot_before = browser.execute_script(PLOT).screenshot_as_png
    assert browser.execute_script(SLIDER_VALUE, "slider-v") == pytest.approx(50.0)
    assert before < 1e-6  # nominal, exact kinematics: the two models agree to the numerics

    handle = browser.execute_script(HANDLE, "slider-v")
    start = time.monotonic()
    ActionChains(browser).drag_and_drop_by_offset(handle, 60, 0).perform()
    released = time.monotonic()  # the slider reports its value when the mouse is released
    after = _wait(lambda: (a := _agreement(browser)) is not None and a != before and a, 30,
                  "the agreement to change")
    latency = time.monotonic() - released
    speed = browser.execute_script(SLIDER_VALUE, "slider-v")
    assert speed > 55.0  # the slider moved to the right: a higher speed
    series_after = browser.execute_script(SERIES)
    assert len(series_after) == len(series_before) == 1001
    assert np.max(np.abs(np.subtract(series_after, series_before))) > 1e-3  # a new response
    _wait(lambda: browser.execute_script(PLOT).screenshot_as_png != plot_before, 10,
          "the plot to be redrawn")
    print(f"explorer: v 50 -> {speed:g} km/h, agreement {before:.2e} -> {after:.2e}, "
          f"updated {latency:.2f} s after the mouse was released (the drag took "
          f"{released - start:.2f} s); "
          + re.sub(r"&lt;.*?&gt;|<.*?>", "", browser.execute_script(AGREEMENT, "details")
                   .split("Run times")[-1]).strip())
    assert latency < 10.0  # about a second here (two shared cores); generous for CI
