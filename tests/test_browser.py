"""The report pages as a person sees them: headless Chromium (Debian's ``chromium`` with
``chromium-driver``, driven by selenium; ``.ci/run`` installs both when missing).

Two runs into one ``--out`` (a flown scenario, then one without a feasible path), then every page
at 1400 px and 390 px wide: no horizontal overflow of the page (only a table's own scroller may
scroll), every image loaded, every link resolving, the recommended candidate named in the
decision summary.  A screenshot of every page and width is kept under ``tmp_path``.

The interactive views (plotly, WebGL in SwiftShader): the 3-D view draws a WebGL canvas from the
one shared plotly.js and no request leaves the machine; the mouse (Chrome's input events, the
3-D view picking in WebGL) over a known flown point in the profile and in the 3-D view shows
its flight CSV values; the profile draws an airspace volume over the stretch the route passes
over; a decision-table row selects its candidate in every view; without JavaScript and in print
the PNG figures show.
"""

import json
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pandas as pd
import pytest

from plan_then_fly.cli import main

HERE = Path(__file__).parent / "scenarios"
WIDTHS_PX = (1400, 390)


def _driver(javascript: bool = True):
    """Headless Chromium: WebGL in software (SwiftShader) for the 3-D view, every network request
    logged (the performance log), JavaScript off when ``javascript`` is False."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    assert browser and driver, "needs Debian's chromium and chromium-driver (.ci/run installs them)"
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", "--allow-file-access-from-files", "--enable-unsafe-swiftshader"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    if not javascript:
        options.add_experimental_option("prefs", {"profile.managed_default_content_settings.javascript": 2})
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


def _viewport(browser, width_px: int, height_px: int, mobile: bool | None = None) -> None:
    # the exact CSS width (a desktop window has a minimum size); below 600 px as a phone, where
    # the page's viewport tag decides the layout width, unless ``mobile`` says otherwise
    browser.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": width_px, "height": height_px, "deviceScaleFactor": 1,
        "mobile": width_px < 600 if mobile is None else mobile})


def _show(browser, page: Path, width_px: int, mobile: bool | None = None) -> None:
    _viewport(browser, width_px, 900, mobile)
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
    if width_px < 600:   # a desktop window as narrow, less its vertical scrollbar (15 px)
        _show(browser, reports / page, width_px - 15, mobile=False)
        assert _overflow_px(browser) <= 0, f"{page} is wider than a {width_px} px desktop window"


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


# -- the interactive views (plan_then_fly/report/interactive.py, views.js) ----------------------
LOCAL = ("file://", "data:", "blob:", "about:")


def _views(browser, page: Path, width_px: int = 1400) -> None:
    """Open ``page`` and wait until views.js has drawn its three plots."""
    from selenium.webdriver.support.wait import WebDriverWait

    _show(browser, page, width_px)
    WebDriverWait(browser, 90).until(
        lambda d: d.execute_script("return !!(window.ptfViews && window.ptfViews.ready)"))


def _requests(browser) -> list[str]:
    """The URLs the page asked for since the last call (chromedriver's performance log)."""
    entries = (json.loads(e["message"])["message"] for e in browser.get_log("performance"))
    return [e["params"]["request"]["url"] for e in entries if e["method"] == "Network.requestWillBeSent"]


@pytest.mark.parametrize("page", ["tiny/report.html", "walled/report.html"])
def test_3d_view_renders_from_the_shared_plotly_without_the_network(reports, browser, tmp_path, page):
    from plan_then_fly.report.interactive import plotly_js_name

    _requests(browser)                                   # forget the earlier pages' requests
    _views(browser, reports / page)
    canvases = browser.execute_script(
        "return [...document.querySelectorAll('#ptf-3d canvas')].map(c => [c.width, c.height,"
        " !!(c.getContext('webgl2') || c.getContext('webgl'))])")
    assert any(w > 0 and h > 0 and gl for w, h, gl in canvases), canvases   # a WebGL canvas drawn
    assert browser.execute_script("return document.querySelector('#ptf-3d .no-webgl') === null")
    urls = _requests(browser)
    assert any(u.endswith("/" + plotly_js_name()) for u in urls)
    assert urls and all(u.startswith(LOCAL) for u in urls), [u for u in urls if not u.startswith(LOCAL)]
    # one plotly.js for the whole folder, none inside a scenario's report
    assert (reports / plotly_js_name()).is_file() and not list(reports.glob("*/*.js"))
    size = (reports / page).stat().st_size
    assert size <= 1_500_000, f"{page} weighs {size} bytes with its data"
    # each plot's legend clear of plotly's toolbar above it (both top right)
    overlaps = browser.execute_script("""
        return ['ptf-3d', 'ptf-map', 'ptf-profile'].map(id => {
          const el = document.getElementById(id), m = el.querySelector('.modebar'), l = el.querySelector('.legend');
          const a = m.getBoundingClientRect(), b = l.getBoundingClientRect();
          return [id, Math.max(0, Math.min(a.right, b.right) - Math.max(a.left, b.left)) *
                      Math.max(0, Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top))]; });""")
    assert all(area == 0 for _, area in overlaps), overlaps
    _screenshot(browser, tmp_path / f"{page.replace('/', '-')}-views.png", 1400)


# The screen position of a trace's point: in the profile from its axes (l2p + the plot area's
# offset), in the 3-D view through the scene's camera matrices (column-major, as gl-matrix keeps
# them) applied to the point scaled by the scene's dataScale, as plotly places 3-D annotations.
_SCREEN_XY = """
    const gd = document.getElementById(arguments[0]), i = arguments[1], k = arguments[2];
    const t = gd.data[i], r = gd.getBoundingClientRect(), L = gd._fullLayout;
    if (!t.z) { return [r.left + L.xaxis._offset + L.xaxis.l2p(t.x[k]), r.top + L.yaxis._offset + L.yaxis.l2p(t.y[k])]; }
    const sc = L.scene._scene, cp = sc.glplot.cameraParams, ds = sc.dataScale, s = L._size;
    const mul = (m, v) => [0, 1, 2, 3].map(j => m[j] * v[0] + m[4 + j] * v[1] + m[8 + j] * v[2] + m[12 + j] * v[3]);
    const p = mul(cp.projection, mul(cp.view, mul(cp.model, [t.x[k] * ds[0], t.y[k] * ds[1], t.z[k] * ds[2], 1])));
    return [r.left + s.l + 0.5 * (1 + p[0] / p[3]) * s.w, r.top + s.t + 0.5 * (1 - p[1] / p[3]) * s.h];
"""


def _hover_text(browser, plot: str, label: str, t_s: float) -> tuple[int, list, str]:
    """Move the mouse (Chrome's own input events, no plotly call) onto the point of candidate
    ``label``'s flown trace whose time is ``t_s`` and return how many points off the one plotly
    hovered is, that point's customdata row and the hover label's text as plotly drew it.  The
    planned curves, which lie under the flown one, are hidden first (as a click on their legend
    entries does); the pixels around the point are tried until the profile hovers exactly that
    point; the 3-D view picks by rendering and its flown points (0.05 s, ~1 m apart) share
    pixels, so there the first flown point under the mouse is taken."""
    import time

    i, k = browser.execute_script("""
        const gd = document.getElementById(arguments[0]);
        const i = gd.data.findIndex(t => t.name === 'flown' && (t.meta === arguments[1] || gd.id === 'ptf-profile'));
        const k = gd.data[i].customdata.findIndex(r => r[4] === arguments[2]);
        const planned = gd.data.map((t, j) => t.name === 'planned' ? j : -1).filter(j => j >= 0);
        window.ptfHovered = null;
        gd.on('plotly_hover', e => { window.ptfHovered = [e.points[0].curveNumber, e.points[0].pointNumber]; });
        return Plotly.restyle(gd, {visible: 'legendonly'}, planned).then(() => [i, k]);
    """, plot, label, t_s)
    assert k >= 0, f"no drawn point at t = {t_s} s"
    browser.execute_script("document.getElementById(arguments[0]).scrollIntoView()", plot)
    x, y = browser.execute_script(_SCREEN_XY, plot, i, k)
    seen = []
    for dx, dy in [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1), (2, 0), (-2, 0)]:
        browser.execute_cdp_cmd("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x + dx, "y": y + dy})
        deadline = time.monotonic() + 3.0
        while browser.execute_script("return window.ptfHovered") is None and time.monotonic() < deadline:
            time.sleep(0.05)
        hovered = browser.execute_script("return window.ptfHovered")
        if hovered is not None and hovered[0] == i and (hovered[1] == k or plot == "ptf-3d"):
            row, text = browser.execute_script(
                "const gd = document.getElementById(arguments[0]);"
                "return [gd.data[arguments[1]].customdata[arguments[2]],"
                " [...gd.querySelectorAll('.hovertext')].map(e => e.textContent).join(' | ')]",
                plot, i, hovered[1])
            return hovered[1] - k, row, text
        seen.append(hovered)
        browser.execute_script("window.ptfHovered = null")
    raise AssertionError(f"the mouse at ({x:.0f}, {y:.0f}) px never hovered point {k} of trace {i}: {seen}")


@pytest.mark.parametrize("plot", ["ptf-profile", "ptf-3d"])
def test_hover_shows_the_flight_csv_values_of_a_known_point(reports, browser, plot):
    """A real mouse hover (Chrome's input events; the 3-D view picks in WebGL, SwiftShader) at the
    recommended candidate's flown point of least clearance (always drawn): the label plotly shows
    carries that row of flights/<label>.csv (the 3-D view: the row under the mouse, at most a few
    rows away), each value to its rounding."""
    import re

    candidates = pd.read_csv(reports / "tiny" / "candidates.csv")
    rec = candidates.loc[candidates["recommended"], "label"].iloc[0]
    flight = pd.read_csv(reports / "tiny" / "flights" / f"{rec}.csv")
    target = flight.loc[flight["agl_m"].idxmin()]
    _views(browser, reports / "tiny" / "report.html")     # the recommended candidate's profile
    off, data, text = _hover_text(browser, plot, rec, round(float(target["t_s"]), 2))
    assert off == 0 if plot == "ptf-profile" else abs(off) <= 10, off
    shown = {k: float(re.search(rf"{k} (-?[\d.]+) {u}", text).group(1)) for k, u in
             (("along", "km"), ("altitude", "m"), ("clearance", "m"), ("bank", "deg"), ("time", "s"))}
    row = flight.iloc[int(np.argmin(np.abs(flight["t_s"].to_numpy() - shown["time"])))]
    assert text.startswith(f"{rec} flown"), text
    assert shown["along"] == pytest.approx(row["along_track_m"] / 1000.0, abs=0.0005 + 1e-9)
    assert shown["altitude"] == pytest.approx(row["z_m"], abs=0.05 + 1e-9)
    assert shown["clearance"] == pytest.approx(row["agl_m"], abs=0.05 + 1e-9)
    assert shown["bank"] == pytest.approx(row["roll_deg"], abs=0.05 + 1e-9)
    assert shown["time"] == pytest.approx(row["t_s"], abs=0.005 + 1e-9)
    assert abs(row["t_s"] - target["t_s"]) <= 10 * 0.05 + 1e-9
    assert data == [shown[k] for k in ("along", "altitude", "clearance", "bank", "time")]


def test_the_profile_draws_each_volume_the_route_passes_over(browser, tmp_path):
    """A page of the tiny scenario with a circular volume over its straight route (no planning,
    no flight): the profile draws the volume's extent over the along-track interval
    :func:`plan_then_fly.report.scene.airspace_profile` found, with a legend entry."""
    import dataclasses

    from plan_then_fly.report import html, interactive
    from planner.path.airspace import Volume
    from planner.scenario.load import load_scenario

    s = load_scenario(HERE / "tiny.toml")
    zone = Volume("zone", centre_m=(1000.0, 1000.0), radius_m=200.0, floor_agl_m=20.0, top_m=380.0)
    s = dataclasses.replace(s, airspace=(zone,))
    line = np.c_[np.linspace(200.0, 1800.0, 33), np.full(33, 1000.0), np.full(33, 300.0)]
    data = interactive.scene(s, ["A"], [line], {}, (), "A")
    (vol,) = data["candidates"][0]["airspace"]
    (iv,) = vol["intervals"]
    assert (iv["s_km"][0], iv["s_km"][-1]) == (0.6, 1.0)  # x from 800 to 1200 m, the route from 200 m
    page = tmp_path / "one" / "report.html"
    page.parent.mkdir()
    page.write_text(html.page("one", [interactive.section(data)]), encoding="utf-8")
    interactive.write_shared(tmp_path)
    _views(browser, page)
    drawn = browser.execute_script("""
        const gd = document.getElementById('ptf-profile');
        const t = gd.data.find(t => t.meta === 'airspace zone');
        return [t.x.filter(v => v !== null), t.y.filter(v => v !== null), t.fill,
                [...gd.querySelectorAll('.legendtext')].map(e => e.textContent)];
    """)
    x, y, fill, legend = drawn
    assert fill == "toself" and "airspace (no-fly)" in legend
    assert (min(x), max(x)) == (0.6, 1.0)
    assert max(y) == 380.0 and min(y) == min(iv["floor_m"])
    # the AGL floor follows the ground under the track (s rounded to 1 m: ~0.1 m on the hill's flank)
    ground = s.terrain.height_m(1000.0 * np.asarray(iv["s_km"]) + 200.0, np.full(len(iv["s_km"]), 1000.0))
    assert iv["floor_m"] == pytest.approx(list(ground + 20.0), abs=0.2)
    assert np.ptp(ground) > 1.0                             # over the hill: the floor is not flat


def test_a_decision_row_selects_its_candidate_in_every_view(reports, browser, tmp_path):
    from selenium.webdriver.support.wait import WebDriverWait

    candidates = pd.read_csv(reports / "tiny" / "candidates.csv")
    rec = candidates.loc[candidates["recommended"], "label"].iloc[0]
    other = next(lab for lab in candidates["label"] if lab != rec)
    _views(browser, reports / "tiny" / "report.html")
    title = browser.find_element("id", "ptf-profile-title")
    assert f"{rec} (recommended)" in title.text
    browser.find_element("css selector", f".decision tr[data-candidate='{other}']").click()
    WebDriverWait(browser, 30).until(lambda d: title.text.endswith(f"candidate {other}"))
    for plot in ("ptf-3d", "ptf-map"):
        widths = dict(browser.execute_script(
            "return document.getElementById(arguments[0]).data.filter(t => t.name === 'planned')"
            ".map(t => [t.meta, t.line.width])", plot))
        assert set(widths) == set(candidates["label"])
        assert widths[other] > max(w for lab, w in widths.items() if lab != other), (plot, widths)
    marked = browser.execute_script(
        "return [...document.querySelectorAll('tr.sel')].map(r => r.getAttribute('data-candidate'))")
    assert marked and set(marked) == {other}              # its decision and metrics rows
    assert browser.find_element("id", "ptf-candidate").get_attribute("value") == other
    _screenshot(browser, tmp_path / "tiny-selected.png", 1400)


def test_without_javascript_and_in_print_the_png_figures_show(reports, tmp_path):
    page = reports / "tiny" / "report.html"
    driver = _driver(javascript=False)
    try:
        driver.get(page.as_uri())
        state = driver.execute_script(
            "const v = document.getElementById('ptf-views'), n = document.querySelector('noscript p');"
            "return [window.ptfViews === undefined, v.getBoundingClientRect().height, n && n.textContent,"
            " [...document.images].map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0])]")
        ran, views_height, note, images = state
        assert ran and views_height == 0 and "need JavaScript" in note
        assert {"map.png", "paths3d.png", "profiles.png"} <= {src for src, ok in images if ok}
        assert all(ok for _, ok in images)
    finally:
        driver.quit()
    # printed with JavaScript: the PNGs, not the interactive plots
    browser = _driver()
    try:
        browser.get(page.as_uri())
        browser.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": "print"})
        shown = browser.execute_script(
            "return [getComputedStyle(document.getElementById('ptf-views')).display,"
            " [...document.images].every(i => getComputedStyle(i).display !== 'none')]")
        assert shown == ["none", True]
    finally:
        browser.quit()
