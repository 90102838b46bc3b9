"""Stage: SymPy's verification of the paper's equations, once for every params file.

Runs every derivation module's findings() in paper order (the SymPy work:
each labelled equation re-derived, its printed form compared, the
identities proven) and records them in ``findings.json``, with the closed
forms the report's quadrature cross-checks evaluate. Nothing here
depends on the params file, so the stage declares SHARED: one copy, in
SHARED_FOLDER, serves every OUT, and a new params file does not rerun it;
derivations.report adds the params actuator's numbers.
"""

from derivations import crosscheck, describing, fourier, geometry, linear_sea, maclaurin, residues
from derivations.finding import dumps
from derivations.symbols import paper_symbols
from pipeline.build import stage

WRITES = {
    "findings.json": "every labelled equation's Finding (printed and derived forms, verdict, detail, the identities proven), in paper order: the params-free part of derivations.md",
    "closed_forms.json": "the closed forms of Sec. III's integrals that derivations.md's quadrature cross-checks evaluate (int b11, int b12, b1 / (n k_s beta)), as SymPy srepr",
}
READS = ()
SHARED = True

# The paper's labelled equations, in the order they appear in its source.
PAPER_ORDER = [
    "ksea", "seadyn", "seatf", "wsat", "kdes",
    "ls", "Fs", "tns", "kns",
    "mac", "fe", "fe2", "a1", "b1", "a1_3", "b11", "b12", "f1", "f2", "df",
    "nr", "lpv",
]  # fmt: skip
MODULES = (linear_sea, geometry, maclaurin, fourier, residues, describing)


def all_findings(S):
    """Every Finding, in paper order."""
    found = {f.label: f for module in MODULES for f in module.findings(S)}
    missing = set(PAPER_ORDER) ^ set(found)
    if missing:
        raise RuntimeError(f"findings and PAPER_ORDER disagree on {sorted(missing)}")
    return [found[label] for label in PAPER_ORDER]


def build():
    S = paper_symbols()
    return {
        "findings.json": dumps(all_findings(S)),
        "closed_forms.json": crosscheck.dumps_closed_forms(crosscheck.closed_forms(S)),
    }


if __name__ == "__main__":
    stage.main_shared(build)
