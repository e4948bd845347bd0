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
from firetruck_core.parameters import VEHICLE_NAMES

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


def test_sliders_in_groups_with_plain_names():
    names = [n for _, group in explore.GROUPS for n in group]
    assert sorted(names) == sorted(explore.ROAD + VEHICLE_NAMES)  # each once
    assert [t for t, _ in explore.GROUPS] == ["road and speed", "masses", "springs", "dampers",
                                              "tires", "geometry", "exponents"]
    assert explore.label_of("k_fs").startswith("front suspension spring coefficient (k_fs) [")


def test_values_a_slider_cannot_hold_are_refused_naming_the_range():
    assert explore.refused({n: nominal()[n] for n in explore.ROAD + VEHICLE_NAMES}) == []
    (why,) = explore.refused({"s_fs": 0.2})
    assert "s_fs = 0.2" in why and "[0.8, 3]" in why
    for bad in (-1.0, float("nan"), float("inf"), "7200"):
        assert explore.refused({"m": bad}), bad
    assert explore.refused({"nonsense": 1.0}) == ["nonsense: not a parameter"]


def test_every_output_of_the_drop_down_is_a_series_of_the_record():
    u = explore.compute()
    for output in explore.OUTPUTS:
        for model in ("analytic", "mbs"):
            y = explore.series(u, model, output)
            assert y.shape == (explore.RECORD.n_samples,) and np.all(np.isfinite(y)), output
    assert np.array_equal(explore.series(u, "mbs", next(iter(explore.OUTPUTS))), u.mbs)
    assert "rms_wk" in u.details()  # the outputs the models declare
    line = explore.road_and_modes({})
    assert "f = v / lambda = **0.69 Hz**" in line and "body pitch 0.96 Hz" in line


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


@pytest.mark.slow
def test_ctrl_c_stops_the_server_with_exit_130():
    """Panel installs its own SIGINT handler; the explorer's stops the loop and exits 130."""
    import signal

    pytest.importorskip("panel", reason="the explorer needs Panel (the extra `explore`)")
    proc = subprocess.Popen([sys.executable, "-m", "compare", "explore", "--port",
                             str(_free_port())], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "serving on" not in proc.stdout.readline():
            assert proc.poll() is None, "the server ended before serving"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 130
        assert "interrupted" in proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


SET = MODEL + "m.value = arguments[1]; if ('value_throttled' in m) m.value_throttled = arguments[1];"
TEXT = MODEL + "return m ? (m.text || '') : '';"
GHOST = ("const s = Bokeh.documents[0].get_model_by_name('series'); "
         "return Array.from(s.data.ghost).slice(0, 1001);")
TITLE = "return Bokeh.documents[0].get_model_by_name('response').title.text;"
ANALYTIC = ("const s = Bokeh.documents[0].get_model_by_name('series'); "
            "return Array.from(s.data.analytic).slice(0, 1001);")


@pytest.mark.slow
def test_groups_output_drop_down_ghost_and_a_refused_value(server, browser):
    """The lecture-hall page: a slider of a closed group (springs: k_rs) driven through its
    model, the output drop-down, the nominal ghost, and a value outside its slider's range
    sent over the websocket (refused with a message, the server still answering)."""
    browser.get(server)
    _wait(lambda: browser.execute_script("return typeof Bokeh !== 'undefined' && "
                                         "Bokeh.documents.length > 0")
          and _agreement(browser) is not None, 60, "the page and its first update")
    nominal_series = browser.execute_script(SERIES)
    nominal_analytic = browser.execute_script(ANALYTIC)  # the ghost: the nominal ODE curve
    assert browser.execute_script(GHOST) == nominal_analytic
    before = _agreement(browser)
    browser.execute_script(SET, "slider-k_rs", 500000.0)  # the springs group
    _wait(lambda: _agreement(browser) not in (None, before), 30, "the k_rs update")
    moved = browser.execute_script(SERIES)
    assert np.max(np.abs(np.subtract(moved, nominal_series))) > 1e-3
    assert browser.execute_script(GHOST) == nominal_analytic  # the ghost stays

    browser.execute_script(SET, "output", "body pitch phi [rad]")
    _wait(lambda: browser.execute_script(TITLE) == "body pitch phi [rad]", 20, "the drop-down")
    pitch = browser.execute_script(SERIES)
    assert 1e-3 < np.max(np.abs(pitch)) < 0.2  # radians now, not m/s^2

    start = time.monotonic()
    browser.execute_script(SET, "slider-s_fs", 0.2)  # outside [0.8, 3]: 23 s blocked before
    _wait(lambda: "refused" in browser.execute_script(TEXT, "message"), 20, "the refusal")
    assert "s_fs = 0.2" in browser.execute_script(TEXT, "message")
    assert time.monotonic() - start < 10.0
    _wait(lambda: browser.execute_script(SLIDER_VALUE, "slider-s_fs") == pytest.approx(1.3),
          10, "the slider back at the last accepted value")
    browser.execute_script(SET, "slider-m", -1.0)
    _wait(lambda: "m = -1" in browser.execute_script(TEXT, "message"), 20, "m = -1 refused")
    assert browser.execute_script(SERIES) == pitch  # the plot kept the last accepted point
