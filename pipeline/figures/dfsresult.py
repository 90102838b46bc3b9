"""Fig. dfsresult (a)-(d): the DF model over the physical one for the trace cases.

Reads results/phsresult.csv, results/dfsresult.csv and results/table2.csv.
"""

from pipeline.figures import style
from pipeline.figures.time_traces import draw_model

LABEL = "fig:dfsresult"
READS = ("phsresult.csv", "dfsresult.csv", "table2.csv")
BY_GAIN_DEFINITION = True
ABOUT = "the DF model's trace cases over the physical model's, panels and gain definitions as in `phsresult`"


def draw(params, results):
    return draw_model(params, results, "describing_function")


if __name__ == "__main__":
    style.main(draw)
