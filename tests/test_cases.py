import pytest
from pydantic import ValidationError

from granucol.cases import bundled_cases, load_case
from granucol.errors import InputError


def test_reference_case_holds_thesis_values():
    c = load_case("alumina-pmma")
    assert c.column.radius == 37.5 and c.column.length == 150.0
    assert c.material.E == 15.0 and c.material.nu == 0.32
    assert c.material.unit_weight == 0.0  # weightless, as in the thesis
    assert c.material.phi == 37.0 and c.material.cohesion == 0.0
    assert (c.material.cap.W, c.material.cap.D, c.material.cap.R) == (0.28, 7.25, 1.4)
    assert c.wall.mu == 0.36
    assert (c.loading.surcharge, c.loading.support, c.loading.direction) == (0.1, 0.01, "down")
    assert c.material.model == "cap"
    assert "alumina-pmma" in bundled_cases()


def test_overrides_return_new_case_in_internal_units():
    c = load_case()
    d = c.with_overrides({"column.length": "22.5 cm", "material.unit_weight": "0.69 g/cm^3"})
    assert d.column.length == pytest.approx(225.0)
    assert d.material.unit_weight == pytest.approx(6.7666e-6, rel=1e-4)
    assert c.column.length == 150.0  # immutable original
    with pytest.raises(ValidationError):
        c.column.length = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("key", "value", "field"),
    [
        ("column.radius", "-1 mm", "column.radius"),
        ("column.length", "0.1 MPa", "column.length"),
        ("material.nu", "0.5", "material.nu"),
        ("material.nu", "-1", "material.nu"),
        ("wall.mu", "-0.1", "wall.mu"),
        ("material.E", "abc", "material.E"),
        ("column.bogus", "1", "column.bogus"),
        ("bogus", "1", "bogus"),
        ("material.model", "plastic", "material.model"),
        ("janssen.K", "nonsense", "janssen.K"),
        ("fourier_bessel.terms", "2.5", "fourier_bessel.terms"),
        ("column", "1", "column"),
    ],
)
def test_bad_overrides_name_the_key(key, value, field):
    with pytest.raises(InputError) as info:
        load_case().with_overrides({key: value})
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_case_file_with_base_and_units(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text('base = "alumina-pmma"\n[column]\nlength = "35 cm"\n[wall]\nmu = 0.3\n')
    c = load_case(str(path))
    assert c.column.length == 350.0 and c.wall.mu == 0.3 and c.column.radius == 37.5
    assert c.name == "long"


def test_case_file_unknown_key_and_missing_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[column]\nradius = 37.5\nlength = 150\nheight = 3\n'
                    '[material]\nE = 15\nnu = 0.3\n[wall]\nmu = 0.3\n')
    with pytest.raises(InputError) as info:
        load_case(str(path))
    assert info.value.field == "column.height"
    with pytest.raises(InputError):
        load_case(str(tmp_path / "missing.toml"))
    with pytest.raises(InputError):
        load_case("no-such-case")


def test_case_files_are_data_only(tmp_path):
    # TOML cannot carry code; a python-looking string stays a (rejected) string
    path = tmp_path / "evil.toml"
    path.write_text('base = "alumina-pmma"\n[column]\nlength = "__import__(\'os\').getcwd()"\n')
    with pytest.raises(InputError) as info:
        load_case(str(path))
    assert info.value.field == "column.length"


# ------------------------------------------------------------- TOML round trip
@pytest.mark.parametrize("name", bundled_cases())
def test_to_toml_loads_back_to_the_same_case(name, tmp_path):
    import tomllib

    case = load_case(name)
    changed = case.with_overrides({"column.length": "22.5 cm", "material.phi": "0.65 rad",
                                   "material.unit_weight": "0.69 g/cm^3", "wall.mu": "36 %",
                                   "mesh.nr": 12, "material.cap.D": "7250 1/GPa"})
    for c in (case, changed):
        text = c.to_toml()
        tomllib.loads(text)  # valid TOML
        path = tmp_path / f"{name}.toml"
        path.write_text(text, encoding="utf-8")
        assert load_case(path) == c  # every float exactly, units included


def test_to_toml_keeps_units_and_quotes_dotted_keys():
    text = load_case("alumina-pmma-scatter").to_toml()
    assert 'radius = "37.5 mm"' in text and 'phi = "37.0 deg"' in text
    assert '[uncertainty.parameters."wall.mu"]' in text
    assert "[[uncertainty.correlation]]" in text


def test_percent_for_dimensionless_keys():
    c = load_case().with_overrides({"wall.mu": "36 %", "janssen.K": "40 %",
                                    "material.cap.W": "28 %"})
    assert (c.wall.mu, c.janssen.K, c.material.cap.W) == pytest.approx((0.36, 0.4, 0.28))
    with pytest.raises(InputError, match="column.radius"):
        load_case().with_overrides({"column.radius": "150 %"})


def test_docs_name_only_real_case_keys():
    """A case key written in the docs (`material.x` or `material.x = value`) exists."""
    import re
    from pathlib import Path

    from granucol.cases import Case, dimension_of

    sections = "|".join(Case.model_fields)
    pattern = re.compile(rf"`((?:{sections})(?:\.\w+)+)(?:\s*=[^`]*)?`")
    docs = Path(__file__).resolve().parents[1] / "docs"
    for name in ("constitutive.md", "cases.md", "conventions.md", "janssen.md"):
        for key in pattern.findall((docs / name).read_text(encoding="utf-8")):
            try:
                dimension_of(key)
            except InputError as exc:
                if "section" in exc.message or _is_case_attribute(key):
                    continue  # a section, or Python API such as material.phi_rad
                raise AssertionError(f"{name}: `{key}` is not a case key") from None


def _is_case_attribute(key: str) -> bool:
    node = load_case()
    for part in key.split("."):
        if not hasattr(node, part):
            return False
        node = getattr(node, part)
    return True


# ----------------------------------------------- ranges, names and the package layout

@pytest.mark.parametrize(("key", "value", "message"), [
    ("column.radius", "-1 cm", "must be > 0, got -10 mm"),
    ("material.nu", "0.5", "must lie in (-1, 0.5), got 0.5"),
    ("material.phi", "90 deg", "must lie in [0, 90), got 90 deg"),
    ("loading.support", "-1 kPa", "must be >= 0 (compression positive), got -0.001 MPa"),
    ("mesh.nr", "0", "must be >= 1, got 0"),
    ("mesh.grade_z", "2000", "must lie in [1, 1000] (largest / smallest element), got 2000"),
    ("uncertainty.samples", "1", "must lie in [2, 10000000], got 1"),
    ("dem.restitution", "0", "must lie in (0, 1], got 0"),
    ("history.release", "150 %", "must lie in [0, 1], got 1.5"),
    ("janssen.K", "-0.5", "must be > 0, got -0.5"),
])
def test_a_range_error_names_the_key_the_bound_and_the_value_in_internal_units(
        key, value, message):
    with pytest.raises(InputError) as info:
        load_case(overrides={key: value})
    assert info.value.field == key and info.value.message == message


def test_the_bounds_are_inclusive_or_exclusive_as_stated():
    # the edges just inside each interval are accepted
    c = load_case(overrides={"material.nu": "0.4999", "material.phi": "0 deg",
                             "dem.restitution": "1", "history.release": "0",
                             "mesh.grade_r": "1000"})
    assert (c.material.nu, c.material.phi, c.dem.restitution) == (0.4999, 0.0, 1.0)
    for key, value in (("material.nu", "-1"), ("dem.spread", "0.5"), ("wall.mu", "-1e-9")):
        with pytest.raises(InputError):
            load_case(overrides={key: value})


def test_every_choice_comes_from_one_list_and_docs_name_each():
    from pathlib import Path
    from typing import get_args

    from granucol import choices
    from granucol.cases import Janssen, MaterialSection

    assert get_args(MaterialSection.model_fields["model"].annotation) == choices.MATERIAL_MODELS
    assert get_args(MaterialSection.model_fields["dp_matching"].annotation) == choices.DP_MATCHINGS
    docs = (Path(__file__).resolve().parents[1] / "docs" / "cases.md").read_text()
    for name in (*choices.MATERIAL_MODELS, *choices.DP_MATCHINGS, *choices.K_RULES):
        assert f"`{name}`" in docs, name
    for rule in choices.K_RULES:  # every rule the schema accepts is one the library computes
        assert Janssen(K=rule).K == rule


def test_library_errors_name_the_case_reference_the_cli_names_the_flag(tmp_path):
    from granucol.cases import parse_set
    from granucol.cli.common import resolve_case

    with pytest.raises(InputError) as info:
        load_case(tmp_path / "missing.toml")
    assert info.value.field == "case"
    with pytest.raises(InputError) as info:
        parse_set(["no-equals-sign"])
    assert info.value.field == "overrides"
    with pytest.raises(InputError) as info:
        resolve_case(str(tmp_path / "missing.toml"), None)
    assert info.value.field == "--case"
    with pytest.raises(InputError) as info:
        resolve_case("alumina-pmma", ["no-equals-sign"])
    assert info.value.field == "--set"


def test_the_package_keeps_its_public_names():
    import granucol.cases as cases

    for name in ("Case", "DEFAULT_CASE", "MATERIAL_MODELS", "K_RULES", "bundled_cases",
                 "dimension_of", "load_case", "parse_set", "validate_case"):
        assert hasattr(cases, name), name
    assert cases.dimension_of("column.length") == "length"


# ------------------------------------------------------------------ bounded reads


def _one_line_exit_2(cli, *args):
    code, out, err = cli(*args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1, err
    return err


def test_a_huge_case_file_is_refused_after_a_bounded_read(cli, tmp_path):
    import resource
    import time

    from granucol.cases.loader import MAX_CASE_BYTES

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    start = time.perf_counter()
    err = _one_line_exit_2(cli, "case", "show", "--case", "/dev/zero")  # endless
    assert time.perf_counter() - start < 5.0
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown < 64 * 1024  # at most the limit was read (1 MiB), not gigabytes
    assert "--case" in err and "1 MiB" in err and "/dev/zero" in err
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * MAX_CASE_BYTES + "\n")
    err = _one_line_exit_2(cli, "janssen", "--case", str(big))
    assert "larger than 1 MiB" in err
    fits = tmp_path / "fits.toml"  # a comment that makes it just fit
    head = 'base = "alumina-pmma"\n'
    fits.write_text(head + "#" * (MAX_CASE_BYTES - len(head) - 1) + "\n")
    assert fits.stat().st_size == MAX_CASE_BYTES
    assert load_case(str(fits)).column.length == 150.0


def test_a_base_chain_that_loops_is_refused_naming_the_chain(cli, tmp_path):
    (tmp_path / "a.toml").write_text('base = "b.toml"\n')
    (tmp_path / "b.toml").write_text('base = "c.toml"\n[wall]\nmu = 0.3\n')
    (tmp_path / "c.toml").write_text(f'base = "{tmp_path / "a.toml"}"\n')  # absolute, same file
    (tmp_path / "self.toml").write_text('base = "self.toml"\n')
    err = _one_line_exit_2(cli, "case", "show", "--case", str(tmp_path / "a.toml"))
    assert "base:" in err and "loops" in err
    assert "a.toml -> " in err and "b.toml -> " in err and "c.toml -> " in err
    assert err.strip().endswith("a.toml")
    err = _one_line_exit_2(cli, "case", "show", "--case", str(tmp_path / "self.toml"))
    assert "self.toml -> " in err and "loops" in err
    with pytest.raises(InputError, match="loops") as info:
        load_case(str(tmp_path / "b.toml"))
    assert info.value.field == "base"


def test_a_long_base_chain_that_does_not_loop_is_followed_up_to_the_limit(tmp_path):
    from granucol.cases.loader import MAX_BASE_DEPTH

    (tmp_path / "case0.toml").write_text('base = "alumina-pmma"\n')
    for i in range(1, MAX_BASE_DEPTH):
        (tmp_path / f"case{i}.toml").write_text(f'base = "case{i - 1}.toml"\n')
    deepest = tmp_path / f"case{MAX_BASE_DEPTH - 1}.toml"  # MAX_BASE_DEPTH files + bundled
    with pytest.raises(InputError, match="longer than"):
        load_case(str(deepest))
    assert load_case(str(tmp_path / f"case{MAX_BASE_DEPTH - 2}.toml")).wall.mu == 0.36
