"""Tables I (tab:phypara) and II (tab:zcf) as CSV, Markdown and LaTeX.

Table I is the params file in its own units (the units of the paper's
Table I); Table II is results/table2.csv, paper beside reproduced, in the
paper's layout (booktabs, one column per amplitude).
"""

import tomllib

import numpy as np

from pipeline.figures import style

TABLE1 = [
    # (table, key, item, unit)
    ("actuator", "J_act_kgm2", "Actuator Inertia $J_{act}$", "kgm^2"),
    ("actuator", "D_act_Nm_s_per_rad", "Damping Coefficient $D_{act}$", "Nm/(rad/s)"),
    ("nsee", "n_springs", "Number of Tension Springs $n$", "-"),
    ("nsee", "k_s_N_per_mm", "Stiffness of Tension Springs $k_s$", "N/mm"),
    ("nsee", "R_mm", "Length $R$", "mm"),
    ("nsee", "r_mm", "Length $r$", "mm"),
]


def _plain(tex):
    return tex.replace("$", "").replace("{", "").replace("}", "").replace("^", "")


def phypara(params):
    raw = tomllib.loads(open(params.source, encoding="utf-8").read())
    rows = [(item, unit, raw[table][key]) for table, key, item, unit in TABLE1]
    csv = "item,unit,value\n" + "".join(f"{_plain(i)},{_plain(u)},{v!r}\n" for i, u, v in rows)
    md = "| Items | Units | Values |\n|---|---|---|\n" + "".join(f"| {i} | {u} | {v!r} |\n" for i, u, v in rows)
    tex = "\n".join([r"\begin{tabular}{c|c|c}", r"\hline", r"Items & Units & Values \\", r"\hline"] + [f"{i} & {'-' if u == '-' else '$' + u + '$'} & {v!r} \\\\\n\\hline" for i, u, v in rows] + [r"\end{tabular}"])
    return csv, md, tex + "\n"


def zcf(results):
    t = style.read_columns(results / "table2.csv")
    amps = np.unique(t["amplitude_Nm"])
    rows = []
    for model, label in (("physical", "Physical Model"), ("describing_function", "Describing Function")):
        sel = t["model"] == model
        order = np.argsort(t["amplitude_Nm"][sel])
        rows.append((f"{label} (paper)", t["paper_Hz"][sel][order]))
        rows.append((f"{label} (reproduced)", t["reproduced_Hz"][sel][order]))
    first = {m: np.flatnonzero(t["model"] == m)[0] for m in ("physical", "describing_function")}
    definitions = {m: f"{t['gain_definition'][i]}, {t['grid_step_Hz'][i]:g} Hz grid, {t['crossing_rule'][i]}" + (f", DF {t['stiffness'][i]} at A from the {t['inversion'][i]} law" if m == "describing_function" else "") for m, i in first.items()}

    def cell(x, digits):
        return "n/a" if not np.isfinite(x) else f"{x:.{digits}f}"

    head = [f"+-{a:g}" for a in amps]
    csv = "row," + ",".join(head) + "\n" + "".join(f"{name}," + ",".join(cell(x, 2) for x in vals) + "\n" for name, vals in rows)
    md = "| | " + " | ".join(head) + " |\n|---|" + "---|" * len(amps) + "\n"
    md += "".join(f"| {name} | " + " | ".join(cell(x, 1) for x in vals) + " |\n" for name, vals in rows)
    md += "".join(f"\n{m}: {d}\n" for m, d in definitions.items())
    tex = [
        r"\begin{tabular}{l" + "c" * len(amps) + "}",
        r"\toprule",
        r"& \multicolumn{" + str(len(amps)) + r"}{c}{Input Torque Amplitude [Nm]} \\",
        r"\cmidrule(lr){2-" + str(len(amps) + 1) + "}",
        "& " + " & ".join(f"$\\pm${a:g}" for a in amps) + r" \\",
        r"\midrule",
    ]
    for i, (name, vals) in enumerate(rows):
        tex.append(f"{name} & " + " & ".join(cell(x, 1) for x in vals) + r" \\")
        if i % 2 == 1 and i < len(rows) - 1:
            tex.append(r"\midrule")
    tex += [r"\bottomrule", r"\end{tabular}"]
    return csv, md, "\n".join(tex) + "\n"


def build(params, results):
    out = {}
    for stem, (csv, md, tex) in (("phypara", phypara(params)), ("zcf", zcf(results))):
        out[f"{stem}.csv"], out[f"{stem}.md"], out[f"{stem}.tex"] = csv, md, tex
    return out


if __name__ == "__main__":
    style.main_text(build)
