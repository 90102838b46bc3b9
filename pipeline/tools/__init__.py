"""Command-line tools beside the build: ``python -m pipeline.tools.<name> --help``.

bench (``make bench``: measured speed against per-case loops), view
(``make view``: the rerun viewer on a recording), inverse_design (an NSEE
from torque and bandwidth requirements), check_params (a params file
checked, with advice on its range) and study (``make study``: many
actuators on Dask; its study file, one actuator's row, the report and the
progress bar in study_file, study_actuator, study_report and progress). A
tool may import any layer.
"""
