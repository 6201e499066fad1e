"""Decks and verify that cannot mislead: refusals, travel within the tube, CAX4R, exit codes,
gravity, zero friction, the wedge correction and surface-to-surface contact."""

import json
import math

import numpy as np
import pytest

from granucol import load_case
from granucol.errors import InputError
from granucol.export import ContactSettings, export_problem
from granucol.export.inp import parse
from granucol.validation import calculix as vc

SMALL = ["--set", "mesh.nr=4", "--set", "mesh.nz=6"]
needs_ccx = pytest.mark.usefixtures("ccx")  # tests/export/conftest.py


def _one_line_exit_2(cli, tmp_path, *args):
    out = tmp_path / "out"
    code, stdout, stderr = cli(*args, "--json", "--out", str(out))
    assert code == 2 and stdout == "", stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert not out.exists()
    return lines[0]


# ------------------------------------------------------------------ materials the dialect lacks


@pytest.mark.parametrize("problem", ["uniaxial-strain", "mobilization"])
@pytest.mark.parametrize("model", [[], ["--model", "drucker-prager"], ["--model", "cap-thesis"]])
def test_calculix_refuses_a_material_it_lacks(cli, tmp_path, problem, model):
    line = _one_line_exit_2(cli, tmp_path, "fem", "export", problem, "--dialect", "calculix",
                            *SMALL, *model)
    assert "material.model" in line and "--set material.model=elastic" in line


def test_substitution_only_when_asked_and_said(cli, tmp_path):
    code, stdout, stderr = cli("fem", "export", "uniaxial-strain", "--dialect", "calculix",
                               *SMALL, "--substitute-elastic", "--json", "--out", str(tmp_path))
    assert code == 0, stderr
    data = json.loads(stdout)
    assert data["model"] == "elastic" and data["model_asked"] == "cap"
    assert any("elastic part only" in n for n in data["notes"])
    text = (tmp_path / "uniaxial-strain.inp").read_text()
    kws = [b.keyword for b in parse(text)]
    assert "CAP PLASTICITY" not in kws and "elastic part only" in text
    # the elastic deck asked for directly is the same but for the comments saying so
    code, stdout, _ = cli("fem", "export", "uniaxial-strain", "--dialect", "calculix", *SMALL,
                          "--set", "material.model=elastic")
    strip = [ln for ln in text.splitlines() if not ln.startswith("**")]
    assert strip == [ln for ln in stdout.splitlines() if not ln.startswith("**")]


def test_abaqus_keeps_the_cap():
    deck = export_problem(load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 6}),
                          "mobilization", "abaqus")
    assert "CAP PLASTICITY" in [b.keyword for b in parse(deck.text)]
    assert deck.info["model"] == "cap"


# ------------------------------------------------------------------ load history


@pytest.mark.parametrize(("key", "value"), [("history.preload", "0.05MPa"),
                                            ("history.bottom", "free")])
def test_mobilization_deck_refuses_a_history(cli, tmp_path, key, value):
    line = _one_line_exit_2(cli, tmp_path, "fem", "export", "mobilization", *SMALL,
                            "--set", f"{key}={value}")
    assert line.startswith(f"error: {key}:")


def test_history_without_preload_is_the_plain_deck():
    """release without a preload releases nothing: the same push as no history at all."""
    base = load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 6})
    plain = export_problem(base, "mobilization", "abaqus").text
    released = export_problem(base.with_overrides({"history.release": 0.5}), "mobilization",
                              "abaqus").text
    assert plain == released


# ------------------------------------------------------------------ platen travel and the tube


def _tube_range(text, dialect):
    blocks = parse(text)
    if dialect == "abaqus":
        seg = next(b for b in blocks if b.keyword == "SURFACE" and b.params.get("TYPE") ==
                   "SEGMENTS")
        ys = [float(r[2]) for r in seg.data]
    else:
        tube = next(b for b in blocks if b.keyword == "NODE" and b.params.get("NSET") ==
                    "TUBE_NODES")
        ys = [float(r[2]) for r in tube.data]
    return min(ys), max(ys)


@pytest.mark.parametrize(("dialect", "extra"), [("abaqus", {}),
                                                ("calculix", {"substitute_elastic": True})])
@pytest.mark.parametrize("direction", ["down", "up"])
def test_the_tube_reaches_beyond_the_platen_travel(dialect, extra, direction):
    """The column, pushed by the whole travel, still slides on the tube (cap: 28 mm travel)."""
    case = load_case("alumina-pmma", {"loading.direction": direction})
    deck = export_problem(case, "mobilization", dialect, **extra)
    travel, L = deck.info["displacement"], case.column.length
    lo, hi = _tube_range(deck.text, dialect)
    if direction == "down":  # the column moves down (-y): its bottom end reaches y = -travel
        assert lo <= -travel - 0.1 * L + 1e-9
    else:
        assert hi >= L + travel + 0.1 * L - 1e-9


def test_substituted_travel_follows_the_elastic_material():
    """A cap case written as elastic pushes 3 x the elastic shortening, not the cap's 31.7 mm."""
    cap = load_case("alumina-pmma")
    sub = export_problem(cap, "mobilization", "calculix", substitute_elastic=True)
    elastic = export_problem(cap.with_overrides({"material.model": "elastic"}), "mobilization",
                             "calculix")
    assert sub.info["displacement"] == pytest.approx(elastic.info["displacement"], rel=1e-12)
    # 3 sigma L / M at the Janssen load (closed form of the elastic shortening)
    m = cap.material
    M = m.E * (1 - m.nu) / ((1 + m.nu) * (1 - 2 * m.nu))
    assert sub.info["displacement"] < 3 * 0.1 * cap.column.length / M  # below the surcharge's
    cap_deck = export_problem(cap, "mobilization", "abaqus")
    assert cap_deck.info["displacement"] > 10 * sub.info["displacement"]  # the cap compacts


@needs_ccx
def test_substituted_cap_deck_gives_the_elastic_mobilization_force(cli, tmp_path):
    """ccx on the CLI's substituted deck: the elastic sliding force (was 12.9 % low)."""
    from granucol.mobilization import fem_mobilization

    sets = ["--set", "mesh.nr=12", "--set", "mesh.nz=20"]
    code, _, stderr = cli("fem", "export", "mobilization", "--dialect", "calculix", *sets,
                          "--substitute-elastic", "--out", str(tmp_path))
    assert code == 0, stderr
    blocks = vc.parse_dat(vc.run_ccx((tmp_path / "mobilization.inp").read_text()).dat)
    assert vc.final_time(blocks) == pytest.approx(1.0)
    area = math.pi * 37.5**2
    sigma_c = -vc._total_y(blocks, "TOP") / area
    elastic = load_case("alumina-pmma", {"material.model": "elastic", "mesh.nr": 12,
                                         "mesh.nz": 20})
    g = fem_mobilization(elastic)
    assert sigma_c == pytest.approx(g.sigma_load, rel=vc.TOLERANCE)
    # the column slid: the force is the support's e^{2 mu K L / R}-like growth, not the support
    assert sigma_c > 3 * elastic.loading.support


# ------------------------------------------------------------------ reduced integration


@pytest.mark.parametrize("dialect", ["abaqus", "calculix"])
@pytest.mark.parametrize(("integration", "element"), [("full", "CAX4"), ("reduced", "CAX4R")])
def test_integration_sets_the_element(dialect, integration, element):
    case = load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 6, "mesh.integration": integration,
                                      "material.model": "elastic"})
    deck = export_problem(case, "uniaxial-strain", dialect)
    column = next(b for b in parse(deck.text) if b.keyword == "ELEMENT" and
                  b.params["ELSET"] == "COLUMN")
    assert column.params["TYPE"] == element
    assert (element == "CAX4R") == any("CAX4R" in n for n in deck.notes)


def test_verify_refuses_reduced_integration(cli, tmp_path):
    line = _one_line_exit_2(cli, tmp_path, "verify", "calculix", "--problem", "uniaxial-strain",
                            "--set", "mesh.integration=reduced")
    assert "mesh.integration" in line


# ------------------------------------------------------------------ verify: tolerance, exit code


@needs_ccx
def test_verify_exits_4_beyond_its_tolerance(cli, tmp_path):
    """--penalty 1: the wall gives way by p / (E / h), differences of 10-80 %: exit 4."""
    out = tmp_path / "out"
    code, stdout, stderr = cli("verify", "calculix", "--problem", "uniaxial-strain",
                               "--penalty", "1", "--json", "--out", str(out))
    assert code == 4
    data = json.loads(stdout)  # the results are written first
    assert data["passed"] is False and data["max_relative_difference"] > 0.1
    assert data["tolerance"] == vc.TOLERANCE
    assert (out / "verify-calculix.json").exists()
    (line,) = stderr.strip().splitlines()
    assert "--tolerance" in line and "uniaxial-strain" in line
    # the same run within a tolerance it meets passes
    code, stdout, _ = cli("verify", "calculix", "--problem", "uniaxial-strain", "--penalty", "1",
                          "--tolerance", "2", "--json")
    assert code == 0 and json.loads(stdout)["passed"] is True


@pytest.mark.parametrize(("args", "field"), [(["--tolerance", "0"], "--tolerance"),
                                             (["--contact", "sideways"], "--contact"),
                                             (["--path", "sideways"], "--path")])
def test_verify_bad_options_exit_2(cli, tmp_path, args, field):
    line = _one_line_exit_2(cli, tmp_path, "verify", "calculix", *args)
    assert field in line


def test_verify_help_documents_the_exit_code(cli):
    code, stdout, _ = cli("verify", "calculix", "--help")
    assert code == 0 and "4" in stdout and "--tolerance" in stdout


# ------------------------------------------------------------------ gravity, mu = 0, one element

WEIGHT = {"material.unit_weight": "0.69 g/cm^3"}


def test_gravity_at_face_is_half_the_adjoining_row():
    """Consistent nodal load of the first row's face nodes: gamma pi R^2 h / 2 (closed form)."""
    from granucol.fem import Face, Problem, WallContact
    from granucol.fem.problems import material_of, mesh_from_case
    from granucol.fem.system import System

    case = load_case("alumina-pmma", {**WEIGHT, "mesh.nr": 5, "mesh.nz": 7})
    mesh = mesh_from_case(case, 150.0, (5, 7))
    gamma = case.material.unit_weight
    prob = Problem(mesh=mesh, material=material_of(case), wall=WallContact(mu=0.3),
                   top=Face.traction(0.01), bottom=Face.support(), body_force=gamma)
    f = System(prob).asm.body_force(gamma)
    for face, nodes in (("top", mesh.top_nodes), ("bottom", mesh.bottom_nodes)):
        assert f[2 * nodes + 1].sum() == pytest.approx(vc.gravity_at_face(mesh, gamma, face),
                                                       rel=1e-12)


@needs_ccx
@pytest.mark.parametrize("problem", ["long-column", "uniaxial-strain"])
def test_gravity_cases_agree_and_balance(problem):
    """With weight: ccx's face reaction less its nodal gravity load is granucol's reaction, and
    balances ccx's own forces (top + weight = bottom + wall friction); the raw RF does not."""
    case = load_case("alumina-pmma", WEIGHT)
    r = vc.compare_static(case, problem, ContactSettings())
    for x in r.comparisons:
        assert x.relative_difference < vc.TOLERANCE, x
    from granucol.fem.problems import mesh_from_case

    c = vc._elastic_case(case, problem, None)
    L = 350.0 if problem == "long-column" else 50.0
    deck = export_problem(c, problem, "calculix", model="elastic", length=L)
    blocks = vc.parse_dat(vc.run_ccx(deck.text).dat)
    mesh = mesh_from_case(c, L, vc.DEFAULT_MESHES[problem])
    gamma = c.material.unit_weight
    area = math.pi * 37.5**2
    weight = gamma * area * L
    if problem == "long-column":  # a surcharge: the applied force
        top = c.loading.surcharge * area
    else:  # a platen: its reaction
        top = -vc.face_reaction_y(blocks, "TOP", mesh, gamma, deck.info["radial_scale"])
    scale = deck.info["radial_scale"]
    friction = (vc.last_block(blocks, "total force", "TUBE_INNER").rows[0, 1]
                * vc.wedge_force_factor(scale))
    bottom = vc.face_reaction_y(blocks, "BOTTOM", mesh, gamma, scale)
    imbalance = abs(top + weight - bottom - friction)
    assert imbalance < 2e-5 * (abs(top) + weight)
    raw = vc._total_y(blocks, "BOTTOM", scale)  # ccx's RF as printed
    assert abs(top + weight - raw - friction) > 100 * imbalance


@needs_ccx
def test_gravity_mobilization_agrees():
    r = vc.compare_mobilization(load_case("alumina-pmma", WEIGHT), ContactSettings())
    assert r.comparisons[0].relative_difference < vc.TOLERANCE


@needs_ccx
@pytest.mark.parametrize("problem", ["long-column", "uniaxial-strain"])
def test_frictionless_wall_is_compared_with_its_scale(problem):
    """mu = 0: no friction on either side; the whole load reaches the bottom (closed form)."""
    r = vc.compare_static(load_case("alumina-pmma", {"wall.mu": 0.0}), problem, ContactSettings())
    by = {x.quantity.split(": ")[1]: x for x in r.comparisons}
    for x in r.comparisons:
        assert math.isfinite(x.relative_difference) and x.relative_difference < vc.TOLERANCE, x
    assert by["wall friction force"].granucol == 0.0
    top = 0.1 if problem == "long-column" else by["loading-end sigma_z mean"].granucol
    assert by["bottom reaction / area"].calculix == pytest.approx(top, rel=1e-4)


@needs_ccx
def test_one_element_mesh_gives_finite_differences():
    r = vc.compare_static(load_case("alumina-pmma", {"mesh.nr": 1, "mesh.nz": 1}),
                          "uniaxial-strain", ContactSettings())
    for x in r.comparisons:
        assert math.isfinite(x.relative_difference) and x.relative_difference < 1e-2, x


def test_relative_difference_floor():
    x = vc._scalar("q", -0.0, 3.87e-6, "MPa", floor=0.0101)
    assert x.relative_difference == pytest.approx(3.87e-6 / 0.0101)
    assert vc._scalar("q", 2.0, 2.002, "N", floor=1.0).relative_difference == pytest.approx(1e-3)
    p = vc._profile("q", np.array([0.0, 0.0]), np.array([1e-6, 0.0]), "MPa", "", floor=1e-3)
    assert p.relative_difference == pytest.approx(1e-3)


# ------------------------------------------------------------------ the wedge correction

COS1 = math.cos(math.radians(1.0))
STIFF = 1.0e6  # normal penalty (E / h_wall) stiff enough that the wall's give is below 1e-5


@needs_ccx
@pytest.mark.parametrize("mu", [0.3, 0.9])
def test_the_wedge_is_a_column_of_radius_r_cos_one_degree(mu):
    """CalculiX's 2-degree wedge puts its wall on the chord, at R cos(1 deg): an uncorrected
    deck solves the column of that radius. Its difference from granucol's force is granucol's
    own change of force from R to R cos(1 deg) (within 5 % of it, at low and high friction,
    where the exponent's sensitivity to mu differs eightfold), and the corrected deck (radii
    r / cos 1 deg) agrees with granucol within 2e-5."""
    from granucol.mobilization import fem_mobilization

    case = load_case("alumina-pmma", {"wall.mu": mu})
    res = {}
    for corrected in (True, False):
        r = vc.compare_mobilization(case, ContactSettings(normal_factor=STIFF,
                                                          wedge_correction=corrected))
        res[corrected] = r.comparisons[0]
    g = res[True].granucol
    assert res[False].granucol == g
    narrow = vc._elastic_case(load_case("alumina-pmma", {
        "wall.mu": mu, "column.radius": 37.5 * COS1}), "mobilization", None)
    expected = fem_mobilization(narrow).sigma_load / g - 1
    assert res[False].calculix / g - 1 == pytest.approx(expected, rel=0.05)
    assert abs(res[True].calculix / g - 1) < 2e-5


def test_the_corrected_deck_writes_radii_over_cos_one_degree():
    from granucol.export import export_problem

    c = vc._elastic_case(load_case("alumina-pmma"), "mobilization", None)
    decks = {k: export_problem(c, "mobilization", "calculix", contact=ContactSettings(
        wedge_correction=k)) for k in (True, False)}  # fmt: skip
    assert decks[True].info["radial_scale"] == pytest.approx(1 / COS1, rel=1e-15)
    assert decks[False].info["radial_scale"] == 1.0
    assert decks[True].info["mu_written"] == decks[False].info["mu_written"] == c.wall.mu

    def wall_x(text):
        lines = text.split("*NODE, NSET=ALLNODES")[1].split("*")[0].strip().splitlines()
        return max(float(line.split(",")[1]) for line in lines)

    assert wall_x(decks[True].text) == pytest.approx(37.5 / COS1, rel=1e-10)  # 12 digits
    assert wall_x(decks[False].text) == pytest.approx(37.5, rel=1e-12)
    # an ABAQUS deck is axisymmetric as it is: never scaled
    abaqus = export_problem(c, "mobilization", "abaqus")
    assert abaqus.info["radial_scale"] == 1.0
    assert vc.wedge_force_factor(1 / COS1) == pytest.approx(
        2 * math.pi * COS1**2 / math.sin(math.radians(2.0)), rel=1e-14)


# ------------------------------------------------------------------ contact types


@needs_ccx
def test_surface_to_surface_converges_on_granucols_path(cli):
    """Support held, platen pushed: node-to-surface gives up (exit 3), surface-to-surface
    converges to the sliding force."""
    code, _, stderr = cli("verify", "calculix", "--problem", "mobilization", "--path",
                          "granucol", "--json")
    assert code == 3 and "ccx" in stderr and len(stderr.strip().splitlines()) == 1
    code, stdout, stderr = cli("verify", "calculix", "--problem", "mobilization", "--path",
                               "granucol", "--contact", "surface-to-surface", "--json")
    assert code == 0, stderr
    data = json.loads(stdout)
    assert data["contact"] == "surface-to-surface" and data["path"] == "granucol"
    assert data["max_relative_difference"] < vc.TOLERANCE


def test_contact_kind_is_written_and_checked():
    case = load_case("alumina-pmma", {"mesh.nr": 4, "mesh.nz": 6, "material.model": "elastic"})
    for kind, written in (("node-to-surface", "NODE TO SURFACE"),
                          ("surface-to-surface", "SURFACE TO SURFACE")):
        deck = export_problem(case, "mobilization", "calculix", contact=ContactSettings(kind=kind))
        pair = next(b for b in parse(deck.text) if b.keyword == "CONTACT PAIR")
        assert pair.params["TYPE"] == written and deck.info["contact"] == kind
    with pytest.raises(InputError) as err:
        ContactSettings(kind="edge-to-edge")
    assert err.value.field == "contact"


# ------------------------------------------------------------------ ccx missing under CI


def test_missing_ccx_fails_under_ci(request, monkeypatch):
    monkeypatch.setenv("GRANUCOL_CCX", "no-such-ccx-binary")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception):
        request.getfixturevalue("ccx")


def test_missing_ccx_skips_elsewhere(request, monkeypatch):
    monkeypatch.setenv("GRANUCOL_CCX", "no-such-ccx-binary")
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception):
        request.getfixturevalue("ccx")


@needs_ccx
def test_high_friction_verifies_with_a_stiffer_penalty(cli):
    """mu = 0.9: with the wedge correction and a wall ten times stiffer than the default, every
    quantity of the three problems agrees within the tolerance (exit 0); what the default
    penalty leaves at the uniaxial-strain corner is the wall's give, not the wedge."""
    code, out, err = cli("verify", "calculix", "--problem", "long-column", "--problem",
                         "uniaxial-strain", "--problem", "mobilization", "--set", "wall.mu=0.9",
                         "--penalty", "1e5", "--json")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["passed"] and data["max_relative_difference"] < vc.TOLERANCE
    mob = next(x for x in data["comparisons"] if x["quantity"].startswith("mobilization"))
    assert mob["relative_difference"] < 1e-4
