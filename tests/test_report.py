"""The HTML report, checked in headless Chromium (Debian's chromium + chromium-driver)."""

import os
import shutil

import pytest

from granucol.cases import load_case
from granucol.report import render_html, run_sections

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def report_file(tmp_path_factory):
    case = load_case().with_overrides({"material.model": "elastic"})  # fast FEM sections
    sections = run_sections(case, quick=True)
    path = tmp_path_factory.mktemp("report") / "report.html"
    path.write_text(render_html(case, sections), encoding="utf-8")
    return path, sections


def test_report_is_self_contained_and_has_the_reproduction_table(report_file):
    path, sections = report_file
    text = path.read_text(encoding="utf-8")
    assert "<img src='data:image/png;base64," in text
    assert "http://" not in text and "https://" not in text  # nothing to fetch
    assert "Thesis numbers against ours" in text and "Fig 6.18" in text
    assert sum(len(s.figures) for s in sections) >= 3


@pytest.mark.skipif(not (CHROMIUM and CHROMEDRIVER) and not os.environ.get("CI"),
                    reason="chromium and chromedriver are installed by .ci/run")
def test_report_in_headless_chromium(report_file, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_OFFLINE", "true")  # never let Selenium Manager download anything
    path, _ = report_file
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--window-size=1200,900",
                 f"--user-data-dir={tmp_path / 'profile'}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    try:
        driver.get(path.as_uri())
        assert driver.title.startswith("granucol report")
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert errors == []
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth]);")
        assert images and all(done and width > 0 for done, width in images)
        shot = tmp_path / "shot.png"
        driver.save_screenshot(str(shot))
    finally:
        driver.quit()
    import matplotlib.image as mpimg

    pixels = mpimg.imread(shot)
    assert pixels.std() > 0.05  # not blank
