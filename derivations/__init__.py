"""Symbolic re-derivation of the paper's mathematics (SymPy).

One module per equation group, in paper order: geometry (ls, Fs, tns, kns),
linear_sea (ksea, seadyn, seatf, wsat, kdes), maclaurin (mac), fourier
(fe, fe2, a1, a1_3, b1), residues (b11, b12, f1, f2), describing (df, nr,
lpv). Each module's ``findings()`` returns one Finding per equation, whose
verdict is decided by the identities SymPy proves there; report.py writes
them to results/derivations.md and results/derivations.tex.
"""
