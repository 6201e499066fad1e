"""VTK/XDMF (meshio), netCDF and checkpoint/resume of FE results."""

import json

import numpy as np
import pytest

from granucol.constitutive import LinearElastic
from granucol.errors import InputError
from granucol.fem import Face, LoadPath, Problem, System, WallContact, solve, structured_mesh
from granucol.fem.output import (
    read_checkpoint,
    to_dataset,
    write_checkpoint,
    write_vtk,
    write_xdmf,
)
from granucol.fem.results import face_section, summary

MAT = LinearElastic(15.0, 0.32)


def _problem(element="q4", mu=0.36):
    mesh = structured_mesh(37.5, 40.0, 3, 8, element=element)
    return Problem(mesh, MAT, wall=WallContact(mu), top=Face.platen(0.2), bottom=Face.support())


@pytest.mark.parametrize("element", ["q4", "q8", "q9"])
def test_vtk_xdmf_netcdf_roundtrip(tmp_path, element):
    import meshio
    import xarray as xr

    res = solve(_problem(element), LoadPath.steps(2))
    files = write_vtk(tmp_path / "vtk", res, prefix="col")
    assert [f.name for f in files] == ["col_step0001.vtu", "col_step0002.vtu", "col.pvd"]
    m = meshio.read(files[1])
    np.testing.assert_allclose(m.point_data["u_z"], res.last.state.u[1::2])
    np.testing.assert_allclose(m.points[:, 1], -res.system.mesh.nodes[:, 1])
    write_xdmf(tmp_path / "col.xdmf", res)
    assert (tmp_path / "col.h5").exists()
    with meshio.xdmf.TimeSeriesReader(tmp_path / "col.xdmf") as reader:
        points, _ = reader.read_points_cells()
        t, pd, _ = reader.read_data(1)
    assert t == pytest.approx(1.0)
    np.testing.assert_allclose(pd["u_r"], res.last.state.u[0::2])
    ds = to_dataset(res, {"case": "test"})
    ds.to_netcdf(tmp_path / "col.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "col.nc", engine="h5netcdf")
    np.testing.assert_allclose(back["u_z"].values[-1], res.last.state.u[1::2])
    np.testing.assert_allclose(back["reaction_top"].values, [s.reactions["top"] for s in res.steps])
    assert back["wall_status"].shape == (2, res.system.wall_nodes.size)
    back.close()


def test_checkpoint_resume_matches_uninterrupted(tmp_path):
    problem = _problem()
    path = LoadPath.steps(4)
    full = solve(problem, path)
    system = System(problem)

    def on_step(step):
        write_checkpoint(tmp_path, system, step)
        return step.step == 2

    first = solve(problem, path, system=system, on_step=on_step)
    assert len(first.steps) == 2
    saved = read_checkpoint(tmp_path, System(problem))
    assert [s.step for s in saved] == [1, 2]
    rest = solve(problem, path, start=saved[-1].state, previous=saved)
    assert [s.step for s in rest.steps] == [1, 2, 3, 4]
    np.testing.assert_allclose(rest.last.state.u, full.last.state.u, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(rest.last.state.status, full.last.state.status)
    assert json.loads((tmp_path / "checkpoint.json").read_text())["last_step"] == 2
    # a checkpoint of another problem is refused
    with pytest.raises(InputError, match="different problem"):
        read_checkpoint(tmp_path, System(_problem(mu=0.2)))


def test_summary_keys_and_conventions():
    res = solve(_problem(), LoadPath.steps(1))
    s = summary(res)
    for key in ("loading_end_sigma_z_mean", "wall", "section", "axis", "reaction_top",
                "force_balance_error"):  # fmt: skip
        assert key in s
    assert s["loading_end_sigma_z_mean"] > 0  # compression-positive
    assert np.all(np.asarray(s["wall"]["sigma_r"]) >= 0)
    assert np.all(np.asarray(s["section"]["sigma_z_mean"]) > 0)
    # the platen force per area is the mean of the stress field over the loaded face (nodal
    # recovery on the face, integrated 2 pi r dr): an independent route from the reactions
    face = face_section(res.system, res.last.state.stress, "top")
    r = face["r"]
    mean = np.trapezoid(face["sigma_z"] * 2 * np.pi * r, r) / (np.pi * 37.5**2)
    assert mean == pytest.approx(s["loading_end_sigma_z_mean"], rel=2e-3)
    assert set(s["wall"]["status"]) <= {"open", "stick", "slip"}
