"""The FE mobilization test on a dilating wall, against Janssen's slice model with it.

Reference case on 8 x 16 elements, psi = 15 deg. The elastic column's wall layer saturates
(Delta r) everywhere before it slides, so its closure is a load linear in Delta r: F_mob grows
linearly with it. Janssen's counterpart carries Delta sigma_r = 4 G Delta r / D (the ICP
expression, a cavity in an infinite medium); a solid column in a rigid tube is stiffer, by
(1 + nu) / (1 - nu) at a given sigma_z (granucol.janssen.cylinder_stress_rise).
"""

import math

import numpy as np
import pytest

from granucol import janssen
from granucol.cases import load_case
from granucol.cli import run
from granucol.mobilization import fem_mobilization, janssen_mobilization


def _case(model: str, limit: float, angle: float = 15.0):
    return load_case().with_overrides({"material.model": model, "mesh.nr": 8, "mesh.nz": 16,
                                       "wall.dilation_angle": angle,
                                       "wall.dilation_limit": limit})  # fmt: skip


@pytest.mark.slow
def test_elastic_fe_force_grows_linearly_with_the_dilation_limit_as_the_slice_model_says():
    """Measured: sigma_load 0.040429 / 0.078466 / 0.116503 MPa at Delta r = 0 / 0.01 / 0.02 mm
    (Janssen with the ICP rise 0.038779 / 0.057311 / 0.075843)."""
    plain = fem_mobilization(
        load_case().with_overrides({"material.model": "elastic", "mesh.nr": 8, "mesh.nz": 16})
    )
    fem = [fem_mobilization(_case("elastic", dr)) for dr in (0.0, 0.01, 0.02)]
    assert fem[0].sigma_load == plain.sigma_load  # Delta r = 0: the plain contact, bit for bit
    s = [f.sigma_load for f in fem]
    assert s[0] < s[1] < s[2]
    assert s[2] - s[0] == pytest.approx(2 * (s[1] - s[0]), rel=1e-4)  # linear in Delta r
    for f in fem:
        assert f.force_balance_error < 1e-8 and f.rigid_ratio >= 0.995
        assert set(f.wall["status"]) == {"slip"}
    # the rise against the slice model's: ICP stiffness and the solid cylinder's
    case = _case("elastic", 0.01)
    column = janssen.column_from_case(case)
    growth = math.exp(2 * case.wall.mu * column.K * case.column.length / case.column.radius)
    E, nu, R = case.material.E, case.material.nu, case.column.radius
    icp = janssen.icp_stress_rise(E, nu, R, 0.01) / column.K * (growth - 1)
    cylinder = janssen.cylinder_stress_rise(E, nu, R, 0.01) / column.K * (growth - 1)
    rise = s[1] - s[0]
    assert janssen_mobilization(case).sigma_load - janssen_mobilization(
        _case("elastic", 0.0)
    ).sigma_load == pytest.approx(icp, rel=1e-12)
    assert rise / icp == pytest.approx(2.05, abs=0.02)  # (1 + nu) / (1 - nu) = 1.94 ...
    assert rise / cylinder == pytest.approx(1.057, abs=0.01)  # ... and the FE's 4-6 % over
    assert s[0] / janssen_mobilization(
        case.with_overrides({"wall.dilation_limit": 0.0})
    ).sigma_load == pytest.approx(1.043, abs=0.002)


@pytest.mark.slow
def test_cap_column_compacts_the_closure_away():
    """The cap column slides its wall layer to saturation within the first 0.075 mm of
    sliding (the support stage and the push's start) and then compacts on its cap for
    another ~2 mm: at the onset every point is on the cap and the closure has left the
    stresses unchanged (measured +4e-4 at Delta r = 0.02 mm, the size of the path's noise)."""
    base, dilated = (fem_mobilization(_case("cap", dr)) for dr in (0.0, 0.02))
    assert dilated.sigma_load == pytest.approx(base.sigma_load, rel=2e-3)
    assert np.mean(dilated.wall["sigma_r"]) == pytest.approx(np.mean(base.wall["sigma_r"]),
                                                            rel=2e-3)  # fmt: skip
    assert janssen_mobilization(_case("cap", 0.02)).sigma_load > 1.9 * base.sigma_load


def test_a_dilating_wall_is_refused_with_penalty_contact(capsys):
    code = run(
        [
            "mobilize",
            "--method",
            "fem",
            "--contact",
            "penalty",
            "--json",
            "--set",
            "wall.dilation_angle=15deg",
            "--set",
            "wall.dilation_limit=0.02mm",
        ]
    )
    assert code == 2
    assert "wall.dilation_angle" in capsys.readouterr().err
