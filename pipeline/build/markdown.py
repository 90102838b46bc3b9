"""Markdown pieces that several reports print the same way.

Reports are rendered from structured results (CSV, JSON), never cut out of
another report's Markdown; what two reports print alike is formatted here
once.
"""

import math


def fixed(x, digits=2):
    """A number in fixed point to ``digits`` decimals; "-" for one that is not finite (not found, not applicable)."""
    return "-" if not math.isfinite(x) else f"{x:.{digits}f}"


def table(header, rows):
    """A Markdown table: ``header`` a sequence of cells, ``rows`` sequences of cells (str() of each)."""
    lines = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(map(str, row)) + " |" for row in rows]


def erratum(number, finding):
    """The numbered list entry of one erratum: ``finding`` a dict with label, title, kind, detail, printed, corrected."""
    f = finding
    return [
        f"{number}. **eq. ({f['label']})**, {f['title']}: {f['kind']}. {f['detail']}",
        "",
        "   Printed:",
        f"   $$ {f['printed']} $$",
        "   Corrected:",
        f"   $$ {f['corrected']} $$",
        "",
    ]


def crossings_outside(rows, experiment):
    """Lines saying, in words, which 0 dB crossings the sweep range does not hold, and what to change.

    ``rows`` are (model, torque amplitude [N m], status) with status a key of
    pipeline.solvers.crossings.CROSSING_STATUSES; ``experiment`` the params' sweep range.
    Empty when every crossing was found.
    """
    words = {
        "above_range": f"no 0 dB crossing up to {experiment.sweep_freq_max_Hz:g} Hz, the top of the sweep range: raise experiment.sweep_freq_max_Hz",
        "below_throughout": f"the gain is below 0 dB from the lowest swept frequency, {experiment.sweep_freq_min_Hz:g} Hz, on: the crossing, if any, lies below it (lower experiment.sweep_freq_min_Hz)",
    }
    out = [f"- {model}, +-{float(a):g} N m: {words[status]}." for model, a, status in rows if status != "found"]
    return ["", "Crossings outside the sweep range (`status` in `table2.csv`):", ""] + out if out else []
