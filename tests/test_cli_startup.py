"""Start-up of the command line: what ``import granucol.cli``, ``granucol --help`` and
``granucol janssen --json`` import (each in a fresh interpreter), and that the lazy names
and the pint-free unit conversions behave exactly as the eager ones did.

Times are measured by benchmarks/bench_startup.py, never asserted here.
"""

from __future__ import annotations

import importlib
import json
import math
import random
import subprocess
import sys

import pytest

#: the issue's list: none of these may be imported by ``import granucol.cli``
HEAVY = ("scipy.stats", "dask", "xarray", "matplotlib")
#: nor by ``granucol --help``, which only needs typer
NOT_FOR_HELP = (*HEAVY, "scipy", "numpy", "pint", "pydantic", "rich", "granucol.cases.schema")
#: ``granucol janssen --json`` needs numpy and pydantic (the case), none of these
NOT_FOR_JANSSEN = (*HEAVY, "scipy", "pint", "rich", "distributed", "SALib", "meshio")


def _imported(code: str, names: tuple[str, ...]) -> tuple[list[str], str]:
    """Run ``code`` in a fresh interpreter; the ``names`` it imported and its stdout."""
    probe = (f"{code}\nimport sys\n"
             f"print(json.dumps([m for m in {names!r} if m in sys.modules]), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", "import json\n" + probe],
                          capture_output=True, text=True, check=True)
    return json.loads(done.stderr.strip().splitlines()[-1]), done.stdout


def _command(*argv: str) -> str:
    return f"from granucol.cli import run\ncode = run({list(argv)!r})\nassert code == 0, code"


def test_importing_the_cli_imports_none_of_the_heavy_packages():
    imported, _ = _imported("import granucol.cli", NOT_FOR_HELP)
    assert imported == []


def test_help_imports_neither_pint_nor_scipy_nor_numpy():
    imported, out = _imported(_command("--help"), NOT_FOR_HELP)
    assert imported == []
    for command in ("janssen", "fourier-bessel", "mobilize", "fem", "study", "report"):
        assert command in out  # every command is still registered and listed


def test_subcommand_help_reads_no_case_and_no_analysis():
    # typer itself validates a command's options with pydantic: only its own adapters load
    light = tuple(m for m in NOT_FOR_HELP if m != "pydantic")
    imported, out = _imported(_command("mobilize", "--help"), light)
    assert imported == []
    assert "--method" in out


def test_janssen_json_reads_the_case_without_pint_or_scipy():
    imported, out = _imported(_command("janssen", "--json"), NOT_FOR_JANSSEN)
    assert imported == []
    payload = json.loads(out)
    from granucol.cases import load_case

    c = load_case("alumina-pmma")
    assert c.material.unit_weight == 0  # weightless: eq 2.12 is sigma_0 exp(-2 mu K z / R)
    a = 2 * c.wall.mu * payload["K"] / c.column.radius
    for z, s_z, s_r, tau in zip(payload["z"], payload["sigma_z"], payload["sigma_r"],
                                payload["tau_w"], strict=True):
        assert s_z == pytest.approx(c.loading.surcharge * math.exp(-a * z), rel=1e-12)
        assert s_r == pytest.approx(payload["K"] * s_z, rel=1e-12)  # eq 2.13
        assert tau == pytest.approx(c.wall.mu * s_r, rel=1e-12)  # eq 2.14


def test_a_case_with_common_units_is_read_without_pint():
    imported, _ = _imported(
        "from granucol.cases import load_case\n"
        "load_case('alumina-pmma', {'column.length': '22.5 cm', 'loading.surcharge': '10 kPa',"
        " 'material.unit_weight': '0.69 g/cm^3', 'material.phi': '37 deg'})",
        ("pint",))
    assert imported == []


# ------------------------------------------------------------------ lazy names
LAZY_PACKAGES = ("granucol", "granucol.cases", "granucol.studies", "granucol.fourier_bessel")


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_every_public_name_of_a_lazy_package_is_importable(package):
    module = importlib.import_module(package)
    for name in module.__all__:
        value = getattr(module, name)
        assert name in dir(module)
        exec(f"from {package} import {name} as imported", {}, scope := {})
        assert scope["imported"] is value
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018


def test_lazy_names_are_the_objects_of_their_submodules():
    import granucol
    from granucol import cases, fourier_bessel, studies
    from granucol.cases import loader, schema
    from granucol.fourier_bessel import fields
    from granucol.studies import running

    assert granucol.Case is schema.Case and granucol.load_case is loader.load_case
    assert cases.Case is schema.Case and cases.validate_case is schema.validate_case
    assert studies.run_study is running.run_study
    assert fourier_bessel.solve is fields.solve


# ------------------------------------------------------------------ units without pint
def test_every_common_unit_converts_as_pint_does():
    """The pint-free conversions give pint's float, bit for bit, and pint's errors."""
    from granucol import units
    from granucol.errors import InputError

    def result(convert, text, dimension):
        try:
            return convert(text, dimension)
        except InputError as exc:
            return str(exc)

    rng = random.Random(2006)
    numbers = ["0", "1", "3.75", "0.1", "37", "1e-3", "2.5E2", "-4.2", "0.36", "1e308"]
    numbers += [repr(rng.uniform(-1e3, 1e3)) for _ in range(30)]
    for written, dimension in units._COMMON:
        for number in numbers:
            for text in (f"{number} {written}", f"{number}{written}", f" {number}  {written} "):
                assert (result(units._convert_text, text, dimension)
                        == result(units._convert_with_pint, text, dimension)), (text, dimension)


@pytest.mark.parametrize(("text", "dimension", "expected"), [
    ("1.5 in", "length", 38.1),          # not a common spelling: read by pint
    ("3.75 cm", "length", 37.5),
    ("6.8 kN/m^3", "unit_weight", 6.8e-6),
    ("0.69 g/cm^3", "unit_weight", 0.69 * 9806.65e-9),  # a density times standard gravity
    ("100 kPa", "stress", 0.1),
])
def test_units_convert_to_internal(text, dimension, expected):
    from granucol.units import to_internal

    assert to_internal(text, dimension) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("text", "dimension", "message"), [
    ("3 cm", "stress", "expected a stress"),   # a common unit of another dimension: pint says
    ("37 deg", "dimensionless", "expected a number"),
    ("3 furlongs_x", "length", "unknown unit"),
])
def test_a_unit_of_the_wrong_dimension_still_fails_as_before(text, dimension, message):
    from granucol.errors import InputError
    from granucol.units import to_internal

    with pytest.raises(InputError, match=message):
        to_internal(text, dimension)


def test_the_fem_mobilization_path_imports_no_optimizer_and_no_sparse_linalg():
    """``mobilize --method fem`` on the reference case: its Newton matrices go to the band
    solver (scipy.linalg.lapack), so neither scipy.optimize (the load-history Janssen root)
    nor scipy.sparse.linalg (SuperLU) is imported for it (0.3 s and 0.06 s of start-up)."""
    imported, out = _imported(
        "from granucol.cli import run\n"
        "import granucol.mobilization.history\n"
        "from granucol.cases import load_case\n"
        "from granucol.fem.problems import mesh_from_case\n"
        "from granucol.fem.assembly import Assembler\n"
        "from granucol.fem import linear\n"
        "mesh = mesh_from_case(load_case(), 150.0, (75, 25))\n"
        "print(linear.resolve('auto', Assembler(mesh).band_layout()))",
        ("scipy.optimize", "scipy.sparse.linalg", "scipy.stats"))
    assert imported == []
    assert out.strip() == "band"


def test_the_study_registry_and_the_dem_package_import_no_kd_tree():
    """Every study command reads the registry, which names the DEM's outputs: scipy.spatial
    (0.26 s) loads only when grains are measured, not for a Janssen or FEM study."""
    imported, _ = _imported("import granucol.studies.methods\nimport granucol.dem",
                            ("scipy.spatial", "lammps"))
    assert imported == []
