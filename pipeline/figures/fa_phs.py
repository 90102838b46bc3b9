"""Fig. fa_phs: frequency response of the physical model.

Reads results/fa_phs.csv and results/table2.csv; writes fa_phs (headline
gain definition) and fa_phs_<other definition>.
"""

from pipeline.figures import style
from pipeline.figures.frequency_response import draw_model


def draw(params, results):
    return draw_model(params, results, "physical")


if __name__ == "__main__":
    style.main(draw)
