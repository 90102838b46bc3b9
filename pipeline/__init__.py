"""Numeric pipeline: params -> model -> simulation -> sweeps -> tables and figures."""

import time

# When the first pipeline module was imported: a stage's reported time
# includes its imports, which is what the user waits for.
STARTED = time.perf_counter()
