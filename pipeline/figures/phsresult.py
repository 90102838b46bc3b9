"""Fig. phsresult (a)-(d): torques of the physical model for the trace cases.

Reads results/phsresult.csv, results/dfsresult.csv and results/table2.csv.
"""

from pipeline.figures import style
from pipeline.figures.time_traces import draw_model

LABEL = "fig:phsresult"
READS = ("phsresult.csv", "dfsresult.csv", "table2.csv")
BY_GAIN_DEFINITION = True
ABOUT = "the physical model's trace cases, panels (a)-(d): the first four periods from rest beside the steady state's period; `_eq_gain_window` / `_steady_state` shade what each gain definition reads; the bare stem is the paper's stated definition, both models"


def draw(params, results):
    return draw_model(params, results, "physical")


if __name__ == "__main__":
    style.main(draw)
