"""Table I (tab:phypara): the actuator's parameters as CSV, Markdown and LaTeX.

The params file in its own units (the units of the paper's Table I), in
the paper's layout.
"""

import tomllib

from pipeline.figures import style

LABEL = "tab:phypara"
READS = ()
TABLE = True
FIGURE = False
ABOUT = "the paper's layout: the params file in its own units"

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
    tex = "\n".join(
        [r"\begin{tabular}{c|c|c}", r"\hline", r"Items & Units & Values \\", r"\hline"]
        + [f"{i} & {'-' if u == '-' else '$' + u + '$'} & {v!r} \\\\\n\\hline" for i, u, v in rows]
        + [r"\end{tabular}"]
    )
    return csv, md, tex + "\n"


def draw(params, results):
    csv, md, tex = phypara(params)
    return {"phypara.csv": csv, "phypara.md": md, "phypara.tex": tex}


if __name__ == "__main__":
    style.main(draw)
