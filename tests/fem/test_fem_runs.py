"""Runs and their files: checkpoint identity, restart reproducibility, the --out lock,
stale outputs, and failures shown as what they are."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from granucol.cases import load_case
from granucol.constitutive import LinearElastic
from granucol.errors import ConvergenceError, InputError
from granucol.fem import (
    SLIP,
    Face,
    LoadPath,
    Problem,
    System,
    WallContact,
    iter_solve,
    solve,
    structured_mesh,
)
from granucol.fem.output import read_checkpoint, write_checkpoint
from granucol.fem.problems import uniaxial_strain
from granucol.io import LOCK_NAME, hold_folder

CASE = load_case("alumina-pmma", {"mesh.nr": 5, "mesh.nz": 6})
SMALL_US = ("fem", "uniaxial-strain", "--set", "mesh.nr=5", "--set", "mesh.nz=6",
            "--model", "elastic", "--no-compare-elastic")  # fmt: skip


def _elastic_problem(E=15.0, **kw):
    mesh = structured_mesh(37.5, 50.0, 3, 4)
    return Problem(mesh, LinearElastic(E, 0.32), wall=WallContact(0.36), top=Face.platen(0.5),
                   bottom=Face.support(), **kw)  # fmt: skip


# ------------------------------------------------------------------ fingerprint


def test_fingerprint_exact_floats_no_collision():
    # 15 and 15.00004 printed with :g are both "15": the fingerprint must tell them apart
    a, b = System(_elastic_problem(15.0)), System(_elastic_problem(15.00004))
    assert a.fingerprint() != b.fingerprint()
    ca, cb = a.fingerprint_components(), b.fingerprint_components()
    assert (ca["material.params.E"], cb["material.params.E"]) == ("15.0", "15.00004")
    assert System(_elastic_problem(15.0)).fingerprint() == a.fingerprint()


@pytest.mark.parametrize(
    "change",
    [
        {"prescribed": (np.array([5]), np.array([0.01]))},
        {"initial_stress": np.full((3 * 4 * 4, 4), -1e-3)},
        {"ramp_body_force": False},
        {"body_force": 1.6e-5},
    ],
)
def test_fingerprint_covers_every_problem_input(change):
    base = System(_elastic_problem()).fingerprint()
    assert System(_elastic_problem(**change)).fingerprint() != base


def test_fingerprint_covers_the_load_path_options_and_contact():
    sys_ = System(_elastic_problem())
    assert sys_.fingerprint(LoadPath.steps(4)) != sys_.fingerprint(LoadPath.steps(5))
    from granucol.fem import SolverOptions

    assert sys_.fingerprint(None, SolverOptions()) != sys_.fingerprint(
        None, SolverOptions(rtol=1e-9))
    mesh = structured_mesh(37.5, 50.0, 3, 4)
    pen = [Problem(mesh, LinearElastic(15.0, 0.32), wall=WallContact(0.36, "penalty", k))
           for k in (1e3, 1e3 * (1 + 1e-12))]  # fmt: skip
    assert System(pen[0]).fingerprint() != System(pen[1]).fingerprint()


MU_SCRIPT = textwrap.dedent(
    """
    import numpy as np
    from granucol.constitutive import LinearElastic
    from granucol.fem import Face, Problem, System, WallContact, structured_mesh

    def mu_of_p(p):
        return 0.36 - 0.1 * np.asarray(p) / (1 + np.asarray(p))

    p = Problem(structured_mesh(37.5, 50.0, 3, 4), LinearElastic(15.0, 0.32),
                wall=WallContact(mu_of_p), top=Face.platen(0.5))
    print(System(p).fingerprint())
    """
)


def test_fingerprint_of_a_callable_mu_is_stable_across_processes():
    runs = [subprocess.run([sys.executable, "-c", MU_SCRIPT], capture_output=True, text=True,
                           check=True).stdout.strip() for _ in range(2)]  # fmt: skip
    assert runs[0] == runs[1] and len(runs[0]) == 16
    # ... and tells two friction laws apart (values sampled, not the address)
    mesh = structured_mesh(37.5, 50.0, 3, 4)

    def law(scale):
        return lambda p: scale * np.ones_like(p)

    fps = {System(Problem(mesh, LinearElastic(15.0, 0.32), wall=WallContact(law(s)))).fingerprint()
           for s in (0.3, 0.36)}  # fmt: skip
    assert len(fps) == 2


def test_resume_with_changed_input_exits_2_naming_it(cli, tmp_path):
    code, _, err = cli(*SMALL_US, "--steps", "3", "--out", str(tmp_path), "--keep-checkpoint",
                       "--no-vtk")  # fmt: skip
    assert code == 0, err
    code, out, err = cli(*SMALL_US, "--steps", "3", "--set", "material.E=15.00004 MPa",
                         "--out", str(tmp_path), "--resume", "--no-vtk")  # fmt: skip
    assert code == 2 and out == ""
    assert "--resume" in err and "material.params.E" in err and "15.00004" in err
    code, _, err = cli(*SMALL_US, "--steps", "4", "--out", str(tmp_path), "--resume",
                       "--no-vtk")  # fmt: skip
    assert code == 2 and "load_path.dt" in err


def test_resume_across_processes_is_accepted_and_identical(tmp_path):
    args = [sys.executable, "-c", "from granucol.cli import main; main()", *SMALL_US,
            "--steps", "3", "--json", "--no-vtk",
            "--out", str(tmp_path)]  # fmt: skip
    first = subprocess.run([*args, "--keep-checkpoint"], capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    again = subprocess.run([*args, "--resume"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    a, b = json.loads(first.stdout), json.loads(again.stdout)
    assert a["loading_end_sigma_z_mean"] == b["loading_end_sigma_z_mean"]
    # the finished run (without --keep-checkpoint) removed its checkpoint
    assert not (tmp_path / "checkpoint-uniaxial-strain-elastic").exists()


# ------------------------------------------------------------------ restart reproducibility


@pytest.mark.parametrize(("model", "contact"), [("elastic", "exact"), ("drucker-prager", "exact"),
                                               ("cap", "exact"), ("cap", "penalty")])
def test_resume_reproduces_an_uninterrupted_run(tmp_path, model, contact):
    """Kill/restart emulation: 2 steps, checkpoint, a fresh System (a new process) resumes."""
    setup = uniaxial_strain(CASE, model=model, steps=4, contact=contact)
    full = solve(setup.problem, setup.path)
    assert full.converged and len(full.steps) == 4
    first = System(setup.problem)
    part = solve(setup.problem, setup.path, system=first,
                 on_step=lambda s: (write_checkpoint(tmp_path, first, s), s.step >= 2)[1])
    assert len(part.steps) == 2
    fresh = System(setup.problem)
    previous = read_checkpoint(tmp_path, fresh)
    assert previous[-1].state.c_scale == full.steps[1].state.c_scale > 0
    resumed = solve(setup.problem, setup.path, start=previous[-1].state, previous=previous,
                    system=fresh)  # fmt: skip
    assert [s.step for s in resumed.steps] == [1, 2, 3, 4]
    for a, b in zip(full.steps, resumed.steps, strict=True):
        np.testing.assert_allclose(b.state.u, a.state.u, rtol=1e-12, atol=1e-14)
        assert b.reactions["top"] == pytest.approx(a.reactions["top"], rel=1e-12)
    # physics of the resumed run: the wall is Coulomb's on every slipping node
    st = resumed.last.state
    slip = st.status == SLIP
    assert np.any(slip)
    np.testing.assert_allclose(np.abs(st.lam_t[slip]), CASE.wall.mu * st.lam_n[slip], rtol=1e-9)


# ------------------------------------------------------------------ failures as what they are


class _Broken(LinearElastic):
    """An elastic material with a coding error in its update after the first call."""

    def __init__(self, error):
        super().__init__(15.0, 0.32)
        self.error, self.calls = error, 0

    def update(self, stress, state, dstrain, tangent="consistent"):
        self.calls += 1
        if self.calls > 2:
            raise self.error("bug inside the material")
        return super().update(stress, state, dstrain, tangent)


@pytest.mark.parametrize("error", [ZeroDivisionError, TypeError, ValueError, KeyError])
def test_a_coding_error_in_the_material_propagates(error):
    mesh = structured_mesh(37.5, 50.0, 3, 4)
    problem = Problem(mesh, _Broken(error), wall=WallContact(0.36), top=Face.platen(0.5))
    with pytest.raises(error, match="bug inside"):
        list(iter_solve(problem, LoadPath.steps(2)))
    assert problem.material.calls == 3  # no cut-back retried it


def test_non_finite_material_values_still_cut_back():
    class _NaN(LinearElastic):
        def update(self, stress, state, dstrain, tangent="consistent"):
            up = super().update(stress, state, dstrain, tangent)
            return up._replace(stress=up.stress * np.nan)

    mesh = structured_mesh(37.5, 50.0, 3, 4)
    problem = Problem(mesh, _NaN(15.0, 0.32), wall=WallContact(0.36), top=Face.platen(0.5))
    with pytest.raises(ConvergenceError, match="minimum increment"):
        list(iter_solve(problem, LoadPath(dt=1.0, dt_min=0.1)))


# ------------------------------------------------------------------ the --out lock


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_second_run_into_a_held_folder_exits_2_naming_the_holder(cli, tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": holder.pid,
                                                      "host": os.uname().nodename}))
        code, out, err = cli(*SMALL_US, "--out", str(tmp_path))
        assert code == 2 and out == ""
        assert f"pid {holder.pid}" in err and "--out" in err
        assert len(err.strip().splitlines()) == 1
        assert sorted(p.name for p in tmp_path.iterdir()) == [LOCK_NAME]  # nothing mixed in
        code, _, err = cli("mobilize", "--method", "janssen", "--out", str(tmp_path))
        assert code == 2 and f"pid {holder.pid}" in err
    finally:
        holder.kill()
        holder.wait()


def test_a_stale_lock_of_a_dead_process_is_taken_over(cli, tmp_path):
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": _dead_pid(),
                                                  "host": os.uname().nodename}))
    code, _, err = cli(*SMALL_US, "--out", str(tmp_path), "--no-vtk")
    assert code == 0, err
    assert not (tmp_path / LOCK_NAME).exists()  # released at the end
    assert (tmp_path / "uniaxial-strain.json").exists()


def test_hold_folder_is_exclusive_between_processes(tmp_path):
    script = ("import sys; from granucol.io import hold_folder\n"
              "from granucol.errors import InputError\n"
              "try:\n    hold_folder(sys.argv[1]).__enter__()\n"
              "except InputError as e:\n    print(e); sys.exit(2)\n")  # fmt: skip
    with hold_folder(tmp_path):
        lock = json.loads((tmp_path / LOCK_NAME).read_text())
        assert lock["pid"] == os.getpid()
        other = subprocess.run([sys.executable, "-c", script, str(tmp_path)],
                               capture_output=True, text=True)  # fmt: skip
        assert other.returncode == 2 and f"pid {os.getpid()}" in other.stdout
        with hold_folder(tmp_path):  # re-entrant within the process
            pass
        assert (tmp_path / LOCK_NAME).exists()
    assert not (tmp_path / LOCK_NAME).exists()


def test_hold_folder_refuses_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match="not a folder"), hold_folder(f):
        pass


# ------------------------------------------------------------------ stale outputs


def test_rerun_with_fewer_steps_leaves_no_stale_vtu_and_no_checkpoint(cli, tmp_path):
    code, _, err = cli(*SMALL_US, "--steps", "4", "--out", str(tmp_path))
    assert code == 0, err
    vtk = tmp_path / "vtk-uniaxial-strain-elastic"
    assert len(list(vtk.glob("*.vtu"))) == 4
    assert not (tmp_path / "checkpoint-uniaxial-strain-elastic").exists()
    code, _, err = cli(*SMALL_US, "--steps", "2", "--out", str(tmp_path), "--keep-checkpoint")
    assert code == 0, err
    vtus = sorted(p.name for p in vtk.glob("*.vtu"))
    pvd = (vtk / "uniaxial-strain-elastic.pvd").read_text()
    assert len(vtus) == 2 and all(name in pvd for name in vtus)
    ckpt = tmp_path / "checkpoint-uniaxial-strain-elastic"
    assert sorted(p.name for p in ckpt.glob("step_*.npz")) == ["step_0001.npz", "step_0002.npz"]


# ------------------------------------------------------------------ progress


def test_fem_progress_reads_as_percent_of_load():
    from rich.progress import TextColumn

    from granucol.cli.common import progress

    bar = progress(disable=True, load=True)
    task = bar.add_task("fem", total=100)
    bar.update(task, completed=17)
    shown = [str(c.render(bar.tasks[0])) for c in bar.columns if hasattr(c, "render")
             and isinstance(c, TextColumn)]  # fmt: skip
    assert "load 17 %" in shown
    assert not any("17/100" in s for s in shown)


@pytest.mark.parametrize("damage", ["step", "info"])
def test_resume_from_a_damaged_checkpoint_exits_2(cli, tmp_path, damage):
    args = ("fem", "uniaxial-strain", "--set", "mesh.nr=4", "--set", "mesh.nz=5",
            "--out", str(tmp_path))
    code, _, err = cli(*args, "--keep-checkpoint")
    assert code == 0, err
    folder = tmp_path / "checkpoint-uniaxial-strain-cap"
    if damage == "step":  # a step file cut short by a crash
        last = sorted(folder.glob("step_*.npz"))[-1]
        last.write_bytes(last.read_bytes()[:100])
    else:
        (folder / "checkpoint.json").write_text("garbage")
    code, out, err = cli(*args, "--resume")
    assert code == 2
    assert "--resume" in err and "unreadable checkpoint" in err
    assert len(err.strip().splitlines()) == 1
