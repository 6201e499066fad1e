"""CalculiX tests: skipped where ccx is missing, failed where CI (CI=true) should have it."""

import os

import pytest


def ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


@pytest.fixture
def ccx():
    """Path of ccx; without it: a skip on a workstation, a failure under CI (CI installs it)."""
    from granucol.validation.calculix import CalculixMissing, ccx_executable

    try:
        return ccx_executable()
    except CalculixMissing as exc:
        if ci():
            pytest.fail(f"CI=true but {exc}")
        pytest.skip(str(exc))
