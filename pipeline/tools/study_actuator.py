"""One actuator of a study: its headline figures, by the stages' own code.

Each actuator's params file is checked by the same loader as a build
(pipeline.model.params.parse, the budget included): a rejected file is a
row with the loader's message, not a stop. An accepted one runs the stages
its figures come from, their ``build`` functions as ``make`` runs them
(STAGES, into a private folder), and its row is read off their results
with the functions the stages that report them call:

- per amplitude and balance (BRANCH_METHODS), the guaranteed and best-case
  0 dB bandwidth and the main resonance's folds (results/bandwidth.csv and
  folds.csv, pipeline.stages.steady_state), and for the harmonic balance
  whether any orbit family lowers the guaranteed bandwidth
  (``every_family``);
- per balance, the cusp: the least torque amplitude of a fold curve's cusp,
  where hysteresis begins (results/fold_curves.csv);
- per amplitude, at the harmonic balance's guaranteed bandwidth, what the
  drive must deliver open loop and whether the [motor] table's drive has it
  (results/datasheet.csv, pipeline.stages.datasheet);
- the torque peak and its margin over the largest amplitude, the DF
  stiffness at the smallest amplitude (the compliance the inverse design
  ranks by, pipeline.tools.inverse_design.compliance) and the static
  deflection at the largest (what its deflection limit bounds).

``evaluate`` runs each actuator in a child process of its own (Sandbox), so
that a time limit stops it wherever it is (a row of status ``time_limit``)
and a crash is a row too (``failed``).
"""

import math
import os
import pickle
import select
import shutil
import signal
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque
from pipeline.model.params import ParamsError, parse
from pipeline.model.result_names import BRANCH_METHODS
from pipeline.solvers.bandwidth import select_rows
from pipeline.stages import (
    asymmetric_orbits,
    datasheet,
    fold_curves,
    from_rest_sweeps,
    steady_state,
    steady_state_branches,
    subharmonic_families,
)
from pipeline.tools.inverse_design import compliance

# The stages an actuator's row is read from, in the order they read each other.
STAGES = (steady_state_branches, from_rest_sweeps, asymmetric_orbits, subharmonic_families, fold_curves)
STATUSES = {
    "ok": "every figure computed (each with its own status)",
    "rejected": "the params file was refused by the loader or the budget (`error` says why)",
    "time_limit": "the actuator ran past the study's time_limit_s and was stopped",
    "failed": "the computation raised or its process died (`error` says how)",
}
PER_AMPLITUDE = (
    "guaranteed_Hz",
    "guaranteed_status",
    "best_case_Hz",
    "best_case_status",
    "jump_up_Hz",
    "jump_up_status",
    "jump_down_Hz",
    "jump_down_status",
)
FAMILY = ("every_family_Hz", "every_family_status")
NEEDS = ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W", "drive", "needs_status")
PER_ACTUATOR = ("torque_peak_Nm", "torque_peak_margin", "df_stiffness_Nm_per_rad", "static_deflection_rad")
CUSP = ("cusp_Nm", "cusp_status")
GRACE_S = 5  # the child's own alarm, past the parent's limit: it ends even if its parent is gone


def suffix(a):
    """The column suffix of torque amplitude ``a`` [N m]."""
    return f"{float(a):g}Nm"


def columns(amplitudes):
    """The headline columns of a row, for a study at ``amplitudes`` [N m]."""
    cols = list(PER_ACTUATOR)
    for m in BRANCH_METHODS:
        cols += [f"{c}_{m}" for c in CUSP]
    for a in amplitudes:
        for m in BRANCH_METHODS:
            cols += [f"{c}_{m}_{suffix(a)}" for c in PER_AMPLITUDE]
        cols += [f"{c}_{suffix(a)}" for c in FAMILY + NEEDS]
    return cols


def _run_stages(params, folder):
    for module in STAGES:
        build = module.build
        takes_results = build.__code__.co_argcount == 2
        for name, text in (build(params, folder) if takes_results else build(params)).items():
            (folder / name).write_text(text, encoding="utf-8")


def headline(params, folder):
    """The row's headline figures ({column: value}) of an accepted actuator, its stages run in ``folder``."""
    folder = Path(folder)
    _run_stages(params, folder)
    exp = params.experiment
    amps, f_min, f_max = exp.torque_amplitudes_Nm, exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz
    names = ("nfr_branches.csv", "nfr_pieces.csv", "fold_curves.csv")
    branches, pieces, curves = stage.read_inputs(folder, *names)
    families = stage.read_inputs(
        folder, "asymmetric.csv", "subharmonics.csv", "asymmetric_ranges.csv", "subharmonic_ranges.csv"
    )
    row = {
        "torque_peak_Nm": params.nsee.max_static_torque,
        "torque_peak_margin": params.nsee.max_static_torque / max(amps),
        "df_stiffness_Nm_per_rad": compliance(params.nsee, min(amps)),
        # what the inverse design's deflection limit bounds: the exact law's deflection at the largest amplitude
        "static_deflection_rad": float(amplitude_from_torque(params.nsee.law("exact"), np.array([max(amps)]))[0])
        if max(amps) < params.nsee.max_static_torque
        else math.nan,
    }
    for m in BRANCH_METHODS:
        c = select_rows(curves, method=m)
        cusp = c["amplitude_Nm"][c["kind"] == "cusp"]
        row[f"cusp_Nm_{m}"] = float(cusp.min()) if cusp.size else math.nan
        row[f"cusp_status_{m}"] = "found" if cusp.size else ("no_fold" if "no_fold" in c["status"] else "no_cusp")
    rows = [dict(a=a, bw=steady_state.balance_bandwidths(branches, pieces, a, f_min, f_max)) for a in amps]
    bw = steady_state.bandwidth_columns(rows, *families)
    for a, r in zip(amps, rows):
        s = suffix(a)
        for m in BRANCH_METHODS:
            (g, g_s), (b, b_s) = r["bw"][m]
            (down, down_s), (up, up_s) = steady_state.amplitude_folds(branches, pieces, a, m, f_min, f_max)
            values = (g, g_s, b, b_s, up, up_s, down, down_s)
            row |= {f"{c}_{m}_{s}": v for c, v in zip(PER_AMPLITUDE, values)}
        at = (bw["amplitude_Nm"] == a) & (bw["method"] == "multiharmonic")
        row[f"every_family_Hz_{s}"] = float(bw["every_family_Hz"][at][0])
        row[f"every_family_status_{s}"] = str(bw["every_family_status"][at][0])
        (g, g_s), (b, _) = r["bw"]["multiharmonic"]
        needs = datasheet.bandwidth_row(params, a, g, b, g_s)
        for c in NEEDS[:-2]:
            row[f"{c}_{s}"] = needs[c]
        row[f"drive_{s}"], row[f"needs_status_{s}"] = needs["drive"], needs["status"]
    return row


def _send(fd, obj):
    data = pickle.dumps(obj)
    view = memoryview(len(data).to_bytes(8, "little") + data)
    while view:
        view = view[os.write(fd, view) :]


def _receive(fd, deadline=None):
    """The next object on ``fd``; None at its end, or where ``deadline`` (time.monotonic) passes first."""
    data, need = b"", None
    while need is None or len(data) < need + 8:
        if deadline is not None:
            ready, _, _ = select.select([fd], [], [], max(deadline - time.monotonic(), 0.0))
            if not ready:
                return None
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return None
        data += chunk
        if need is None and len(data) >= 8:
            need = int.from_bytes(data[:8], "little")
    return pickle.loads(data[8:])


def _serve(requests, replies):
    """The sandbox's loop: each request (params, folder, limit) answered with ("ok", headline) or ("failed", why)."""
    while (request := _receive(requests)) is not None:
        params, folder, limit_s = request
        signal.alarm(math.ceil(limit_s) + GRACE_S)  # ends it even if its parent is gone
        try:
            reply = ("ok", headline(params, folder))
        except BaseException as err:  # whatever stops it, the study records it as a row
            reply = ("failed", f"{type(err).__name__}: {err}".splitlines()[0])
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        signal.alarm(0)
        _send(replies, reply)


class Sandbox:
    """A child process that computes headlines, forked once and kept: its compiled kernels load once.

    ``ask`` holds each actuator to its time limit: past it the child is
    killed (a ``time_limit`` row) and the next actuator forks a new one. A
    child that dies (a crash) gives a ``failed`` row. Forked with os.fork,
    not multiprocessing: a Dask worker process is a daemon, which
    multiprocessing forbids to have children. The worker that forks it has
    run no numba kernel, so GNU OpenMP's state is not forked.
    """

    def __init__(self):
        self.pid = None

    def _start(self):
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        pid = os.fork()
        if pid == 0:
            # whatever ends the loop (its parent gone mid-reply, a signal) ends the child here: nothing may
            # unwind into the worker's own code, which the fork copied with its sockets
            try:
                os.close(req_w)
                os.close(rep_r)
                _serve(req_r, rep_w)
            finally:
                os._exit(0)
        os.close(req_r)
        os.close(rep_w)
        self.pid, self.requests, self.replies = pid, req_w, rep_r

    def stop(self):
        if self.pid is None:
            return
        for fd in (self.requests, self.replies):
            os.close(fd)
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        return status

    def ask(self, params, limit_s):
        """("ok", headline) or (status, error) of one actuator, held to ``limit_s`` seconds."""
        if self.pid is None:
            self._start()
        folder = tempfile.mkdtemp(prefix="nsea-study-")
        deadline = time.monotonic() + limit_s
        try:
            _send(self.requests, (params, folder, limit_s))
            reply = _receive(self.replies, deadline)
        except BrokenPipeError:
            reply = None
        if reply is None:
            timed_out = time.monotonic() >= deadline
            status = self.stop()
            shutil.rmtree(folder, ignore_errors=True)
            if timed_out:
                return "time_limit", f"stopped after {limit_s:g} s (study.time_limit_s)"
            code = os.waitstatus_to_exitcode(status)
            return (
                "failed",
                f"its process ended with {f'signal {-code}' if code < 0 else f'exit status {code}'} before it reported",
            )
        return reply


# One sandbox per thread: a lab's worker may run several actuators at once, and each needs its own pipes.
_LOCAL = threading.local()


_ALL = []


def sandbox():
    """This thread's Sandbox, started on first use."""
    if not hasattr(_LOCAL, "sandbox"):
        _LOCAL.sandbox = Sandbox()
        _ALL.append(_LOCAL.sandbox)
    return _LOCAL.sandbox


def sandbox_pids():
    """The process ids of this process's running sandboxes, every thread's."""
    return [s.pid for s in _ALL if s.pid is not None]


def evaluate(index, text, limit_s):
    """The study row of actuator ``index`` (params file ``text``): {column: value}, with its status and cost."""
    started = time.perf_counter()
    row = {"actuator": index}
    try:
        params = parse(text, source=f"actuator {index}")
    except ParamsError as err:
        return row | {"status": "rejected", "error": str(err), "seconds": time.perf_counter() - started}
    status, result = sandbox().ask(params, limit_s)
    if status == "ok":
        row |= {"status": "ok", "error": ""} | result
    else:
        row |= {"status": status, "error": result}
    return row | {"seconds": time.perf_counter() - started}
