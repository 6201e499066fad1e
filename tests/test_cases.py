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
