"""Compare two builds, file by file: python tests/compare_builds.py OUT_BEFORE OUT_AFTER.

For a change that should keep every result: each file of results/ and
paper_figs/ is compared byte for byte; where two CSVs differ, column by
column (the largest difference of a numeric column, the count of differing
cells of a text one), so that an intended difference can be named in a
note. A recording is compared by `rerun rrd compare` (its chunk ids are
random). Prints one line per file that differs, or is in one build only;
exits 1 if any does.
"""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np

RERUN = Path(sys.executable).parent / "rerun"


def _csv_difference(a, b):
    """What differs between two CSV files, in words."""
    ra, rb = (list(csv.DictReader(p.open(newline=""))) for p in (a, b))
    if [list(r) for r in ra[:1]] != [list(r) for r in rb[:1]]:
        return f"columns differ: {list(ra[0]) if ra else []} / {list(rb[0]) if rb else []}"
    if len(ra) != len(rb):
        return f"{len(ra)} rows / {len(rb)} rows"
    parts = []
    for name in ra[0] if ra else []:
        x, y = [r[name] for r in ra], [r[name] for r in rb]
        if x == y:
            continue
        try:
            fx, fy = np.array(x, dtype=float), np.array(y, dtype=float)
            with np.errstate(invalid="ignore"):
                d = np.abs(fx - fy)
            parts.append(f"{name}: largest difference {np.nanmax(d):.3g}")
        except ValueError:
            parts.append(f"{name}: {sum(u != v for u, v in zip(x, y))} cells differ")
    return "; ".join(parts)


def compare(before, after):
    """Lines describing every difference between the builds in folders ``before`` and ``after``."""
    lines = []
    for folder in ("results", "paper_figs"):
        names = sorted(
            {p.relative_to(b / folder) for b in (before, after) for p in (b / folder).rglob("*") if p.is_file()}
        )
        for name in names:
            a, b = before / folder / name, after / folder / name
            if not a.exists() or not b.exists():
                lines.append(f"{folder}/{name}: only in {'after' if b.exists() else 'before'}")
            elif a.suffix == ".rrd":
                proc = subprocess.run(
                    [str(RERUN), "rrd", "compare", "--unordered", str(a), str(b)], capture_output=True, text=True
                )
                if proc.returncode != 0:
                    lines.append(f"{folder}/{name}: recordings differ")
            elif a.read_bytes() != b.read_bytes():
                lines.append(f"{folder}/{name}: " + (_csv_difference(a, b) if a.suffix == ".csv" else "differs"))
    return lines


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.split("\n\n")[0])
    found = compare(Path(sys.argv[1]), Path(sys.argv[2]))
    print("\n".join(found) if found else "the same, file for file")
    sys.exit(1 if found else 0)
