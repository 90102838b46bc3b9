"""Fig. fa_dfs: frequency response of the DF model (eq. df at A from eq. nr).

Reads results/fa_dfs.csv and results/table2.csv; writes fa_dfs (headline
gain definition) and fa_dfs_<other definition>.
"""

from pipeline.figures import style
from pipeline.figures.frequency_response import draw_model

LABEL = "fig:fa_dfs"
READS = ("fa_dfs.csv", "table2.csv")
BY_GAIN_DEFINITION = True
ABOUT = "the DF model's gain against frequency, as `fa_phs`"


def draw(params, results):
    return draw_model(params, results, "describing_function")


if __name__ == "__main__":
    style.main(draw)
