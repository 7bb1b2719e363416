"""The explorer in a real browser: headless Chromium (Debian ``chromium`` and ``chromium-driver``).

The app is served on a free 127.0.0.1 port from a thread; the test types into the page as a
user would and reads back what the page shows (the plotly graphs' data, the texts) from the
DOM: a changed parameter must give the map :func:`flexaero_sym.sweep` gives and the least
stable eigenvalue ``Model.linearize`` gives; a bad value must show the configuration's
message beside its field while the app keeps answering. Every wait polls with a generous
upper bound (the page computes on a loaded machine).
"""

from __future__ import annotations

import base64
import shutil
import time
import urllib.request

import numpy as np
import pytest

from conftest import require, running_in_ci

import flexaero_sym as fx

require("dash", "explore")
webdriver = require("selenium.webdriver", "test")

from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
if CHROMIUM is None or CHROMEDRIVER is None:
    # .ci/run installs both; a CI run without them must not pass having driven no browser
    message = "headless Chromium is not installed (Debian packages chromium, chromium-driver)"
    if running_in_ci():
        pytest.fail(message, pytrace=False)
    pytest.skip(message, allow_module_level=True)

# Upper bound of every wait, s: the page loads Dash's scripts and computes maps on 2 busy cores.
PATIENCE = 300
POINTS = 15


def wait_for(what, condition):
    """Poll ``condition()`` until it returns something truthy; fail after PATIENCE seconds."""
    deadline = time.monotonic() + PATIENCE
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.25)
    pytest.fail(f"the page did not show {what} within {PATIENCE} s")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    server = fx.explore("paper_2boom", port=0, background=True, open_browser=False)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", f"--user-data-dir={tmp_path_factory.mktemp('chromium')}",
                 "--window-size=1400,1800"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        driver.get(server.url)
        yield driver, server
    finally:
        driver.quit()
        server.stop()


def graph_data(driver, graph_id):
    return driver.execute_script(
        f"var g = document.querySelector('#{graph_id} .js-plotly-plot'); return g && g.data ? g.data : null;")


def numbers(value) -> np.ndarray:
    """A plotly array as the page holds it: a list, or plotly's typed array {dtype, bdata, shape}."""
    if isinstance(value, dict):
        shape = [int(n) for n in str(value.get("shape", "-1")).split(",")]
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype=np.dtype(value["dtype"])).reshape(shape)
    return np.array(value, dtype=float)


def shown_map(driver):
    data = graph_data(driver, "map")
    return None if not data else numbers(data[0]["customdata"]).astype(float)


def shown_least_stable(driver):
    data = graph_data(driver, "eigenvalues")
    marked = [trace for trace in data or [] if trace.get("name") == "least stable"]
    return complex(numbers(marked[0]["x"])[0], numbers(marked[0]["y"])[0]) if marked else None


def shown_boundary(driver):
    """The exact boundary's curves on the map, ``[(x, y), ...]`` (``None`` before they are added)."""
    curves = [trace for trace in graph_data(driver, "map") or [] if trace.get("name") == "exact boundary"]
    return [(numbers(c["x"]).astype(float), numbers(c["y"]).astype(float)) for c in curves] or None


def type_into(driver, name, text):
    """Type into a parameter field (its name is the configuration path) or a control (by id)."""
    field = (driver.find_elements(By.NAME, name) or driver.find_elements(By.ID, name))[0]
    field.send_keys(Keys.CONTROL, "a")
    field.send_keys(text, Keys.ENTER)


def error_beside(driver, path):
    # Dash writes a dictionary id as its JSON with sorted keys
    return driver.find_element(By.XPATH, f"""//div[@id='{{"path":"{path}","type":"param-error"}}']""").text


def fig7_grid(points):
    return {"pair.neutral_angle": np.linspace(1.0, 179.0, points), "body.area": np.geomspace(0.1, 300.0, points)}


def test_a_changed_parameter_gives_the_sweep_and_the_linearization(page):
    driver, _ = page
    wait_for("the first map", lambda: shown_map(driver) is not None)
    type_into(driver, "points", str(POINTS))
    wait_for(f"a {POINTS} x {POINTS} map", lambda: (m := shown_map(driver)) is not None and m.shape == (POINTS, POINTS))
    before_map, before_eig = shown_map(driver), shown_least_stable(driver)

    type_into(driver, "booms[0].stiffness", "1.5")
    wait_for("the map of the new stiffness", lambda: (m := shown_map(driver)) is not None
             and m.shape == before_map.shape and not np.allclose(m, before_map, equal_nan=True))
    wait_for("the new least-stable eigenvalue", lambda: (e := shown_least_stable(driver)) and e != before_eig)

    cfg = fx.load_config("paper_2boom").with_values({"booms[0].stiffness": 1.5})
    expected = fx.sweep(cfg, fig7_grid(POINTS), progress=False, measures=("stability",))
    np.testing.assert_allclose(shown_map(driver), expected["max_real_eigenvalue"].values.T, rtol=1e-12, atol=1e-18)

    eig = fx.model_for(cfg).linearize(cfg).eigenvalues()
    top = eig[eig.real == eig.real.max()]
    top = top[np.argmax(top.imag)]
    shown = shown_least_stable(driver)
    assert shown.real == pytest.approx(top.real, rel=1e-12) and shown.imag == pytest.approx(top.imag, rel=1e-12)
    text = driver.find_element(By.ID, "least-stable").text
    assert f"{top.real:.6g}" in text and "stable" in text


def test_the_exact_boundary_follows_the_map_and_is_neutrally_stable(page):
    driver, _ = page
    wait_for("the first map", lambda: shown_map(driver) is not None)
    type_into(driver, "points", str(POINTS))
    type_into(driver, "booms[0].stiffness", "3")
    cfg = fx.load_config("paper_2boom").with_values({"booms[0].stiffness": 3.0})
    expected = fx.sweep(cfg, fig7_grid(POINTS), progress=False, measures=("stability",))["max_real_eigenvalue"]

    def boundary_of_the_new_map():
        shown = shown_map(driver)
        new = shown is not None and shown.shape == (POINTS, POINTS) and np.allclose(
            shown, expected.values.T, rtol=1e-12, equal_nan=True)
        # and its note: the note sits in a dcc.Loading, whose spinner hides it (empty text) while
        # a later call of the boundary's callback is still running (seen once on an idle machine)
        noted = new and "exact boundary" in driver.find_element(By.ID, "boundary-note").text
        return shown_boundary(driver) if noted else None

    curves = wait_for("the exact boundary added to the new map, with its note", boundary_of_the_new_map)
    assert graph_data(driver, "map")[0]["type"] == "heatmap"  # added to the map, not drawn instead of it
    model = fx.model_for(cfg)
    for cx, cy in curves[:2]:
        assert np.all((1.0 <= cx) & (cx <= 179.0)) and np.all((0.1 <= cy) & (cy <= 300.0))
        for k in (0, len(cx) // 2, len(cx) - 1):
            point = cfg.with_values({"booms[0].neutral_angle": cx[k], "booms[1].neutral_angle": -cx[k],
                                     "body.area": cy[k]})
            eig = model.linearize(point).eigenvalues()
            # the tracer promises |max Re λ| <= 1e-10 ρ(A); a factor 10 for the round-off of another route
            assert abs(eig.real.max()) <= 1e-9 * np.abs(eig).max(), (cx[k], cy[k], eig.real.max())


def test_bad_input_shows_its_error_and_the_app_keeps_answering(page):
    driver, server = page
    wait_for("the first map", lambda: shown_map(driver) is not None)
    with pytest.raises(fx.ConfigError) as message:
        fx.load_config("paper_2boom").with_values({"body.mass": -1.0})
    type_into(driver, "body.mass", "-1")
    wait_for("the error beside body.mass", lambda: error_beside(driver, "body.mass") == str(message.value))
    assert "not valid" in driver.find_element(By.ID, "status").text
    assert "Traceback" not in driver.page_source

    # the app still answers: over HTTP, and on the page once the value is good again
    with urllib.request.urlopen(server.url, timeout=PATIENCE) as response:
        assert response.status == 200
    before = shown_map(driver)
    type_into(driver, "body.mass", "500")
    type_into(driver, "booms[0].damping", "0.5")
    wait_for("the error cleared", lambda: error_beside(driver, "body.mass") == "")
    wait_for("a new map", lambda: (m := shown_map(driver)) is not None and m.shape == before.shape
             and not np.allclose(m, before, equal_nan=True))
    assert driver.find_element(By.ID, "status").text == "design valid"
