"""The report pages as a person sees them: headless Chromium (Debian's ``chromium`` with
``chromium-driver``, driven by selenium; ``.ci/run`` installs both when missing).

Two runs into one ``--out`` (a flown scenario, then one without a feasible path), then every page
at 1400 px and 390 px wide: no horizontal overflow of the page (only a table's own scroller may
scroll), every image loaded, every link resolving, the recommended candidate named in the
decision summary.  A screenshot of every page and width is kept under ``tmp_path``.
"""

import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pandas as pd
import pytest

from plan_then_fly.cli import main

HERE = Path(__file__).parent / "scenarios"
WIDTHS_PX = (1400, 390)


def _driver():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    assert browser and driver, "needs Debian's chromium and chromium-driver (.ci/run installs them)"
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", "--allow-file-access-from-files"):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(driver), options=options)


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    out = tmp_path_factory.mktemp("reports")
    assert main([str(HERE / "tiny.toml"), "--out", str(out), "--workers", "1"]) == 0
    assert main([str(HERE / "walled.toml"), "--out", str(out), "--workers", "1"]) == 0
    return out


@pytest.fixture(scope="module")
def browser():
    driver = _driver()
    yield driver
    driver.quit()


def _viewport(browser, width_px: int, height_px: int) -> None:
    # the exact CSS width (a desktop window has a minimum size); below 600 px as a phone, where
    # the page's viewport tag decides the layout width
    browser.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": width_px, "height": height_px, "deviceScaleFactor": 1, "mobile": width_px < 600})


def _show(browser, page: Path, width_px: int) -> None:
    _viewport(browser, width_px, 900)
    browser.get(page.as_uri())
    # open the collapsible sections: their tables must not overflow the page either
    browser.execute_script("document.querySelectorAll('details').forEach(d => d.open = true)")


def _overflow_px(browser) -> int:
    return browser.execute_script(
        "const e = document.documentElement; return e.scrollWidth - e.clientWidth;")


def _screenshot(browser, path: Path, width_px: int) -> None:
    height = browser.execute_script("return document.documentElement.scrollHeight")
    _viewport(browser, width_px, min(int(height), 8000))
    browser.save_screenshot(str(path))


@pytest.mark.parametrize("width_px", WIDTHS_PX)
@pytest.mark.parametrize("page", ["index.html", "tiny/report.html", "walled/report.html"])
def test_page_fits_loads_its_images_and_links(reports, browser, tmp_path, page, width_px):
    _show(browser, reports / page, width_px)
    assert browser.execute_script("return window.innerWidth") == width_px
    assert _overflow_px(browser) <= 0, f"{page} is wider than the window at {width_px} px"
    images = browser.execute_script(
        "return [...document.images].map(i => [i.getAttribute('src'), i.complete, i.naturalWidth])")
    assert images, f"{page} shows no image"
    broken = [src for src, complete, natural in images if not (complete and natural > 0)]
    assert not broken, f"{page}: images not loaded: {broken}"
    hrefs = browser.execute_script("return [...document.links].map(a => a.href)")
    assert hrefs
    missing = [h for h in hrefs if not Path(unquote(urlparse(h).path)).exists()]
    assert not missing, f"{page}: links that do not resolve: {missing}"
    assert "<NA>" not in browser.page_source and "nan" not in browser.find_element(
        "tag name", "body").text.split()
    _screenshot(browser, tmp_path / f"{page.replace('/', '-')}-{width_px}.png", width_px)


def test_decision_summary_names_the_recommended_candidate(reports, browser, tmp_path):
    candidates = pd.read_csv(reports / "tiny" / "candidates.csv")
    picked = candidates.loc[candidates["recommended"], "label"]
    assert len(picked) == 1
    _show(browser, reports / "tiny" / "report.html", 1400)
    summary = browser.find_element("css selector", ".decision").text
    assert f"Recommended: candidate {picked.iloc[0]}" in summary
    rows = browser.find_elements("css selector", ".decision table tr")
    assert len(rows) == len(candidates) + 1  # a line per candidate under the header
    _screenshot(browser, tmp_path / "tiny-decision.png", 1400)


def test_index_lists_both_runs_newest_first_with_thumbnails(reports, browser):
    _show(browser, reports / "index.html", 1400)
    names = [a.text for a in browser.find_elements("css selector", "table tr td:first-child a")]
    assert names == ["walled", "tiny"]
    thumbs = browser.execute_script(
        "return [...document.querySelectorAll('table img')].map(i => i.getAttribute('src'))")
    assert thumbs == ["walled/thumb.png", "tiny/thumb.png"]


def test_the_violations_table_stacks_to_fit_a_phone(reports, browser, tmp_path):
    # its seven columns scrolled sideways at 390 px; stacked, each cell names its column
    for width_px, stacked in ((1400, False), (390, True)):
        _show(browser, reports / "walled" / "report.html", width_px)
        box = browser.execute_script(
            "const t = document.querySelector('table.violations'), s = t.parentElement;"
            "return [s.scrollWidth, s.clientWidth, getComputedStyle(t).display,"
            " [...t.querySelectorAll('td[data-label]')].filter(d => d.offsetParent !== null)"
            "   .map(d => getComputedStyle(d, '::before').content)]")
        scroll_w, client_w, display, labels = box
        assert scroll_w <= client_w, f"violations table scrolls at {width_px} px ({scroll_w} > {client_w})"
        assert (display == "block") == stacked
        assert labels
        if stacked:  # every shown cell is labelled with its column heading
            assert all(c.startswith('"') and c.rstrip('"').endswith(": ") for c in labels), labels
            assert any("worst value" in c for c in labels)
        else:
            assert all(c in ("none", "normal") for c in labels)
    _screenshot(browser, tmp_path / "walled-violations-390.png", 390)
