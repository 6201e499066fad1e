import pytest


@pytest.fixture(scope="session")
def lammps_available():
    from granucol import dem

    if not dem.available():
        pytest.skip("LAMMPS is not installed (pip install 'granucol[dem]')")
    return True
