"""report.html in a real headless browser (Debian's chromium + chromedriver, via selenium):
it renders, every figure loads, the console has no errors.

`make test-browser` installs the browser and selenium and runs this; without them the test
is skipped, saying what is missing.
"""

import shutil

import pytest

from maglevsim.paper.report import draw_figures, write_report
from maglevsim.paper.reproduce import StudySettings, check_claims, run_study

pytestmark = pytest.mark.browser

_CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
_DRIVER = shutil.which("chromedriver")


def _driver():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (make test-browser installs it: "
                    "pip install '.[browser]')")
    if _CHROMIUM is None or _DRIVER is None:
        pytest.skip("no headless browser: Debian's chromium and chromium-driver are not "
                    "installed (make test-browser installs them)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = _CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(_DRIVER), options=opts)


def test_report_html_in_a_browser(tmp_path):
    driver = _driver()
    try:
        settings = StudySettings(speed_ratios=(0.2, 0.6), fig5_speeds=(60.0, 100.0),
                                 fig9_speeds=(100.0,), n_modes=2, psd_record=1.0,
                                 figures=("fig4", "fig5", "fig7", "fig9"), variants=False,
                                 from_rest=False)
        study = run_study("cai-chen-corrected", settings)
        figs = draw_figures(study, tmp_path / "cai-chen-corrected")
        for reading, sub in study.readings.items():
            figs.update({f"{k}-{reading}": v for k, v in
                         draw_figures(sub, tmp_path / "cai-chen-corrected",
                                      suffix=f"-{reading}").items()})
        _, html = write_report({"cai-chen-corrected": study},
                               {"cai-chen-corrected": check_claims(study)},
                               {"cai-chen-corrected": figs}, tmp_path)
        driver.get(html.as_uri())
        assert driver.execute_script("return document.readyState") == "complete"
        assert "maglevsim reproduction" in driver.title
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])")
        assert len(images) == len(figs) >= 6
        for alt, complete, width in images:
            assert complete and width > 100, f"figure {alt!r} did not load"
        assert driver.execute_script("return document.querySelectorAll('table').length") >= 3
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert errors == []
    finally:
        driver.quit()
