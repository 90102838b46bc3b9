"""Fig. fa_phs: frequency response of the physical model.

Reads results/fa_phs.csv and results/table2.csv; writes fa_phs (headline
gain definition) and fa_phs_<other definition>.
"""

from pipeline.figures import style
from pipeline.figures.frequency_response import draw_model

LABEL = "fig:fa_phs"
READS = ("fa_phs.csv", "table2.csv")
BY_GAIN_DEFINITION = True
ABOUT = "the physical model's gain against frequency per amplitude, per gain definition likewise, on one log frequency axis and one gain range for both models; each 0 dB crossing by Table II's rule marked; cases not at a settled period-1 state marked, below the axis at its edge"


def draw(params, results):
    return draw_model(params, results, "physical")


if __name__ == "__main__":
    style.main(draw)
