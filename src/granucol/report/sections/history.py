"""The load-history section: the mobilization force after fill, preload, release and bottom.

The support stress of the thesis's model (section 3.6.3) is replaced by a history a user can
state (:mod:`granucol.mobilization.history`): the FE column is preloaded from the top,
released, then pushed with the support model or with its bottom taken away. All numbers come from
:func:`granucol.report.sections.history_data.section_data` in this run, on coarse meshes; the
held column (:mod:`.history_held`) is computed in this run too, its map is the stored one
(:func:`granucol.studies.history_map.stored_map`).
"""

from __future__ import annotations

import math

from granucol.cases import Case
from granucol.report.model import Row, Section, fmt

#: the sweep of the report: coarse meshes keep the section at a few seconds
REPORT_MESH = (8, 16)
QUICK_MESH = (6, 12)
PRELOADS = (0.0125, 0.025, 0.05, 0.1)
QUICK_PRELOADS = (0.025, 0.1)
#: the history whose curves and residual wall stresses are drawn
CURVE_PRELOAD = 0.05
PARTIAL_RELEASE = 0.5  # when the case releases everything (nothing would be locked in)


def _max(values) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return max(finite) if finite else math.nan


def _held_text(flag) -> str:
    return "failed" if flag is None else ("held" if flag else "not held")


def _free_text(flag, sigma_load: float, slides: bool = False) -> str:
    """What a free-bottom run says: slides at zero force, not held (falls out), or held."""
    if flag is None:
        return "failed"
    if slides:
        return "slides at zero force"
    return "held" if flag else "not held"


def _slides(rows: dict) -> list[bool]:
    """Which free-bottom runs slide at zero force (False for data without the column)."""
    return list(rows.get("slides_free", [False] * len(rows["held_free"])))


def _numbers(case: Case, sweep: dict, shown: dict, preloads) -> dict:
    """The numbers the text and tables quote, all from this run's data."""
    table, support_model = sweep["sigma_load_vs_preload"], sweep["support_model"]
    models = list(table)
    janssen = next(iter(support_model.values()))["janssen"]
    partial = shown["sigma_load_vs_preload"]
    n = {"models": models, "table": table, "support_model": support_model, "janssen": janssen,
         "gap": sweep["measured_gap"], "residual_janssen": shown["residual_janssen"],
         "locked_max": {m: _max([abs(v) for v in table[m]["locked_in_wall_normal_force"]])
                        for m in models},
         "after_max": {m: _max(table[m]["support"]) for m in models},
         "plastic": {m: _max(table[m]["plastic_strain"]) for m in models},
         "free_words": {m: sorted({_free_text(h, f, s) for h, f, s in zip(
             table[m]["held_free"], table[m]["free"], _slides(table[m]), strict=True)})
             for m in models},
         "partial_locked": {m: partial[m]["locked_in_wall_normal_force"][0] for m in models},
         "partial_support": {m: partial[m]["support"][0] for m in models},
         "partial_held": {m: partial[m]["held_free"][0] for m in models}}
    n["gain"] = {m: n["after_max"][m] / support_model[m]["sigma_load"] for m in models}
    area = math.pi * case.column.radius**2
    n["nothing_locked"] = all(n["locked_max"][m] <= 1e-9 * area * max(preloads)
                              for m in models)
    n["best"] = max(n["after_max"][m] / janssen for m in models)
    return n


def _text(case: Case, n: dict, preloads, mesh, release_words: str, shown_release: float
          ) -> str:
    models, janssen, (low, high) = n["models"], n["janssen"], n["gap"]
    both = {"cap", "elastic"} <= set(models)
    text = [
        "Instead of the support stress of section 3.6.3, which nobody can measure, the column "
        f"is given a history: a top preload of {', '.join(f'{p:g}' for p in preloads)} MPa, "
        f"{release_words}, then either the support model of the thesis (constant "
        f"{case.loading.support:g} MPa at the far end during the push) or a free bottom (the "
        "support taken away: the column must hang on its locked-in wall stresses). Elastic and "
        f"cap columns, L = {case.column.length:g} mm, exact Coulomb wall, on a coarse "
        f"{mesh[0]} x {mesh[1]} mesh to keep the report fast (`granucol mobilize "
        "--method fem` with the history keys runs the case's mesh).",
        "What the support-stress model predicts: sigma_load linear in the support stress and "
        "independent of the history, because at the onset of sliding the wall friction is "
        "fully mobilized against the push whatever it was before (Janssen eq 6.7: "
        f"{fmt(janssen)} MPa); the thesis measured {low:g} to {high:g} times its models.",
        f"After {release_words} the largest locked-in wall normal force is "
        + ", ".join(f"{m} {n['locked_max'][m]:.1e} N" for m in models)
        + (": nothing stays locked in for these models (the elastic column unloads along its "
           "loading ratio; the cap's elastic unloading ratio nu / (1 - nu) exceeds its loading "
           "ratio, so its stress path meets the cone, ratio 0.2486, and unloads to zero)"
           if n["nothing_locked"] else "")
        + (f"; the cap's plastic volumetric strain stays (up to "
           f"{fmt(n['plastic']['cap'], 3)})" if "cap" in models else "") + ".",
        "With a free bottom: "
        + "; ".join(f"{m} {' / '.join(n['free_words'][m])}" for m in models)
        + " at every preload (sigma_load = 0).",
        "With the support model the largest sigma_load after a history is "
        + ", ".join(f"{m} {n['gain'][m]:.2f} x its support-model value "
                    f"({n['after_max'][m] / janssen:.2f} x Janssen)" for m in models)
        + (" (the preloaded cap column reloads elastically and needs about the elastic "
           "column's force)" if both
           and abs(n["after_max"]["cap"] / n["after_max"]["elastic"] - 1) < 0.05 else "")
        + ".",
        f"With {100 * shown_release:g} % of the {CURVE_PRELOAD:g} MPa preload released, the "
        "wall normal force left is "
        + ", ".join(f"{m} {n['partial_locked'][m]:.1f} N" for m in models)
        + " (Janssen with K_u = K: "
        f"{n['residual_janssen']['locked_in_wall_normal_force']:.1f} N); a free bottom: "
        + ", ".join(f"{m} {_held_text(n['partial_held'][m])}" for m in models) + ".",
        ("The history does not close the measured gap with these models "
         f"(at most {n['best']:.2f} x Janssen)." if n["best"] < low else
         f"The history reaches {n['best']:.2f} x Janssen."),
    ]
    return " ".join(text)


def _sweep_table(n: dict, preloads) -> tuple[list[str], list[list[str]]]:
    models, table = n["models"], n["table"]
    header = ["preload [MPa]"]
    for m in models:
        header += [f"{m}: support", f"{m}: free bottom", f"{m}: locked-in N [N]"]
    header += ["cap: plastic strain"] if "cap" in models else []
    body = []
    for i, p in enumerate(preloads):
        row = [f"{p:g}"]
        for m in models:
            t = table[m]
            word = _free_text(t["held_free"][i], t["free"][i], _slides(t)[i])
            free = fmt(t["free"][i]) + f" ({word})"
            row += [fmt(t["support"][i]), free, f"{t['locked_in_wall_normal_force'][i]:.2g}"]
        if "cap" in models:
            row.append(fmt(table["cap"]["plastic_strain"][i], 3))
        body.append(row)
    return header, body


def _comparison(n: dict, shown_release: float) -> tuple[list[list[str]], dict[str, float]]:
    """The rows against the support-stress model, and the bars of the comparison figure."""
    janssen, (low, high) = n["janssen"], n["gap"]
    values: dict[str, float] = {}
    rows = [["Janssen (eq 6.7), support model", fmt(janssen), "1", "-"]]
    for m in n["models"]:
        ref, after, part = (n["support_model"][m]["sigma_load"], n["after_max"][m],
                            n["partial_support"][m])
        values[f"{m}, support model"] = ref
        values[f"{m}, after preload (max)"] = after
        values[f"{m}, {100 * shown_release:g} % released"] = part
        rows += [
            [f"FE {m}, support model (no history)", fmt(ref), f"{ref / janssen:.3f}", "1"],
            [f"FE {m}, largest after a preload", fmt(after), f"{after / janssen:.3f}",
             f"{n['gain'][m]:.3f}"],
            [f"FE {m}, preload {CURVE_PRELOAD:g} MPa, {100 * shown_release:g} % released",
             fmt(part), f"{part / janssen:.3f}", f"{part / ref:.3f}"]]
    rows.append(["thesis, measured (section 6.3.3)", "-", f"{low:g}-{high:g}", "-"])
    return rows, values


def history_section(case: Case, quick: bool = False) -> Section:
    from granucol.plots import history as hplots
    from granucol.report.sections.history_data import section_data

    mesh = QUICK_MESH if quick else REPORT_MESH
    preloads = QUICK_PRELOADS if quick else PRELOADS
    release = case.history.release
    sweep = section_data(case, preloads=preloads, release=release, mesh=mesh,
                         curve_preload=CURVE_PRELOAD)
    if release >= 1.0:  # a full release locks nothing in: draw a partial one as well
        shown_release = PARTIAL_RELEASE
        shown = section_data(case, preloads=(CURVE_PRELOAD,), release=shown_release, mesh=mesh,
                             curve_preload=CURVE_PRELOAD)
    else:
        shown_release, shown = release, sweep
    n = _numbers(case, sweep, shown, preloads)
    low, high = n["gap"]
    release_words = ("a full release" if release >= 1.0
                     else f"a release of {100 * release:g} % of the preload")
    sec = Section(
        "Mobilization after a load history (FE stages: fill, preload, release, bottom, push)",
        _text(case, n, preloads, mesh, release_words, shown_release))
    sec.tables.append((f"sigma_load [MPa] after preload and {release_words} (mesh "
                       f"{mesh[0]} x {mesh[1]})", *_sweep_table(n, preloads)))
    comparison, values = _comparison(n, shown_release)
    sec.tables.append(("Against the support-stress model of the thesis",
                       ["analysis", "sigma_load [MPa]", "/ Janssen", "/ support model"],
                       comparison))
    sec.figures += [
        ("sigma_load against the preload (support model after the history, free bottom, "
         "support model without a history)",
         hplots.sigma_load_vs_preload(n["table"], n["support_model"])),
        (f"Residual wall stresses after preload {CURVE_PRELOAD:g} MPa and "
         f"{100 * shown_release:g} % release: FE and Janssen",
         hplots.residual_wall_stresses(shown["residual_wall"], n["residual_janssen"],
                                       CURVE_PRELOAD, shown_release)),
        (f"Load-displacement of the whole history (preload {CURVE_PRELOAD:g} MPa, "
         f"{100 * shown_release:g} % released, support model push)",
         hplots.history_load_displacement(shown["curves"])),
        (f"sigma_load / Janssen: support model, after a history, and the measured "
         f"{low:g}-{high:g} x", hplots.support_model_comparison(values, n["janssen"],
                                                               (low, high)))]
    from granucol.report.sections.history_held import held_data, held_part
    from granucol.studies.history_map import stored_map

    text, tables, figures = held_part(held_data(case, mesh), stored_map())
    sec.text += text
    sec.tables += tables
    sec.figures += figures
    failures = sweep["failures"] + (shown["failures"] if shown is not sweep else [])
    if failures:
        sec.text += " Runs that did not converge (left out): " + "; ".join(
            f"{f['model']} preload {f['preload']:g} {f['bottom']}" for f in failures) + "."
    # the ratio hardly depends on the mesh (1.49 on 6 x 12 and 8 x 16): the quick report
    # carries it too, with its mesh named
    gain = n["gain"].get("cap", math.nan)
    if case.column.length == 150.0 and math.isfinite(gain):
        sec.rows.append(Row("6.3.3", "measured / predicted sigma_load; ours: largest after a "
                            f"load history / support model (cap, FE, mesh {mesh[0]} x "
                            f"{mesh[1]})", f"{low:g} to {high:g}", f"{gain:.2f}"))
    return sec
