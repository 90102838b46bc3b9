"""The names the layers agree on: what one stage writes and others read.

Keys of result columns and statuses that a stage writes and other stages,
figures and reports read back, kept here so that no reader imports the
writer (stages import the core, never each other). Plain data: importing it
costs nothing and pulls in no model or solver code.
"""

# Where a stage that declares SHARED = True writes: its outputs do not depend
# on the params file, so one copy serves every OUT (repository-relative).
SHARED_FOLDER = "build/shared"

# The paper's two models, as the results and the recording name them.
MODELS = ("physical", "describing_function")

# The DF model's stiffness, two choices: which N (eq. df of the Maclaurin
# law, the numerical DF of the exact law, or the static secant tau(A)/A),
# and which law eq. (nr) inverts for A. The paper's is the first pair.
DF_STIFFNESS = ("df_maclaurin", "df_exact", "secant")
INVERSIONS = ("maclaurin", "exact")
PAPER_DF = ("df_maclaurin", "maclaurin")

# The two gain definitions of a from-rest run, and their columns in
# results/fa_phs.csv and fa_dfs.csv: eq. (gain) over the window [T, 2T] (the
# paper's), and over the settled steady state.
GAIN_COLUMNS = {"eq_gain_window": "gain_eq_dB", "steady_state": "gain_steady_dB"}
GAIN_DEFINITIONS = tuple(GAIN_COLUMNS)

# Steady-state branches (results/nfr_branches.csv, column method): the DF
# balance of eq. (mac)'s law with eq. (df), that of the exact law with its
# numerical DF, and the harmonic balance of the exact model (the reference).
BRANCH_METHODS = ("df_maclaurin", "df_exact", "multiharmonic")

# Whether a branch point meets its tolerances (results/nfr_branches.csv, column status).
POINT_STATUSES = {
    "ok": "residual below its tolerance and, for the harmonic balance, omitted harmonics below its tolerance",
    "truncated": "the omitted harmonics exceed the harmonic balance's tolerance at its largest harmonic count",
    "residual": "the balance residual exceeds its tolerance",
}

# Stepped sweeps: their directions, and the columns of results/stepped_sweep_traces.npy after the lane index.
SWEEP_DIRECTIONS = ("up", "down")
SWEEP_TRACE_COLUMNS = ("t_s", "freq_Hz", "tau_act_Nm", "tau_hb_Nm", "theta_rad", "omega_rad_per_s")
