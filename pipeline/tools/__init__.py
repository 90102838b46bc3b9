"""Command-line tools beside the build: ``python -m pipeline.tools.<name> --help``.

bench (``make bench``: measured speed against per-case loops), view
(``make view``: the rerun viewer on a recording), inverse_design (an NSEE
from torque and bandwidth requirements) and check_params (a params file
checked, with advice on its range). A tool may import any layer.
"""
