"""``granucol fem long-column`` and ``granucol fem uniaxial-strain`` (thesis 6.1.2, 6.2)."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Annotated, Any

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    command_group,
    console,
    emit,
    option_names,
    print_each_written,
    progress,
    quantity_option,
    resolve_case,
)
from granucol.errors import ConvergenceError, InputError

fem_app = command_group("fem", "Axisymmetric FE of the column with wall friction.")

ContactOption = Annotated[
    str, typer.Option("--contact", help="Wall contact: exact (active set) or penalty.")
]
TopOption = Annotated[
    str, typer.Option("--top", help="Top face radial condition: rough (u_r = 0) or smooth.")
]
ResumeOption = Annotated[
    bool,
    typer.Option(
        "--resume",
        help="Continue from the checkpoint in OUT/checkpoint-<problem> (left by a run that "
        "stopped, or by --keep-checkpoint); refused when an input changed.",
    ),
]
KeepCheckpointOption = Annotated[
    bool,
    typer.Option(
        "--keep-checkpoint",
        help="Keep OUT/checkpoint-<problem> after a finished run (default: removed).",
    ),
]
#: the parameters of granucol.fem.problems -> the options of these commands
FEM_FLAGS = {"length": "--length", "contact": "--contact", "displacement": "--displacement",
             "steps": "--steps"}

VtkOption = Annotated[
    bool, typer.Option("--vtk/--no-vtk", help="Write VTK (.vtu/.pvd) and XDMF with --out.")
]


def _rough(top: str) -> bool:
    if top not in ("rough", "smooth"):
        raise InputError(f"must be rough or smooth, got {top!r}", field="--top")
    return top == "rough"


def _holding(outputs: Outputs) -> contextlib.AbstractContextManager:
    """Hold ``--out`` for the run (a second run into it exits 2), nothing without it."""
    from granucol.io import hold_folder

    return hold_folder(outputs.folder) if outputs.folder is not None else contextlib.nullcontext()


def _run(
    setup: Any,
    outputs: Outputs,
    resume: bool,
    show_progress: bool,
    label: str,
    tangent: str = "material",
    checkpoints: list[Path] | None = None,
) -> Any:
    """Solve with a progress bar, a checkpoint per converged step and ``--resume``.

    The checkpoint folder is appended to ``checkpoints`` (the command removes
    it once its outputs are written, unless ``--keep-checkpoint``).
    """
    from granucol.fem import SolverOptions, System, solve
    from granucol.fem.fingerprint import NotFingerprintable
    from granucol.fem.output import clear_checkpoint, read_checkpoint, write_checkpoint

    if tangent not in ("material", "numerical"):
        raise InputError(f"must be material or numerical, got {tangent!r}", field="--tangent")
    options = SolverOptions(tangent=tangent)
    system = System(setup.problem, tangent=tangent)
    ckpt: Path | None = outputs.path(f"checkpoint-{label}") if outputs.enabled else None
    components = None
    if ckpt is not None:
        try:
            components = system.fingerprint_components(setup.path, options)
        except NotFingerprintable as exc:
            if resume:
                raise InputError(str(exc), field="--resume") from None
            ckpt = None  # an input that cannot be identified: no checkpoint rather than a wrong one
    previous, start = None, None
    if resume:
        if ckpt is None:
            raise InputError("needs --out (the checkpoint lives in OUT)", field="--resume")
        with option_names({"folder": "--resume"}):
            previous = read_checkpoint(ckpt, system, components)
        start = previous[-1].state if previous else None
    elif ckpt is not None:
        clear_checkpoint(ckpt)  # a fresh run never continues an older one's steps
    if ckpt is not None and checkpoints is not None:
        checkpoints.append(ckpt)
    with progress(disable=not show_progress, load=True) as bar:
        task = bar.add_task(f"fem {label}", total=100)

        def on_step(step: Any) -> bool:
            if ckpt is not None:
                write_checkpoint(ckpt, system, step, components)
            bar.update(task, completed=int(round(100 * step.t / setup.path.t_end)))
            return False

        result = solve(
            setup.problem, setup.path, options=options, start=start, previous=previous,
            on_step=on_step, system=system,
        )  # fmt: skip
    if not result.converged:
        raise ConvergenceError(result.message)
    return result


def _has_checkpoint(outputs: Outputs, label: str) -> bool:
    return outputs.enabled and (outputs.path(f"checkpoint-{label}") / "checkpoint.json").exists()


def _drop_checkpoints(checkpoints: list[Path], keep: bool) -> None:
    """A finished run's checkpoints are no longer needed (they can be large)."""
    from granucol.fem.output import clear_checkpoint

    if not keep:
        for ckpt in checkpoints:
            clear_checkpoint(ckpt)


def _save(outputs: Outputs, name: str, fig: Any) -> None:
    """Write a figure and close it (a long session of commands must not pile up figures)."""
    import matplotlib.pyplot as plt

    from granucol.io import save_figure

    try:
        outputs.write(name, lambda p: save_figure(p, fig))
    finally:
        plt.close(fig)


def _fem_outputs(outputs: Outputs, result: Any, label: str, vtk: bool, attrs: dict) -> None:
    from granucol.fem.output import to_dataset, write_vtk, write_xdmf
    from granucol.io import write_netcdf

    if not outputs.enabled:
        return
    ds = to_dataset(result, attrs)
    outputs.write(f"{label}.nc", lambda p: write_netcdf(p, ds))
    if vtk:
        outputs.write(f"{label}.xdmf", lambda p: write_xdmf(p, result))
        outputs.written.append(outputs.path(f"{label}.h5"))
        assert outputs.folder is not None
        outputs.written.extend(write_vtk(outputs.folder / f"vtk-{label}", result, prefix=label))


def _print_summary(con: Any, s: dict[str, Any], title: str) -> None:
    con.print(title)
    con.print(
        f"  loading-end mean sigma_z = {s['loading_end_sigma_z_mean']:.6g} MPa, "
        f"top reaction = {s['reaction_top']:.6g} N, bottom = {s['reaction_bottom']:.6g} N"
    )
    con.print(
        f"  wall friction = {s['wall_friction_force']:.6g} N, "
        f"wall normal = {s['wall_normal_force']:.6g} N, "
        f"force balance error = {s['force_balance_error']:.2e}"
    )
    iters = [n["iterations"] for n in s["newton"]]
    con.print(f"  steps = {len(iters)}, Newton iterations = {iters}")
    if "wall" in s:
        status = s["wall"]["status"]
        counts = {k: status.count(k) for k in ("stick", "slip", "open")}
        con.print(f"  wall nodes: {counts}")


@fem_app.command("long-column")
def long_column_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    length: Annotated[
        str, typer.Option("--length", help="FE column length, units allowed (thesis: 350 mm).")
    ] = "350 mm",
    contact: ContactOption = "exact",
    top: TopOption = "rough",
    compare: Annotated[
        bool,
        typer.Option("--compare/--no-compare", help="Compare with the Fourier-Bessel solution."),
    ] = True,
    resume: ResumeOption = False,
    keep_checkpoint: KeepCheckpointOption = False,
    vtk: VtkOption = True,
) -> None:
    """The long elastic column with a frictional wall vs Fourier-Bessel (Figs 6.2-6.9)."""
    from granucol.fem.problems import long_column
    from granucol.fem.results import summary
    from granucol.validation.fourier_bessel import compare_fourier_bessel

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    L = quantity_option(length, "length", "--length")
    assert L is not None
    if compare and c.column.length > L:
        raise InputError(
            f"the compared depth {c.column.length:g} mm exceeds --length {L:g} mm",
            field="column.length",
        )
    ckpts: list[Path] = []
    with _holding(outputs):
        with option_names(FEM_FLAGS):
            setup = long_column(c, length=L, contact=contact, top_rough=_rough(top))
        result = _run(setup, outputs, resume, not as_json, "long-column", checkpoints=ckpts)
        payload = summary(result)
        payload["problem"] = "long-column"
        payload["mesh"] = _mesh_info(setup.problem.mesh)
        cmp = compare_fourier_bessel(c, result) if compare else None
        if cmp is not None:
            payload["fourier_bessel"] = {"depth": cmp["length"], **cmp["errors"]}
        if outputs.enabled:
            _write_long_column(outputs, result, payload, cmp, vtk, c.name)
        _drop_checkpoints(ckpts, keep_checkpoint)

    def render() -> None:
        con = console()
        _print_summary(con, payload, f"Long elastic column '{c.name}', {payload['mesh']}")
        if cmp is not None:
            e = cmp["errors"]
            con.print(
                f"  vs Fourier-Bessel over 0..{cmp['length']:g} mm: section mean sigma_z max "
                f"diff {100 * e['section_sigma_z_mean_max_rel']:.2f} % of sigma_0, wall shear "
                f"max {100 * e['wall_tau_max_rel']:.2f} %, L2 {100 * e['wall_tau_l2_rel']:.2f} %"
            )
        print_each_written(con, outputs)

    emit(payload, as_json, render)


def _write_long_column(outputs: Outputs, result: Any, payload: dict[str, Any],
                       cmp: dict[str, Any] | None, vtk: bool, case_name: str) -> None:
    """The fields, the JSON and, with the comparison, its figures and wall table."""
    from granucol.io import write_csv, write_json

    _fem_outputs(outputs, result, "long-column", vtk, {"case": case_name})
    outputs.write("long-column.json", lambda p: write_json(p, payload))
    if cmp is None:
        return
    from granucol.plots import fem as fplots

    for name, fig in fplots.long_column_fields(cmp).items():
        _save(outputs, f"{name}.png", fig)
    _save(outputs, "long_column_profiles.png", fplots.long_column_profiles(cmp))
    wall = cmp["wall"]
    columns = {
        "z_mm": wall["z"],
        "tau_fe_MPa": wall["tau_fe"],
        "tau_fb_MPa": wall["tau_exact"],
        "sigma_r_fe_MPa": wall["sigma_r_fe"],
        "sigma_r_fb_MPa": wall["sigma_r_exact"],
    }
    outputs.write("long_column_wall.csv", lambda p: write_csv(p, columns))


def _mesh_info(mesh: Any) -> dict[str, Any]:
    return {
        "nr": mesh.nr,
        "nz": mesh.nz,
        "element": mesh.rule.kind,
        "integration": mesh.rule.integration,
        "radius": mesh.radius,
        "length": mesh.length,
    }


@fem_app.command("uniaxial-strain")
def uniaxial_strain_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    model: Annotated[
        str | None, typer.Option("--model", help="Material model (default: material.model).")
    ] = None,
    length: Annotated[
        str, typer.Option("--length", help="Sample height, units allowed (thesis: 50 mm).")
    ] = "50 mm",
    displacement: Annotated[
        str, typer.Option("--displacement", help="Platen displacement (thesis: 0.5 mm).")
    ] = "0.5 mm",
    steps: Annotated[
        int | None, typer.Option("--steps", help="Load increments (default 1 elastic, 20).")
    ] = None,
    contact: ContactOption = "exact",
    top: TopOption = "rough",
    compare_elastic: Annotated[
        bool,
        typer.Option("--compare-elastic/--no-compare-elastic", help="Also run elastic."),
    ] = True,
    tangent: Annotated[
        str,
        typer.Option(
            "--tangent",
            help="Newton matrix: the material's tangent, or numerical (finite differences of "
            "the update; for models without an algorithmic tangent such as cap-thesis).",
        ),
    ] = "material",
    resume: ResumeOption = False,
    keep_checkpoint: KeepCheckpointOption = False,
    vtk: VtkOption = True,
) -> None:
    """The uniaxial strain test pushed by a rigid platen (Figs 6.10-6.14)."""
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS, uniaxial_strain

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    models = _models(model, c, compare_elastic)
    main_model = models[0]
    L = quantity_option(length, "length", "--length")
    d = quantity_option(displacement, "length", "--displacement")
    assert L is not None and d is not None
    rough = _rough(top)
    ckpts: list[Path] = []
    with _holding(outputs):
        runs: dict[str, Any] = {}
        for name in models:
            with option_names(FEM_FLAGS):
                setup = uniaxial_strain(
                    c, model=name, length=L, displacement=d,
                    steps=steps if name == main_model else None, contact=contact,
                    top_rough=rough,
                )  # fmt: skip
            label = f"uniaxial-strain-{name}"
            # a run killed during the first model has stored nothing of the ones after it:
            # those start fresh on --resume
            started = resume and (name == main_model or _has_checkpoint(outputs, label))
            runs[name] = (setup, _run(setup, outputs, started, not as_json, label, tangent,
                                      ckpts))  # fmt: skip
        payload = _uniaxial_payload(runs, main_model, c)
        if outputs.enabled:
            _write_uniaxial(outputs, runs, payload, vtk, c.name)
        _drop_checkpoints(ckpts, keep_checkpoint)

    def render() -> None:
        from granucol.fem.results import summary

        con = console()
        for name, (_, res) in runs.items():
            s = summary(res)
            ratio = s["loading_end_sigma_z_mean"] / MEASURED_LOADING_END_STRESS
            _print_summary(con, s, f"Uniaxial strain test '{c.name}', {name}, {payload['mesh']}")
            con.print(f"  measured {MEASURED_LOADING_END_STRESS} MPa: ratio {ratio:.3g}")
        print_each_written(con, outputs)

    emit(payload, as_json, render)


def _models(model: str | None, case: Any, compare_elastic: bool) -> list[str]:
    """``--model`` (default: the case's), then elastic to compare with."""
    from granucol.cases import MATERIAL_MODELS

    if model is not None and model not in MATERIAL_MODELS:
        raise InputError(f"must be one of {', '.join(MATERIAL_MODELS)}", field="--model")
    main = model or case.material.model
    return [main, "elastic"] if compare_elastic and main != "elastic" else [main]


def _uniaxial_payload(runs: dict[str, Any], main_model: str, case: Any) -> dict[str, Any]:
    """The main model's summary against the measured stress, with the elastic run's (and
    the cap's R solved for material.k0_nc, where set)."""
    from granucol.constitutive.k0_nc import calibration_fields
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS
    from granucol.fem.results import summary

    payload = summary(runs[main_model][1])
    payload["problem"] = "uniaxial-strain"
    payload["model"] = main_model
    payload["mesh"] = _mesh_info(runs[main_model][0].problem.mesh)
    payload["measured_loading_end_sigma_z"] = MEASURED_LOADING_END_STRESS
    payload["ratio_to_measured"] = (
        payload["loading_end_sigma_z_mean"] / MEASURED_LOADING_END_STRESS
    )
    payload.update(calibration_fields(case, main_model))
    if main_model != "elastic" and "elastic" in runs:
        el = summary(runs["elastic"][1])
        payload["elastic"] = {
            "loading_end_sigma_z_mean": el["loading_end_sigma_z_mean"],
            "ratio_to_measured": el["loading_end_sigma_z_mean"] / MEASURED_LOADING_END_STRESS,
            "reaction_top": el["reaction_top"],
            "force_balance_error": el["force_balance_error"],
            "wall": el["wall"],
            "section": el["section"],
            "axis": el["axis"],
        }
    return payload


def _write_uniaxial(outputs: Outputs, runs: dict[str, Any], payload: dict[str, Any],
                    vtk: bool, case_name: str) -> None:
    """The fields of every run, the figure of their profiles and the JSON."""
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS
    from granucol.fem.results import face_section, summary
    from granucol.io import write_json
    from granucol.plots import fem as fplots

    profiles = {}
    for name, (_, res) in runs.items():
        s = summary(res)
        profiles[name] = {**s, "top": face_section(res.system, res.last.state.stress)}
        _fem_outputs(outputs, res, f"uniaxial-strain-{name}", vtk, {"case": case_name})
    fig = fplots.uniaxial_strain(profiles, MEASURED_LOADING_END_STRESS)
    _save(outputs, "uniaxial_strain.png", fig)
    outputs.write("uniaxial-strain.json", lambda p: write_json(p, payload))
