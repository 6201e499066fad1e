"""The HTML report, checked in headless Chromium (Debian's chromium + chromium-driver)."""

import os
import shutil

import numpy as np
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


@pytest.mark.parametrize("entry", [("granucol.report.sections:no_such_section", "Missing"),
                                   None])
def test_a_section_that_cannot_be_found_is_an_error(monkeypatch, entry):
    from granucol import report

    monkeypatch.setattr(report, "SECTIONS", [*report.SECTIONS, entry])
    started = []
    with pytest.raises(report.SectionNotFound, match="cannot be found"):
        report.run_sections(load_case(), quick=True, on_section=started.append)
    assert started == []  # found out before any analysis runs


def test_sections_are_a_plain_list_of_functions_without_import_strings():
    import ast
    import inspect

    from granucol import report

    assert all(callable(func) and isinstance(title, str) for func, title in report.SECTIONS)
    for module in {inspect.getmodule(func) for func, _ in report.SECTIONS}:
        tree = ast.parse(inspect.getsource(module))
        imported = [n for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                    for n in node.names if n.name.startswith("_")]
        assert imported == [], f"{module.__name__} imports private helpers {imported}"
        assert "importlib" not in inspect.getsource(module)


def test_fig_6_20_labels_the_fem_points_fem_not_measured(report_file):
    _, sections = report_file
    mob = next(s for s in sections if s.title.startswith("Mobilization force by FEM"))
    fig = next(f for caption, f in mob.figures if caption.startswith("Fig 6.20"))
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().texts]
    assert "FEM (elastic)" in labels and "measured" not in " ".join(labels)
    # the FEM points lie near the Janssen line (elastic: a few percent above it, docs)
    line, points = ax.get_lines()[0], ax.get_lines()[1]
    ratio = np.asarray(points.get_ydata()) / np.asarray(line.get_ydata())
    assert np.all((ratio > 0.9) & (ratio < 1.2))


def _section(sections, start):
    return next(s for s in sections if s.title.startswith(start))


def _section_images(text, title):
    """The PNGs embedded under the section's heading, decoded."""
    import base64
    import html
    import io
    import re

    import matplotlib.image as mpimg

    start = text.index(f"<h2>{html.escape(title)}</h2>")
    end = text.find("<h2", start + 4)
    uris = re.findall(r"<img src='data:image/png;base64,([^']+)'", text[start:end])
    return [mpimg.imread(io.BytesIO(base64.b64decode(u)), format="png") for u in uris]


def test_history_section_figures_decode_and_its_numbers_are_physical(report_file):
    path, sections = report_file
    sec = _section(sections, "Mobilization after a load history")
    images = _section_images(path.read_text(encoding="utf-8"), sec.title)
    assert len(images) == len(sec.figures) == 6  # 4, the held-column map and the held column
    assert all(img.ndim == 3 and img.shape[0] > 100 and img.std() > 0.02 for img in images)
    assert "coarse" in sec.text and "3 to 5" in sec.text  # says the mesh is coarse, and the gap
    row = next(r for r in sec.rows if r.reference == "6.3.3")
    assert row.thesis == "3 to 5" and "cap" in row.quantity
    # a preloaded cap column reloads elastically: more than its virgin (support-model) force,
    # never more than the elastic column needs
    assert 1.2 < float(row.ours) < 1.6
    comparison = next(body for caption, _, body in sec.tables if caption.startswith("Against"))
    by_name = {r[0]: r for r in comparison}
    elastic = float(by_name["FE elastic, support model (no history)"][2])
    assert 1.0 < elastic < 1.1  # the elastic FE a few percent above Janssen (docs)
    cap_after = float(by_name["FE cap, largest after a preload"][1])
    elastic_after = float(by_name["FE elastic, largest after a preload"][1])
    assert cap_after == pytest.approx(elastic_after, rel=0.02)
    # a full release of these models locks nothing in
    sweep = sec.tables[0][2]
    assert all(abs(float(r[3])) < 1e-9 and abs(float(r[6])) < 1e-9 for r in sweep)


def test_dem_section_from_the_stored_run(report_file):
    path, sections = report_file
    sec = _section(sections, "Discrete element cross-check")
    images = _section_images(path.read_text(encoding="utf-8"), sec.title)
    assert len(images) == len(sec.figures) == 3
    assert all(img.std() > 0.02 for img in images)
    assert "stored" in sec.text and "granucol report --dem" in sec.text
    assert sec.rows == []  # nothing of the stored run was computed in this run
    header, body = sec.tables[0][1], sec.tables[0][2]
    fem = [float(r[header.index("FEM elastic [N]")]) for r in body]
    dem = [float(r[header.index("DEM F_mob [N]")]) for r in body]
    janssen = [float(r[header.index("Janssen, mu K assumed [N]")]) for r in body]
    assert np.all(np.diff(fem) > 0) and np.all(np.diff(dem) > 0)  # grows with L
    # the elastic FE with K = nu / (1 - nu) is near Janssen's law with the same mu K
    assert np.allclose(fem, janssen, rtol=0.3)


def test_coarse_graining_section_from_the_stored_study(report_file):
    path, sections = report_file
    sec = _section(sections, "The way to the real grains")
    assert sec.rows == []  # a stored study: nothing of it was computed in this run
    assert "granucol dem coarse-grain" in sec.text
    from granucol.studies.coarse_graining import STORED, stored_study

    studies = [name for name in STORED if stored_study(name) is not None]
    assert "smooth" in studies
    assert len(sec.tables) == 2 * len(studies)  # per study: each diameter, the extrapolation
    for k in range(len(studies)):
        per_diameter, extrapolated = sec.tables[2 * k][2], sec.tables[2 * k + 1][2]
        grains = [float(r[2]) for r in per_diameter]
        assert grains == sorted(grains)  # largest grains first: fewest of them
        assert {r[0] for r in extrapolated} >= {"effective mu K of the push", "F_mob [N]"}
        for row in extrapolated:
            if row[1] == "-":
                continue
            value, interval = float(row[1]), row[2].strip("[]").split(", ")
            assert float(interval[0]) < value < float(interval[1])
    images = _section_images(path.read_text(encoding="utf-8"), sec.title)
    assert len(images) == len(sec.figures) == len(studies)
    assert all(img.std() > 0.02 for img in images)


@pytest.mark.slow  # a Janssen test and three pushes of 20-60 grains: about 25 s
def test_full_dem_cross_check_puts_its_numbers_in_the_table():
    from granucol import dem
    from granucol.report.sections.dem import dem_section

    if not dem.available():
        pytest.skip("LAMMPS is not installed")
    case = load_case("alumina-pmma", {"column.radius": "12 mm", "column.length": "40 mm",
                                      "loading.direction": "up", "history.bottom": "free"})
    sec = dem_section(case, full=True)
    assert "computed in this run" in sec.text
    (row,) = sec.rows
    assert row.thesis == "3 to 5" and float(row.ours) > 0
    body = sec.tables[0][2]
    assert len(body) == 3 and all(float(r[2]) > 0 for r in body)


def test_report_dem_without_lammps_exits_2_before_any_section(cli, tmp_path, monkeypatch):
    from granucol import dem

    def missing():
        raise dem.LammpsMissing()

    monkeypatch.setattr(dem, "load_lammps", missing)
    code, out, err = cli("report", "--dem", "--quick", "--out", str(tmp_path))
    assert code == 2 and "pip install 'granucol[dem]'" in err
    assert not (tmp_path / "report.html").exists()


def _inputs_table(text):
    import html
    import re

    part = text.split("<h2>Inputs</h2>")[1].split("<h2>Versions</h2>")[0]
    return [(html.unescape(k), html.unescape(v))
            for k, v in re.findall(r"<tr><td>(.*?)</td><td>(.*?)</td></tr>", part)]


def test_inputs_table_names_the_mesh_each_fe_section_ran_and_no_python_none(report_file):
    path, sections = report_file
    rows = _inputs_table(path.read_text(encoding="utf-8"))
    assert rows and all(v not in ("None", "[]") for _, v in rows)
    keys = [k for k, _ in rows]
    assert "mesh.nr" not in keys and "mesh.nz" not in keys  # unset: each analysis its own
    meshes = {k.removeprefix("mesh (nr x nz), "): v for k, v in rows
              if k.startswith("mesh (nr x nz)")}
    # the quick report's meshes, each as its section ran it and states it in its text
    assert meshes == {"FEM long elastic column": "10 x 70 Q4",
                      "FEM uniaxial strain test": "10 x 12 Q4",
                      "Mobilization force by FEM": "15 x 25 Q4"}
    assert "10 x 70 Q4" in _section(sections, "FEM long elastic column").text
    assert "mesh 15 x 25" in _section(sections, "Mobilization force by FEM").text
    # listed with the other mesh keys, which are still there
    at = keys.index("mesh.element")
    assert keys[at - 3:at] == [f"mesh (nr x nz), {m}" for m in meshes]


def test_inputs_table_keeps_a_mesh_the_case_sets():
    from granucol.report.model import Section, mesh_text

    case = load_case().with_overrides({"mesh.nr": 20, "mesh.nz": 40,
                                       "mesh.integration": "reduced"})
    sec = Section("FE", meshes=[("FE", mesh_text(20, 40, "q4", "reduced"))])
    rows = dict(_inputs_table(render_html(case, [sec])))
    assert rows["mesh.nr"] == "20" and rows["mesh.nz"] == "40"
    assert rows["mesh (nr x nz), FE"] == "20 x 40 Q4 reduced"
    assert "None" not in rows.values()


def test_report_counts_figures_in_the_number_they_take(cli, tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    from granucol import report
    from granucol.report.model import Section

    def sections(case, quick=False, on_section=None, dem=False):
        return [Section("one", figures=[("a", plt.figure())]), Section("none"),
                Section("two", figures=[("b", plt.figure()), ("c", plt.figure())])]

    monkeypatch.setattr(report, "run_sections", sections)
    code, out, err = cli("report", "--out", str(tmp_path))
    assert code == 0, err
    lines = out.splitlines()
    assert lines[:3] == ["  one: 1 figure (0.0 s)", "  none: 0 figures (0.0 s)",
                         "  two: 2 figures (0.0 s)"]


def test_frictionless_wall_sections_warn_nothing_and_keep_the_top_stress():
    import warnings

    from granucol.report.sections.fem import fem_long_column_section
    from granucol.report.sections.fourier_bessel import fourier_bessel_section

    case = load_case().with_overrides({"wall.mu": 0.0, "material.model": "elastic"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fb = fourier_bessel_section(case, quick=True)
        fe = fem_long_column_section(case, quick=True)
        page = render_html(case, [fb, fe])
    assert "Frictionless wall: mu_close 0-10 cm at most 0 before" in fb.text
    assert "nan" not in fb.text + fe.text and "nan %" not in page
    # no wall friction: every section carries the top stress, sigma_z = sigma_0 (Janssen,
    # a = 0); the K(z) iteration has nothing to correct
    assert all(r.quantity != "FE vs Fourier-Bessel: wall shear (max / L2)" for r in fe.rows)
    profiles = next(f for caption, f in fe.figures if caption.startswith("Section mean"))
    section, wall = profiles.axes
    for line in section.get_lines():  # FE and Fourier-Bessel
        np.testing.assert_allclose(line.get_ydata(), 0.1, rtol=1e-9)
    by_label = {line.get_label(): np.asarray(line.get_ydata()) for line in wall.get_lines()}
    np.testing.assert_allclose(by_label["FE $\\tau_w$"], 0.0, atol=1e-12)
    # the wall's radial stress of a laterally confined elastic column: nu / (1 - nu) sigma_0
    np.testing.assert_allclose(by_label["FE $\\sigma_r(R)$"], 0.32 / 0.68 * 0.1, rtol=1e-9)


def test_a_section_that_does_not_converge_exits_3_naming_it(cli, tmp_path, monkeypatch):
    from granucol import report
    from granucol.errors import ConvergenceError
    from granucol.report.model import Section

    def fine(case, quick=False):
        return Section("fine")

    def stuck(case, quick=False):
        raise ConvergenceError("Newton did not converge at t = 0.5")

    monkeypatch.setattr(report, "SECTIONS", [(fine, "Fine"), (stuck, "Stuck section")])
    code, out, err = cli("report", "--out", str(tmp_path / "r"))
    assert code == 3
    assert err.strip().splitlines() == [
        "error: report section 'Stuck section': Newton did not converge at t = 0.5"]
    assert not (tmp_path / "r").exists()  # nothing written


def test_material_point_section_names_the_cap_r_the_material_runs():
    """With material.k0_nc the section prints the solved R (not the case's 1.4), and that R
    gives the material's oedometric loading ratio k0_nc (the confined test's sigma_r/sigma_z)."""
    from granucol import constitutive
    from granucol.constitutive import driver
    from granucol.report.sections.material_point import material_point_section

    case = load_case("alumina-pmma", {"material.k0_nc": 0.47, "material.nu": 0.2})
    material = constitutive.from_case(case, "cap")
    text = material_point_section(case, quick=True).text
    assert f"R = {material.R:.4g} (R solved for material.k0_nc = 0.47" in text
    assert "R = 1.4" not in text
    oedo = driver.oedometer(material, 0.01, 20)
    loaded = np.argmax(-oedo.stress[:, 1])
    ratio = oedo.stress[loaded, 0] / oedo.stress[loaded, 1]
    assert ratio == pytest.approx(0.47, rel=0.02)


def test_gap_section_holds_the_side_by_side_table_and_the_verdict(report_file):
    path, sections = report_file
    sec = _section(sections, "Why the experiments are 3-5 x the models")
    caption, header, body = sec.tables[0]
    assert header[-1] == "/ support model"
    mechanisms = {r[0] for r in body}
    assert mechanisms == {"support model", "held column", "dilating wall", "DEM"}
    # Janssen's support row is the reference itself; every ratio is sigma_load / reference
    janssen = next(r for r in body if r[1] == "Janssen (eq 6.7)")
    assert float(janssen[5]) == 1.0
    ref = float(janssen[4])
    for r in body:
        if r[4] and r[5]:
            assert float(r[5]) == pytest.approx(float(r[4]) / ref, rel=5e-3)  # 3 digits
    verdicts = {r[0]: r for r in sec.tables[1][2]}
    assert verdicts["support model"][2] == "no"
    row = next(r for r in sec.rows if r.reference == "section 6.3.3")
    assert row.thesis == "3-5 x"
    assert len(_section_images(path.read_text(encoding="utf-8"), sec.title)) == 1
