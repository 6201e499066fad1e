"""The report as one self-contained HTML page: figures embedded as PNG data URIs."""

from __future__ import annotations

import base64
import html
import io
import platform
from typing import Any

from granucol.cases import Case
from granucol.report.model import Section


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


def _inputs(case: Case, sections: list[Section]) -> list[list[str]]:
    """The case's keys for the Inputs table, with the FE mesh each section ran.

    ``mesh.nr`` and ``mesh.nz`` unset mean "each analysis's own mesh": those rows are
    left out and every mesh a section ran is listed after the ``mesh`` keys instead
    (a quick report runs coarser meshes than the case's, so they are listed either way).
    """
    used = [[f"mesh (nr x nz), {what}", mesh] for s in sections for what, mesh in s.meshes]
    rows = []
    for key, value in _flatten(case.to_display()):
        if value == "None":
            value = "not set"
        elif value == "[]":
            value = "none"
        if key not in ("mesh.nr", "mesh.nz") or value != "not set":
            rows.append([key, value])
        if key == "mesh.nz":
            rows += used
            used = []
    return rows + used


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
    parts.append(_table("Case (resolved units)", ["key", "value"], _inputs(case, sections)))
    parts.append("<h2>Versions</h2>")
    parts.append(_table("Software", ["package", "version"], _versions()))
    parts.append("</body></html>")
    return "\n".join(parts)
