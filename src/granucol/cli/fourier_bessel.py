"""``granucol fourier-bessel``: exact elastic solution and K(z) improvement (thesis ch. 3)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Literal

import typer

from granucol import fourier_bessel as fb
from granucol.cli.application import app
from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    print_written,
    quantity_option,
    resolve_case,
)
from granucol.errors import InputError

if TYPE_CHECKING:
    import numpy as np

RADIAL_POINTS = 41


@app.command("fourier-bessel")
def fourier_bessel_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    terms: Annotated[
        int | None, typer.Option("--terms", help="Series terms N (default: fourier_bessel.terms).")
    ] = None,
    sampling_length: Annotated[
        str | None,
        typer.Option(
            "--sampling-length",
            help="Sampling length L > column length, units allowed "
            "(default: fourier_bessel.sampling_length).",
        ),
    ] = None,
    iterations: Annotated[
        int | None,
        typer.Option(
            "--iterations", help="K(z) improvement passes (default: fourier_bessel.iterations)."
        ),
    ] = None,
    points: Annotated[int, typer.Option("--points", help="Depth points on [0, Lcyl].")] = 151,
    method: Annotated[
        str, typer.Option("--method", help="K(z) update: regression (Fig 3.13) or profile.")
    ] = "regression",
) -> None:
    """Fourier-Bessel solution (Janssen-shear wall), mu_close and the K(z) iteration."""
    import numpy as np

    c = resolve_case(case, set_)
    outputs = Outputs(out)
    _check_options(terms, iterations, points, method)
    L = quantity_option(sampling_length, "length", "--sampling-length")
    try:
        problem = fb.from_case(c, terms=terms, sampling_length=L)
    except InputError as exc:
        if L is not None and exc.field == "fourier_bessel.sampling_length":
            raise InputError(exc.message, field="--sampling-length") from None
        raise
    n_iter = c.fourier_bessel.iterations if iterations is None else iterations
    z = np.linspace(0.0, problem.length, points)
    chosen: Literal["regression", "profile"] = "profile" if method == "profile" else "regression"
    result = fb.improve(problem, n_iter, z=z, method=chosen)
    payload = _payload(problem, result, z, method)
    if outputs.enabled:
        _write_outputs(outputs, problem, result, n_iter)

    def render() -> None:
        _render(c.name, problem, result, method)
        print_written(outputs)

    emit(payload, as_json, render)


def _check_options(terms: int | None, iterations: int | None, points: int, method: str) -> None:
    if terms is not None:
        fb.check_terms(terms, "--terms")
    if iterations is not None and iterations < 0:
        raise InputError(f"must be >= 0, got {iterations}", field="--iterations")
    if not 2 <= points <= 100_000:
        raise InputError(f"must lie in [2, 100000], got {points}", field="--points")
    if method not in ("regression", "profile"):
        raise InputError(f"must be 'regression' or 'profile', got {method!r}", field="--method")


def _payload(
    problem: fb.FourierBesselProblem, result: fb.Improvement, z: np.ndarray, method: str
) -> dict:
    return {
        "z": z,
        "iterations": [
            {
                "K": it.K,
                "mu_close": it.mu_close,
                "error_max": it.error(problem.mu)["max"],
                "error_mean": it.error(problem.mu)["mean"],
            }
            for it in result.iterations
        ],
        "terms": problem.terms,
        "sampling_length": problem.sampling_length,
        "mu": problem.mu,
        "K0": problem.K,
        "method": method,
        "units": {"z": "mm", "sampling_length": "mm"},
    }


def _render(name: str, problem: fb.FourierBesselProblem, result: fb.Improvement,
            method: str) -> None:
    con = console()
    con.print(
        f"Fourier-Bessel '{name}': N = {problem.terms}, L = {problem.sampling_length:g} mm, "
        f"Lcyl = {problem.length:g} mm, R = {problem.radius:g} mm, nu = {problem.nu:g}, "
        f"mu = {problem.mu:g}, K0 = {problem.K:.4f}, K(z) update: {method}"
    )
    con.print(
        f"{'iteration':>9} {'K min':>8} {'K max':>8} {'mu_close err max':>17} {'err mean':>9}"
    )
    for it in result.iterations:
        err = it.error(problem.mu)
        con.print(
            f"{it.index:>9d} {it.K.min():8.4f} {it.K.max():8.4f} "
            f"{100 * err['max']:16.3f}% {100 * err['mean']:8.3f}%"
        )


def _write_outputs(
    outputs: Outputs, problem: fb.FourierBesselProblem, result: fb.Improvement, n_iter: int
) -> None:
    """Compute every figure and data set first, then write them (no partial output)."""
    import numpy as np
    import xarray as xr

    from granucol import figure_data as views
    from granucol.io import write_csv, write_json, write_netcdf
    from granucol.plots import fourier_bessel as plots

    z = result.z
    r = np.linspace(0.0, problem.radius, RADIAL_POINTS)
    chosen = [result.iterations[0]] + ([result.final] if len(result.iterations) > 1 else [])
    fields = xr.concat(
        [it.solution.fields(r, z).expand_dims(iteration=[it.index]) for it in chosen],
        dim="iteration",
    )
    fields.attrs["method"] = result.method
    other = "profile" if result.method == "regression" else "regression"
    alt = fb.improve(problem, max(n_iter, 2), z=z, method=other)
    main = result if n_iter >= 2 else fb.improve(problem, 2, z=z, method=result.method)
    convergence = {
        f"{m.method}, max": [it.error(problem.mu)["max"] for it in m.iterations]
        for m in (main, alt)
    } | {
        f"{m.method}, mean": [it.error(problem.mu)["mean"] for it in m.iterations]
        for m in (main, alt)
    }
    study = fb.error_study(problem)
    columns = {"z_mm": z}
    for it in result.iterations:
        columns[f"K_{it.index}"] = it.K
        columns[f"mu_close_{it.index}"] = it.mu_close
    base = result.iterations[0].solution.fields(r, z)
    # each figure is rendered to PNG bytes and closed at once; files are written at the end
    rendered = {
        "fig3_8_eigenfunctions.png": _png(plots.eigenfunctions(views.eigenfunctions(problem))),
        "fig3_9_periodicity.png": _png(plots.periodicity(views.periodicity(problem))),
        "fig3_10_sampling_error.png": _png(plots.sampling_error(views.sampling_error(problem))),
        "fig3_11_truncation_error.png": _png(plots.truncation_error(
            views.truncation_error(problem))),
        "fig3_12_mu_close.png": _png(
            plots.mu_close(z, result.iterations[0].mu_close, problem.mu, f"N = {problem.terms}")
        ),
        "fig3_12_error_study.png": _png(plots.error_study(study)),
        "fig3_13_iteration_convergence.png": _png(plots.iteration_convergence(convergence)),
        "fig3_14_k_functions.png": _png(plots.k_functions(main, problem.K)),
        "fig3_15_mu_close_improved.png": _png(plots.improved_mu_close(main, problem.mu)),
    }
    for name, (prefix, _, _) in plots.FIELD_FIGURES.items():
        rendered[f"{prefix}_{name}.png"] = _png(plots.field_surface(base, name))
    outputs.write("fourier_bessel_fields.nc", lambda p: write_netcdf(p, fields))
    outputs.write("fourier_bessel_error_study.nc", lambda p: write_netcdf(p, study))
    outputs.write("fourier_bessel_iterations.csv", lambda p: write_csv(p, columns))
    outputs.write("fourier_bessel_convergence.json", lambda p: write_json(p, convergence))
    for name, data in rendered.items():
        outputs.write(name, lambda p, data=data: _write_bytes(p, data))


def _png(fig, dpi: int = 120) -> bytes:
    import io
    import warnings

    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    with warnings.catch_warnings():
        # mplot3d's projection sometimes warns of an overflow in a dot product (harmless)
        warnings.filterwarnings("ignore", "overflow encountered", RuntimeWarning, "mpl_toolkits")
        # a frictionless wall has zero error everywhere: nothing to show on a log axis
        warnings.filterwarnings("ignore", "Data has no positive values", UserWarning)
        fig.savefig(buffer, dpi=dpi, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _write_bytes(path, data: bytes) -> None:
    from granucol.io import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
