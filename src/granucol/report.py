"""The analysis report: one self-contained HTML page for a case.

It runs the reference analyses (Janssen, Fourier-Bessel with its K(z)
iterations, material-point tests, the FEM long column and uniaxial strain
test, the mobilization force), embeds every figure as a PNG data URI, and
collects the table of thesis numbers against ours from the numbers it has
just computed. Sections are plain functions ``(case, quick) -> Section``;
a section whose analysis is not part of this installation is skipped with
a note rather than faked.
"""

from __future__ import annotations

import base64
import html
import io
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.cases import Case


@dataclass
class Row:
    """One line of the reproduction table."""

    reference: str
    quantity: str
    thesis: str
    ours: str


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list[tuple[str, Any]] = field(default_factory=list)  # (caption, matplotlib figure)
    tables: list[tuple[str, list[str], list[list[str]]]] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)
    seconds: float = 0.0


def _fmt(value: float, digits: int = 5) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


# ------------------------------------------------------------------ sections


def janssen_section(case: Case, quick: bool = False) -> Section:
    from granucol import janssen
    from granucol.mobilization import janssen_curves, janssen_mobilization
    from granucol.plots import janssen as jplots

    ds = janssen.profile(case)
    column = janssen.column_from_case(case)
    sec = Section(
        "Janssen's analysis",
        f"K = {column.K:.4f} ({case.janssen.K}), mu = {case.wall.mu:g}, "
        f"R = {case.column.radius:g} mm, L = {case.column.length:g} mm, "
        f"surcharge {case.loading.surcharge:g} MPa (eqs 2.12-2.14).",
    )
    sec.figures.append(("Fig 2.9: Janssen stresses along the depth", jplots.stress_profile(ds)))
    supports, vs_s, lengths, vs_l = janssen_curves(case, [0.002, 0.006, 0.010],
                                                   np.linspace(0.0, 250.0, 51))
    sec.figures.append(("Fig 6.20 (Janssen line): mobilization stress vs support stress",
                        jplots.mobilization_lines(supports, vs_s, "support stress [MPa]",
                                                  f"L = {case.column.length:g} mm")))
    sec.figures.append(("Fig 6.21 (Janssen line): mobilization stress vs column length",
                        jplots.mobilization_lines(lengths, vs_l, "column length [mm]",
                                                  f"support {case.loading.support:g} MPa")))
    result = janssen_mobilization(case)
    sec.tables.append((
        "Mobilization (eq 6.7)", ["support [MPa]", "sigma_load [MPa]", "force [N]"],
        [[_fmt(s), _fmt(v), _fmt(v * column.area)] for s, v in zip(supports, vs_s, strict=True)],
    ))
    thesis = {0.010: "0.0388", 0.006: "0.0233", 0.002: "0.0078"}
    if case.column.length == 150.0 and case.wall.mu == 0.36 and case.column.radius == 37.5:
        for s, v in zip(supports, vs_s, strict=True):
            sec.rows.append(Row("Fig 6.18", f"Janssen sigma_load, support {s:g} MPa",
                                thesis[float(s)], _fmt(v)))
    sec.text += (f" Mobilization of this case: sigma_load = {_fmt(result['sigma_load'])} MPa, "
                 f"F = {_fmt(result['force'])} N.")
    return sec


SECTIONS: list[tuple[str, str]] = [
    # (module:function, title shown if unavailable)
    ("granucol.report:janssen_section", "Janssen's analysis"),
    ("granucol.report_sections:fourier_bessel_section", "Fourier-Bessel solution"),
    ("granucol.report_sections:material_point_section", "Material-point tests"),
    ("granucol.report_sections:fem_long_column_section", "FEM long elastic column"),
    ("granucol.report_sections:fem_uniaxial_section", "FEM uniaxial strain test"),
    ("granucol.report_sections:mobilization_section", "Mobilization force by FEM"),
]


def _load(target: str) -> Callable[[Case, bool], Section] | None:
    import importlib

    module_name, _, name = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError:
        return None
    return getattr(module, name, None)


def run_sections(case: Case, quick: bool = False,
                 on_section: Callable[[str], None] | None = None) -> list[Section]:
    import matplotlib

    matplotlib.rcParams["figure.max_open_warning"] = 0  # figures are closed when rendered
    sections = []
    for target, title in SECTIONS:
        if on_section:
            on_section(title)
        func = _load(target)
        if func is None:
            sections.append(Section(title, "Not part of this installation."))
            continue
        start = time.perf_counter()
        sec = func(case, quick)
        sec.seconds = time.perf_counter() - start
        sections.append(sec)
    return sections


# ------------------------------------------------------------------ HTML


def _png_data_uri(figure: Any) -> str:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def _versions() -> list[list[str]]:
    import importlib.metadata as md

    from granucol import __version__

    rows = [["granucol", __version__], ["python", platform.python_version()]]
    for name in ("numpy", "scipy", "matplotlib", "xarray", "pint", "pydantic", "dask"):
        try:
            rows.append([name, md.version(name)])
        except md.PackageNotFoundError:
            continue
    return rows


def _table(caption: str, header: list[str], body: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                   for r in body)
    return (f"<table><caption>{html.escape(caption)}</caption><thead><tr>{head}</tr></thead>"
            f"<tbody>{rows}</tbody></table>")


def _flatten(data: dict, prefix: str = "") -> list[list[str]]:
    rows = []
    for k, v in data.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and v and all(not isinstance(x, dict) for x in v.values()) \
                and key.startswith("uncertainty.parameters"):
            rows.append([key, ", ".join(f"{a}={b}" for a, b in v.items())])
        elif isinstance(v, dict):
            rows.extend(_flatten(v, key))
        else:
            rows.append([key, str(v)])
    return rows


CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222} h1{border-bottom:2px solid #446} h2{margin-top:2em;color:#335}
figure{display:inline-block;margin:0.5em;vertical-align:top;max-width:520px}
figure img{max-width:100%;border:1px solid #ccc} figcaption{font-size:0.9em;color:#555}
table{border-collapse:collapse;margin:1em 0} td,th{border:1px solid #bbb;padding:0.25em 0.6em;
font-size:0.9em} caption{font-weight:bold;text-align:left;padding:0.3em 0}
.note{color:#666;font-size:0.9em}
"""


def render_html(case: Case, sections: list[Section]) -> str:
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>granucol report: {html.escape(case.name)}</title>"
             f"<style>{CSS}</style></head><body>",
             f"<h1>granucol report: {html.escape(case.name)}</h1>",
             f"<p>{html.escape(case.description)}</p>",
             "<p class='note'>Stresses of the column are compression-positive (MPa); lengths in "
             "mm, forces in N.</p>"]
    rows = [r for s in sections for r in s.rows]
    parts.append("<h2 id='reproduction'>Thesis numbers against ours</h2>")
    parts.append(_table("Reproduction (computed in this run)",
                        ["thesis", "quantity", "thesis value", "ours"],
                        [[r.reference, r.quantity, r.thesis, r.ours] for r in rows]))
    for sec in sections:
        parts.append(f"<h2>{html.escape(sec.title)}</h2>")
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        for caption, header, body in sec.tables:
            parts.append(_table(caption, header, body))
        for caption, figure in sec.figures:
            parts.append(f"<figure><img src='{_png_data_uri(figure)}' alt='{html.escape(caption)}'>"
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        if sec.seconds:
            parts.append(f"<p class='note'>computed in {sec.seconds:.1f} s</p>")
    parts.append("<h2>Inputs</h2>")
    parts.append(_table("Case (resolved units)", ["key", "value"], _flatten(case.to_display())))
    parts.append("<h2>Versions</h2>")
    parts.append(_table("Software", ["package", "version"], _versions()))
    parts.append("</body></html>")
    return "\n".join(parts)
