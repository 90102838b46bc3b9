"""The paper's published values, loaded once: data/paper.toml.

Table II's rows, the design claim of Sec. IV-A, the captions and the order
in which the paper numbers its equations, figures and tables, each cited
in the file. They enter the pipeline here only, and appear only as the
comparison column beside what the pipeline computes.
"""

import tomllib
from pathlib import Path

DATA = ("data/paper.toml",)  # read here (pipeline.build.graph: every stage importing this depends on it)
PAPER = tomllib.loads((Path(__file__).resolve().parents[2] / DATA[0]).read_text(encoding="utf-8"))
