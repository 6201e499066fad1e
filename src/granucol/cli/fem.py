"""``granucol fem long-column`` and ``granucol fem uniaxial-strain`` (thesis 6.1.2, 6.2)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from granucol.cli import app
from granucol.cli.common import (
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    progress,
    quantity_option,
    resolve_case,
)
from granucol.errors import ConvergenceError, InputError
from granucol.io import save_figure, write_csv, write_json, write_netcdf

fem_app = typer.Typer(
    help="Axisymmetric FE of the column with wall friction.", no_args_is_help=True
)
app.add_typer(fem_app, name="fem")

ContactOption = Annotated[
    str, typer.Option("--contact", help="Wall contact: exact (active set) or penalty.")
]
TopOption = Annotated[
    str, typer.Option("--top", help="Top face radial condition: rough (u_r = 0) or smooth.")
]
ResumeOption = Annotated[
    bool, typer.Option("--resume", help="Continue from the checkpoint in OUT/checkpoint.")
]
VtkOption = Annotated[
    bool, typer.Option("--vtk/--no-vtk", help="Write VTK (.vtu/.pvd) and XDMF with --out.")
]


def _rough(top: str) -> bool:
    if top not in ("rough", "smooth"):
        raise InputError(f"must be rough or smooth, got {top!r}", field="--top")
    return top == "rough"


def _run(
    setup: Any,
    outputs: Outputs,
    resume: bool,
    show_progress: bool,
    label: str,
    tangent: str = "material",
) -> Any:
    """Solve with a progress bar, a checkpoint per converged step and ``--resume``."""
    from granucol.fem import SolverOptions, System, solve
    from granucol.fem.output import read_checkpoint, write_checkpoint

    if tangent not in ("material", "numerical"):
        raise InputError(f"must be material or numerical, got {tangent!r}", field="--tangent")
    options = SolverOptions(tangent=tangent)
    system = System(setup.problem, tangent=tangent)
    ckpt: Path | None = outputs.path(f"checkpoint-{label}") if outputs.enabled else None
    previous, start = None, None
    if resume:
        if ckpt is None:
            raise InputError("needs --out (the checkpoint lives in OUT)", field="--resume")
        previous = read_checkpoint(ckpt, system)
        start = previous[-1].state if previous else None
    with progress(disable=not show_progress) as bar:
        task = bar.add_task(f"fem {label}", total=100)

        def on_step(step: Any) -> bool:
            if ckpt is not None:
                write_checkpoint(ckpt, system, step)
            bar.update(task, completed=int(round(100 * step.t / setup.path.t_end)))
            return False

        result = solve(
            setup.problem, setup.path, options=options, start=start, previous=previous,
            on_step=on_step, system=system,
        )  # fmt: skip
    if not result.converged:
        raise ConvergenceError(result.message)
    return result


def _save(outputs: Outputs, name: str, fig: Any) -> None:
    """Write a figure and close it (a long session of commands must not pile up figures)."""
    import matplotlib.pyplot as plt

    try:
        outputs.write(name, lambda p: save_figure(p, fig))
    finally:
        plt.close(fig)


def _fem_outputs(outputs: Outputs, result: Any, label: str, vtk: bool, attrs: dict) -> None:
    from granucol.fem.output import to_dataset, write_vtk, write_xdmf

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
    case: CaseOption = "alumina-pmma",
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
    vtk: VtkOption = True,
) -> None:
    """The long elastic column with a frictional wall vs Fourier-Bessel (Figs 6.2-6.9)."""
    from granucol.fem.problems import compare_fourier_bessel, long_column
    from granucol.fem.results import summary

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    L = quantity_option(length, "length", "--length")
    assert L is not None
    if compare and c.column.length > L:
        raise InputError(
            f"the compared depth {c.column.length:g} mm exceeds --length {L:g} mm",
            field="column.length",
        )
    setup = long_column(c, length=L, contact=contact, top_rough=_rough(top))
    result = _run(setup, outputs, resume, not as_json, "long-column")
    payload = summary(result)
    payload["problem"] = "long-column"
    payload["mesh"] = _mesh_info(setup.problem.mesh)
    cmp = compare_fourier_bessel(c, result) if compare else None
    if cmp is not None:
        payload["fourier_bessel"] = {"depth": cmp["length"], **cmp["errors"]}

    if outputs.enabled:
        _fem_outputs(outputs, result, "long-column", vtk, {"case": c.name})
        outputs.write("long-column.json", lambda p: write_json(p, payload))
        if cmp is not None:
            from granucol.plots import fem as fplots

            for name, fig in fplots.long_column_fields(cmp).items():
                _save(outputs, f"{name}.png", fig)
            _save(outputs, "long_column_profiles.png", fplots.long_column_profiles(cmp))
            outputs.write(
                "long_column_wall.csv",
                lambda p: write_csv(
                    p,
                    {
                        "z_mm": cmp["wall"]["z"],
                        "tau_fe_MPa": cmp["wall"]["tau_fe"],
                        "tau_fb_MPa": cmp["wall"]["tau_exact"],
                        "sigma_r_fe_MPa": cmp["wall"]["sigma_r_fe"],
                        "sigma_r_fb_MPa": cmp["wall"]["sigma_r_exact"],
                    },
                ),
            )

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
        for path in outputs.written:
            con.print(f"  wrote {path}")

    emit(payload, as_json, render)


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
    case: CaseOption = "alumina-pmma",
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
    vtk: VtkOption = True,
) -> None:
    """The uniaxial strain test pushed by a rigid platen (Figs 6.10-6.14)."""
    from granucol.cases import MATERIAL_MODELS
    from granucol.fem.problems import MEASURED_LOADING_END_STRESS, uniaxial_strain
    from granucol.fem.results import face_section, summary

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    if model is not None and model not in MATERIAL_MODELS:
        raise InputError(f"must be one of {', '.join(MATERIAL_MODELS)}", field="--model")
    L = quantity_option(length, "length", "--length")
    d = quantity_option(displacement, "length", "--displacement")
    assert L is not None and d is not None
    main_model = model or c.material.model
    models = [main_model]
    if compare_elastic and main_model != "elastic":
        models.append("elastic")
    rough = _rough(top)
    runs: dict[str, Any] = {}
    for name in models:
        setup = uniaxial_strain(
            c, model=name, length=L, displacement=d, steps=steps if name == main_model else None,
            contact=contact, top_rough=rough,
        )  # fmt: skip
        label = f"uniaxial-strain-{name}"
        runs[name] = (setup, _run(setup, outputs, resume, not as_json, label, tangent))
    main = runs[main_model][1]
    payload = summary(main)
    payload["problem"] = "uniaxial-strain"
    payload["model"] = main_model
    payload["mesh"] = _mesh_info(runs[main_model][0].problem.mesh)
    payload["measured_loading_end_sigma_z"] = MEASURED_LOADING_END_STRESS
    payload["ratio_to_measured"] = payload["loading_end_sigma_z_mean"] / MEASURED_LOADING_END_STRESS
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

    if outputs.enabled:
        from granucol.plots import fem as fplots

        profiles = {}
        for name, (_, res) in runs.items():
            s = summary(res)
            profiles[name] = {**s, "top": face_section(res.system, res.last.state.stress)}
            _fem_outputs(outputs, res, f"uniaxial-strain-{name}", vtk, {"case": c.name})
        fig = fplots.uniaxial_strain(profiles, MEASURED_LOADING_END_STRESS)
        _save(outputs, "uniaxial_strain.png", fig)
        outputs.write("uniaxial-strain.json", lambda p: write_json(p, payload))

    def render() -> None:
        con = console()
        for name, (_, res) in runs.items():
            s = summary(res)
            ratio = s["loading_end_sigma_z_mean"] / MEASURED_LOADING_END_STRESS
            _print_summary(con, s, f"Uniaxial strain test '{c.name}', {name}, {payload['mesh']}")
            con.print(f"  measured {MEASURED_LOADING_END_STRESS} MPa: ratio {ratio:.3g}")
        for path in outputs.written:
            con.print(f"  wrote {path}")

    emit(payload, as_json, render)
