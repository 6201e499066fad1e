"""Why the experiments are 3-5 times the models (thesis section 6.3.3, Figs 6.20-6.21):
every mechanism side by side (:mod:`granucol.studies.gap`)."""

from __future__ import annotations

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt


def gap_section(case: Case, quick: bool = False) -> Section:
    from granucol.plots import mobilization as mplots
    from granucol.studies import gap

    table = gap.gap_table(case, fe_mesh=gap.HELD_MESH)
    sec = Section(
        "Why the experiments are 3-5 x the models (section 6.3.3, Figs 6.20-6.21)",
        f"Each mechanism's mobilization stress over Janssen's support model (eq 6.7, "
        f"{fmt(table.reference)} MPa at the case's support {case.loading.support:g} MPa); the "
        f"thesis measured {gap.MEASURED_BAND[0]:g}-{gap.MEASURED_BAND[1]:g} x, scattered by "
        f"{100 * gap.MEASURED_SCATTER[0]:.0f} % within a day and "
        f"{100 * gap.MEASURED_SCATTER[1]:.0f} % between days. FE rows on 8 x 16 elements; the "
        "DEM rows from the stored DEM run. Command: granucol mobilize gap.",
    )
    sec.figures.append(("Mechanisms against the measured band",
                        mplots.mechanism_ratios(table.rows, gap.MEASURED_BAND)))
    header = ["mechanism", "model", "inputs", "not measured", "sigma_load [MPa]",
              "/ support model"]
    body = [[r.mechanism, r.model, r.inputs + (f" ({r.note})" if r.note else ""), r.unmeasured,
             "" if r.sigma_load is None else fmt(r.sigma_load),
             "" if r.ratio is None else f"{r.ratio:.3g}"] for r in table.rows]
    sec.tables.append(("Mechanisms side by side", header, body))
    verdicts = []
    for v in table.verdicts:
        m = v["material_model"]
        verdicts.append([v["mechanism"], f"{v['largest_ratio']:.3g} ({v['by']}; {v['inputs']})",
                         "yes" if v["reaches_band"] else "no",
                         "" if m is None else f"{m['ratio']:.3g} ({m['by']})",
                         "yes" if v["material_model_reaches_band"] else "no",
                         v["unmeasured"]])
    sec.tables.append(("Which mechanism reaches the band with plausible inputs",
                       ["mechanism", "largest ratio", "reaches 3 x", "by a model of the "
                        "material", "reaches 3 x", "not measured"], verdicts))
    reach = [v["mechanism"] for v in table.verdicts if v["material_model_reaches_band"]]
    sec.rows.append(Row("section 6.3.3", "experiments over the models", "3-5 x",
                        "reached by a model of the material: " + (", ".join(reach) or "none")))
    return sec
