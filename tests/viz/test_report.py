"""The HTML report: self-contained, and its explorer works in a real headless browser."""
from __future__ import annotations

import os
import re
import shutil
import time

import pytest

from slipsim.cli import main
from slipsim.viz.html_report import explorer_frames, render


@pytest.fixture(scope="module")
def page(run_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", str(run_dir), "--out", str(out)]) == 0
    return out


def test_report_needs_no_network_and_holds_config_derived_and_figures(page, run):
    text = page.read_text(encoding="utf-8")
    assert not re.findall(r"""(?:src|href)\s*=\s*["'](?!data:|#)""", text)
    assert "<link" not in text and "@import" not in text and "url(" not in text
    assert text.count('src="data:image/png;base64,') == 6
    assert "[slider]" in text and "nx = 6" in text                      # configuration
    assert f"<td>k1</td><td class='v'>{run.derived['k1']:.6g}</td><td>N/m</td>" in text


def test_explorer_embeds_evenly_spaced_frames_first_and_last_kept():
    assert explorer_frames(5, 300).tolist() == [0, 1, 2, 3, 4]
    idx = explorer_frames(1001, 11)
    assert idx.tolist() == list(range(0, 1001, 100))
    assert len(explorer_frames(997, 300)) == 300


def test_report_rejects_too_few_explorer_frames(run):
    from slipsim.errors import ConfigError

    with pytest.raises(ConfigError, match="--max-frames: must be ≥ 2"):
        render(run, 1)


def _browser():
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        if os.environ.get("CI"):
            pytest.fail("chromium and chromedriver are missing (make test installs them)")
        pytest.skip("chromium and chromedriver are not installed (make test installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1200,900"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=options)


@pytest.fixture(scope="module")
def browser():
    b = _browser()
    yield b
    b.quit()


def _picture(browser):
    return browser.execute_script("return document.getElementById('map').toDataURL();")


def _wait(predicate, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def test_explorer_scrubs_switches_fields_hovers_and_plays_in_a_real_browser(browser, page, run):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    browser.get(page.as_uri())
    canvas = browser.find_element(By.ID, "map")
    assert _wait(lambda: canvas.get_attribute("data-frame") == "0")
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors

    last = run.fields.sizes["time"] - 1
    first_picture, first_time = _picture(browser), browser.find_element(By.ID, "time").text
    scrubber = browser.find_element(By.ID, "frame")
    scrubber.send_keys(Keys.END)                          # the keyboard moves a range input
    assert _wait(lambda: canvas.get_attribute("data-frame") == str(last))
    assert _picture(browser) != first_picture
    assert browser.find_element(By.ID, "time").text != first_time
    assert f"{run.fields.time.values[-1]:.6f}" in browser.find_element(By.ID, "time").text

    before = _picture(browser)
    Select(browser.find_element(By.ID, "field")).select_by_value("contacts")
    assert _wait(lambda: canvas.get_attribute("data-field") == "contacts")
    assert _picture(browser) != before

    nx, ny, _ = run.shape
    ix, iy = nx - 2, 1                                        # y grows upwards on the map
    cell = canvas.size["width"] / nx
    ActionChains(browser).move_to_element_with_offset(       # offsets from the map's centre
        canvas, int((ix + 0.5 - nx / 2) * cell), int((ny / 2 - iy - 0.5) * cell)).perform()
    tip = browser.find_element(By.ID, "tooltip")
    assert _wait(tip.is_displayed)
    value = float(run.fields.contacts.values[last, iy, ix])
    assert f"ix = {ix}, iy = {iy}" in tip.text and f"junctions: {value:#.4g}\n" in tip.text

    play = browser.find_element(By.ID, "play")
    play.click()
    assert play.text == "pause"
    assert _wait(lambda: canvas.get_attribute("data-frame") not in (None, str(last)))
    play.click()
    assert play.text == "play"
    paused = canvas.get_attribute("data-frame")
    time.sleep(0.3)
    assert canvas.get_attribute("data-frame") == paused
    assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def _severe(browser):
    return [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def test_explorer_greys_a_nan_and_shows_a_dash_for_it_in_a_real_browser(browser, nan_dir, run):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    page = nan_dir / "report.html"
    assert main(["report", str(nan_dir), "--out", str(page)]) == 0
    browser.get(page.as_uri())
    canvas = browser.find_element(By.ID, "map")
    assert _wait(lambda: canvas.get_attribute("data-frame") == "0")
    assert not _severe(browser)
    browser.execute_script("const s = document.getElementById('frame'); s.value = '3';"
                           "s.dispatchEvent(new Event('input'));")
    assert _wait(lambda: canvas.get_attribute("data-frame") == "3")
    nx, ny, _ = run.shape
    ix, iy = 2, 1                                              # the NaN of the nan_dir fixture
    cell = canvas.size["width"] / nx
    ActionChains(browser).move_to_element_with_offset(
        canvas, int((ix + 0.5 - nx / 2) * cell), int((ny / 2 - iy - 0.5) * cell)).perform()
    tip = browser.find_element(By.ID, "tooltip")
    assert _wait(tip.is_displayed)
    assert "speed |v|: — m/s" in tip.text
    rgba = browser.execute_script(
        f"return Array.from(document.getElementById('map').getContext('2d')"
        f".getImageData({int((ix + 0.5) * cell)}, {int((ny - 1 - iy + 0.5) * cell)}, 1, 1).data);")
    assert rgba[:3] == [0xbb, 0xbb, 0xbb]


def test_page_without_field_frames_loads_without_errors_in_a_real_browser(browser, no_fields_dir):
    from selenium.webdriver.common.by import By

    page = no_fields_dir / "report_browser.html"
    assert main(["report", str(no_fields_dir), "--out", str(page)]) == 0
    browser.get(page.as_uri())
    assert not browser.find_element(By.ID, "map").is_displayed()
    assert not _severe(browser)
