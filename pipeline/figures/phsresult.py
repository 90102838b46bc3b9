"""Fig. phsresult (a)-(d): torques of the physical model for the trace cases.

Reads results/phsresult.csv, results/dfsresult.csv and results/table2.csv.
"""

from pipeline.figures import style
from pipeline.figures.time_traces import draw_model


def draw(params, results):
    return draw_model(params, results, "physical")


if __name__ == "__main__":
    style.main(draw)
