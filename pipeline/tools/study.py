"""``python -m pipeline.tools.study STUDY.toml --out DIR``: a study over many actuators, on Dask.

A tolerance study (draws about one design) or a design-space study (a grid
or a Latin hypercube over ranges): the study file's format is
pipeline.tools.study_file's, docs/study.md the user's page. Every actuator
goes through pipeline.tools.study_actuator, the stages' own code, one task
each on a Dask cluster: by default an embedded LocalCluster on this
machine's cores (one single-threaded worker process per core), or with
``--scheduler ADDRESS`` a cluster a lab already runs (dask-jobqueue,
dask-kubernetes, ``dask scheduler``), nothing else changed.

The embedded cluster listens on 127.0.0.1 only, over TLS with a
certificate made for it in memory (distributed.Security.temporary): a
process without that certificate, another local user's included, can
neither join it nor talk to it. It serves no dashboard, and the plain-HTTP
servers its scheduler and workers open have no routes (NO_HTTP_ROUTES).

DIR/rows.csv is the study's journal: one line per actuator, appended as
each result arrives; DIR/study.json says which study it belongs to, and
DIR/.lock keeps a second run out while one holds the folder.
Rerunning the same command after an interrupt computes only the actuators
not yet in the journal (a line cut short by a kill is dropped and computed
again), so no actuator is written twice. When every actuator is in,
DIR/study.csv (the journal in actuator order, without the run times:
byte-identical for the same study), DIR/study.md and its figures are
written (pipeline.tools.study_report).
"""

import argparse
import contextlib
import csv
import fcntl
import hashlib
import io
import json
import logging
import os
import sys
import time
import uuid
from pathlib import Path

import numpy as np

from pipeline.build import stage
from pipeline.model.params import parse
from pipeline.tools import study_actuator, study_file, study_report
from pipeline.tools.progress import Progress

JOURNAL, IDENTITY, TABLE, LOCK = "rows.csv", "study.json", "study.csv", ".lock"
# The embedded cluster's HTTP servers serve nothing (see _client).
NO_HTTP_ROUTES = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}
# One thread per worker process: the balances' small matrices gain nothing
# from more, and the processes run side by side.
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def header(study):
    """The journal's columns: the actuator, its varied values, its status, its headline figures, its run time."""
    amplitudes = parse(study.params_text(0), source=study.source).experiment.torque_amplitudes_Nm
    return ["actuator", *study.keys, "status", "error", *study_actuator.columns(amplitudes), "seconds"]


def identity(study):
    """A digest of what the study computes: its actuators' params files and time limit."""
    h = hashlib.sha256()
    h.update(study_file.toml_text(study.base).encode())
    h.update(json.dumps([study.keys, study.integer, study.time_limit_s]).encode())
    h.update(np.ascontiguousarray(study.values, dtype="<f8").tobytes())
    return h.hexdigest()


def _cell(v):
    if isinstance(v, float | np.floating):
        return stage.format_float(v)
    return str(v)


def row_line(columns, row):
    """One journal line (CSV, ending in a newline) of ``row``; a column it lacks is empty."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row[c]) if c in row else "" for c in columns])
    return buf.getvalue()


def read_journal(path, columns):
    """{actuator: line} of the complete lines of the journal at ``path``, cutting off a line a kill left short."""
    path = Path(path)
    if not path.exists():
        return {}
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
        with open(path, "r+b") as f:
            f.truncate(len(data))
    lines = data.decode("utf-8").splitlines(keepends=True)
    if not lines:
        return {}
    if next(csv.reader([lines[0]])) != columns:
        raise study_file.StudyError(f"{path}: its columns are not this study's: use a new --out, or remove {path}")
    done = {}
    for number, line in enumerate(lines[1:], 2):
        cells = next(csv.reader([line]))
        if len(cells) != len(columns) or not cells[0].isdigit():
            raise study_file.StudyError(
                f"{path}: line {number} is not a row of this study ({len(cells)} cells): use a new --out, or remove {path}"
            )
        done.setdefault(int(cells[0]), line)
    return done


def _append(fd, line):
    """Append ``line`` to the journal at ``fd`` in full (O_APPEND: each write lands at its end)."""
    view = memoryview(line.encode("utf-8"))
    while view:
        view = view[os.write(fd, view) :]


def _identity_of(path):
    """study.json's contents; a file that is not one is refused in one line."""
    try:
        theirs = json.loads(Path(path).read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError):
        theirs = None
    if not isinstance(theirs, dict):
        raise study_file.StudyError(f"{path} is not a study's identity file: use a new --out, or remove it")
    return theirs


def _prepare(study, out):
    """Make DIR, claim it for this study; {actuator: line} already done."""
    out.mkdir(parents=True, exist_ok=True)
    me = {"study": study.source, "kind": study.kind, "actuators": len(study.values), "identity": identity(study)}
    ident = out / IDENTITY
    if ident.exists():
        theirs = _identity_of(ident)
        if theirs.get("identity") != me["identity"]:
            raise study_file.StudyError(
                f"{out} holds another study ({theirs.get('study')!r}): use a new --out, or remove {out}"
            )
    else:
        stage.write_atomic(ident, json.dumps(me, indent=1) + "\n")
    columns = header(study)
    done = read_journal(out / JOURNAL, columns)
    if not (out / JOURNAL).exists() or (out / JOURNAL).stat().st_size == 0:
        stage.write_atomic(out / JOURNAL, ",".join(columns) + "\n")
    return columns, done


def _client(scheduler, workers):
    """(client, cluster or None): the cluster at ``scheduler``, or an embedded one of ``workers`` processes."""
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    # Each scheduler and worker also opens a plain-HTTP server (health, metrics, logs, call stacks) that TLS
    # does not cover: with no routes it answers nothing but 404, to another local user too.
    with dask.config.set(NO_HTTP_ROUTES):
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            security=True,
            silence_logs=logging.ERROR,
            # set in each worker process, not in this one (a caller's own numba may have started its threads);
            # Dask's distributed.nanny.pre-spawn-environ sets the BLAS ones before the spawn too
            env=WORKER_ENV,
        )
        return Client(cluster), cluster


def run(study, out, workers=None, scheduler=None, client=None, on_row=None, progress_stream=None):
    """Compute every actuator of ``study`` not yet in DIR's journal, then the table and report.

    On ``client`` (a dask.distributed.Client, left open) if given, else on
    the cluster at ``scheduler``, else on an embedded one of ``workers``
    processes. ``on_row(row)`` is called after each row is journaled (the
    tests' hook). Returns {"computed": rows computed now, "core_seconds":
    their run time}.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with _only_run(out):
        return _run(study, out, workers, scheduler, client, on_row, progress_stream)


@contextlib.contextmanager
def _only_run(out):
    """Hold DIR for this run: a second run in the same folder would compute every actuator twice."""
    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise study_file.StudyError(
                f"{out} is in use by another run of this study: wait for it, or use a new --out"
            )
        yield
    finally:
        os.close(fd)


def _run(study, out, workers, scheduler, client, on_row, progress_stream):
    columns, done = _prepare(study, out)
    pending = [i for i in range(len(study.values)) if i not in done]
    computed, core_seconds = 0, 0.0
    if pending:
        own = client is None
        cluster = None
        if own:
            client, cluster = _client(scheduler, workers)
        progress = Progress(len(study.values), "actuators", stream=progress_stream, already=len(done))
        fd = os.open(out / JOURNAL, os.O_WRONLY | os.O_APPEND)
        try:
            computed, core_seconds = _compute(study, client, pending, columns, fd, progress, on_row)
        finally:
            os.close(fd)
            progress.close()
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    _finish(study, out, columns)
    return {"computed": computed, "core_seconds": core_seconds}


class ClusterLost(RuntimeError):
    """Actuators whose results the cluster lost (not their own failure): they stay pending."""


def _compute(study, client, pending, columns, fd, progress, on_row):
    import dask
    from dask.distributed import as_completed
    from distributed.scheduler import KilledWorker

    # keys of this run alone: a cancelled run's keys may still be releasing on the scheduler, and a future
    # of the same key would be cancelled with them
    tag = f"{identity(study)[:12]}-{uuid.uuid4().hex[:8]}"
    futures = client.map(
        study_actuator.evaluate,
        pending,
        [study.params_text(i) for i in pending],
        [study.time_limit_s] * len(pending),
        key=[f"actuator-{tag}-{i}" for i in pending],
        pure=False,
    )
    which = {f.key: i for f, i in zip(futures, pending)}
    computed, core_seconds, lost = 0, 0.0, []
    try:
        for future in as_completed(futures):
            i = which[future.key]
            try:
                row = future.result()
            except KilledWorker:
                # the actuator's own doing, as far as Dask can tell: each worker that ran it died
                row = {
                    "actuator": i,
                    "status": "failed",
                    "error": f"every worker that ran it died ({dask.config.get('distributed.scheduler.allowed-failures') + 1} times)",
                }
            except (
                Exception
            ) as err:  # the cluster, not the actuator (a lost scheduler): not journaled, a rerun computes it
                lost.append((i, f"{type(err).__name__}: {err}".splitlines()[0]))
                continue
            row |= {
                k: int(v) if integer else float(v) for k, v, integer in zip(study.keys, study.values[i], study.integer)
            }
            _append(fd, row_line(columns, row))
            computed += 1
            core_seconds += float(row.get("seconds", 0.0))
            progress.update()
            if on_row is not None:
                on_row(row)
    finally:
        for f in futures:
            f.cancel()
    if lost:
        raise ClusterLost(
            f"{len(lost)} actuators were lost with the cluster ({lost[0][1]}); the same command computes them"
        )
    return computed, core_seconds


def _finish(study, out, columns):
    done = read_journal(out / JOURNAL, columns)
    if len(done) < len(study.values):
        return
    keep = columns[:-1]  # without the run time: the table is the same for the same study
    lines = [",".join(keep) + "\n"]
    for i in sorted(done):
        cells = next(csv.reader([done[i]]))
        lines.append(row_line(keep, dict(zip(columns, cells))))
    stage.write_atomic(out / TABLE, "".join(lines))
    study_report.write(study, out, out / TABLE)


def _parser():
    p = argparse.ArgumentParser(
        prog="python -m pipeline.tools.study",
        description="Run a tolerance or design-space study (many actuators about one params file) on Dask: "
        "each actuator's guaranteed and best-case bandwidths, folds, cusp and drive needs, by the stages' own code; "
        "one row per actuator in DIR/study.csv, a report in DIR/study.md. Interrupted, the same command resumes.",
        epilog="example: python -m pipeline.tools.study studies/paper_tolerance.toml --out study_out (docs/study.md)",
    )
    p.add_argument("study", help="the study file (TOML; docs/study.md)")
    p.add_argument("--out", required=True, help="folder for the journal, the table and the report")
    p.add_argument("--workers", type=int, help="worker processes of the embedded cluster (default: every core)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tls://host:port) instead of an embedded one"
    )
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    started = time.perf_counter()
    if args.workers is not None and args.workers < 1:
        print(f"error: --workers = {args.workers!r} must be at least 1", file=sys.stderr)
        return 2
    try:
        study = study_file.load(args.study)
        # a folder holding another study is refused before anything is written
        ident = Path(args.out) / IDENTITY
        if ident.exists() and _identity_of(ident).get("identity") != identity(study):
            raise study_file.StudyError(f"{args.out} holds another study: use a new --out, or remove {args.out}")
    except study_file.StudyError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        summary = run(study, args.out, workers=args.workers, scheduler=args.scheduler)
    except (study_file.StudyError, ClusterLost) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2 if isinstance(err, study_file.StudyError) else 1
    except KeyboardInterrupt:
        out = Path(args.out)
        n = len(read_journal(out / JOURNAL, header(study)))
        print(
            f"interrupted: {n} of {len(study.values)} actuators in {out / JOURNAL}; the same command resumes",
            file=sys.stderr,
        )
        return 130
    written = ", ".join(str(Path(args.out) / name) for name in (TABLE, *study_report.written(study)))
    print(
        f"wrote {written} in {time.perf_counter() - started:.2f} s "
        f"({len(study.values)} actuators, {summary['computed']} computed now in {summary['core_seconds']:.1f} core-s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
