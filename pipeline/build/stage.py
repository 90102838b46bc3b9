"""What every pipeline stage shares: its command line, output and report.

A stage module declares what it writes and reads (``WRITES``, ``READS``:
pipeline.build.graph, which the Makefile's rules come from), defines
``build(params) -> {filename: text or bytes}`` (or
``build(params, results)`` when it reads upstream files in the results
folder ``results``) and ends with
``stage.main(build)``. It is run as ``python -m pipeline.NAME PARAMS OUTDIR``
and writes each file into OUTDIR atomically: bad params exit with status 2
and one line on stderr before anything is written; an interrupted stage
leaves no file half-written.
"""

import argparse
import contextlib
import csv
import inspect
import json
import os
import sys
import tempfile
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

from pipeline import STARTED
from pipeline.model import numbering
from pipeline.model.params import load_or_exit
from pipeline.model.result_names import SHARED_FOLDER


@contextlib.contextmanager
def atomic_path(path):
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the block ends.

    The rename is atomic on POSIX, so readers and an interrupted build see
    either the old file or the complete new one, never a part: if the block
    raises (or is interrupted), the temporary file is removed and ``path``
    is left as it was. Every output of the build is written through this.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield tmp
        publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomic(path, text):
    """Write str or bytes ``text`` to ``path`` atomically (``atomic_path``)."""
    with atomic_path(path) as tmp:
        if isinstance(text, bytes):
            Path(tmp).write_bytes(text)
        else:
            with open(tmp, "w", encoding="utf-8", newline="\n") as f:
                f.write(text)


def write_output(path, text):
    """Write a stage's output ``text`` to ``path`` atomically; a Markdown report cites the paper's printed numbers.

    Reports are written with label references ("eq. (tns)", "fig:fa_phs"),
    the names the code knows; the reader gets the numbers the paper prints.
    """
    write_atomic(path, numbering.render(text) if Path(path).suffix == ".md" else text)


def publish(tmp, path):
    """Rename a finished temporary file onto ``path`` with the usual permissions.

    mkstemp creates files readable by their owner only; an output should be
    as readable as any file the user creates (0666 less the umask).
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def format_float(x):
    """Shortest repr that round-trips a float: deterministic CSV cells."""
    return repr(float(x))


def file_texts(contents):
    """{file name: text} from {file name: content}: a .csv's columns by csv_text, a .json's object as JSON."""
    return {
        name: csv_text(c) if name.endswith(".csv") else json.dumps(c, indent=1) + "\n" for name, c in contents.items()
    }


def csv_text(columns):
    """A CSV document from ``{header: 1-D array or list}``, in given order.

    Floats are written with ``format_float``; strings and ints as they are.
    """
    names = list(columns)
    cols = [np.asarray(columns[n]) for n in names]
    lengths = {len(c) for c in cols}
    if len(lengths) != 1:
        raise ValueError(f"columns of unequal length: { {n: len(c) for n, c in zip(names, cols)} }")
    # as format_float and str would, cell by cell, on the columns' Python values (tolist): numpy's scalars cost more per cell than the text
    cells = [
        list(map(repr, c.astype(float).tolist())) if c.dtype.kind == "f" else list(map(str, c.tolist())) for c in cols
    ]
    lines = [",".join(names)] + [",".join(row) for row in zip(*cells)]
    return "\n".join(lines) + "\n"


def read_csv(path):
    """{header: list of str} of a CSV written by ``csv_text``."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return {name: [row[i] for row in rows[1:]] for i, name in enumerate(rows[0])}


ARGUMENTS = {
    "PARAMS": "the params file (TOML), for example params/paper.toml",
    "OUTDIR": "the results folder to write into (and read upstream results from)",
    "RESULTS": "the results folder to read",
    "FIGS": "the folder to write the figures and reports into",
}


def parse_args(names, argv=None, defaults=None):
    """The command line of an entry point ``python -m MODULE NAME ...``, by argparse.

    ``--help`` prints the running module's summary (its docstring's first
    paragraph) and each argument's meaning (ARGUMENTS); a wrong count of
    arguments is a usage message and exit status 2. ``defaults`` makes
    arguments optional: {NAME: value}.
    """
    main_module = sys.modules["__main__"]
    spec = getattr(main_module, "__spec__", None)
    parser = argparse.ArgumentParser(
        prog=f"python -m {spec.name}" if spec else Path(sys.argv[0]).name,
        description=(main_module.__doc__ or "").strip().split("\n\n")[0],
    )
    defaults = defaults or {}
    for name in names:
        if name in defaults:
            parser.add_argument(
                name.lower(),
                metavar=name,
                nargs="?",
                default=defaults[name],
                help=f"{ARGUMENTS[name]} (default {defaults[name]})",
            )
        else:
            parser.add_argument(name.lower(), metavar=name, help=ARGUMENTS[name])
    return parser.parse_args(sys.argv[1:] if argv is None else argv)


def read_columns(path):
    """{header: ndarray} of a CSV written by ``csv_text``; a column whose every cell parses as a float is float.

    A figure stage reads the same large table for each of its panels: the
    parsed file is kept for as long as it is unchanged on disk, and each
    call gets its own copy of the columns.
    """
    st = os.stat(path)  # an atomic rewrite (write_atomic) is a new inode
    columns = _parsed_columns(os.path.realpath(path), st.st_ino, st.st_mtime_ns, st.st_size)
    return {name: values.copy() for name, values in columns.items()}


@lru_cache(maxsize=16)
def _parsed_columns(path, inode, mtime_ns, size):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    out = {}
    for name, values in zip(rows[0], zip(*rows[1:]) if len(rows) > 1 else [()] * len(rows[0])):
        try:
            out[name] = np.fromiter(map(float, values), dtype=float, count=len(values))
        except ValueError:
            out[name] = np.array(values)
    return out


def check_outputs(path, names, declared):
    """Raise RuntimeError unless ``names`` are the files ``declared`` by the module at ``path``.

    The Makefile's rules come from the declarations (pipeline.build.graph): a
    stage that wrote a file it does not declare would leave it out of the
    build graph.
    """
    if sorted(names) != sorted(declared):
        raise RuntimeError(f"{path} wrote {sorted(names)} but declares {sorted(declared)} (pipeline.build.graph)")


def declared_writes(build):
    """The files the module defining ``build`` declares in WRITES, or None for a build that is not a stage's (a test's own)."""
    writes = build.__globals__.get("WRITES")  # the defining module's, however it was run (python -m, runpy)
    return None if writes is None else [n for k in writes for n in ((k,) if isinstance(k, str) else k)]


def read_inputs(results, *names):
    """The results files ``names`` from the folder ``results``, each parsed by its kind, in the order named.

    A CSV as ``read_columns``, JSON as its object, a ``.npy`` array as numpy
    loads it, anything else (Markdown) as its text.
    """
    readers = {".csv": read_columns, ".json": lambda p: json.loads(p.read_text(encoding="utf-8")), ".npy": np.load}
    return tuple(readers.get(Path(n).suffix, lambda p: p.read_text(encoding="utf-8"))(Path(results) / n) for n in names)


def shared_path(name):
    """The path of ``name`` in SHARED_FOLDER, where the params-free stages write."""
    return Path(__file__).resolve().parents[2] / SHARED_FOLDER / name


def main_shared(build, argv=None):
    """Run a stage that declares SHARED = True: ``build()`` takes no params; write atomically, report one line."""
    outdir = Path(parse_args(("OUTDIR",), argv).outdir)
    outputs = build()
    check_outputs(build.__globals__["__file__"], outputs, declared_writes(build))
    _write_all(outdir, outputs)


def _write_all(outdir, outputs):
    """Write each of {name: text} into ``outdir`` (made if missing) atomically, and report the stage's one line."""
    outdir.mkdir(parents=True, exist_ok=True)
    for name, text in outputs.items():
        write_output(outdir / name, text)
    print(f"wrote {', '.join(str(outdir / name) for name in outputs)} in {time.perf_counter() - STARTED:.2f} s")


def main(build, argv=None):
    """Run a stage: load params, build, write atomically, report one line."""
    args = parse_args(("PARAMS", "OUTDIR"), argv)
    params = load_or_exit(args.params)
    outdir = Path(args.outdir)
    # a stage that reads upstream results takes the folder they are in
    takes_results = len(inspect.signature(build).parameters) == 2
    outputs = build(params, outdir) if takes_results else build(params)
    declared = declared_writes(build)
    if declared is not None:
        check_outputs(build.__globals__["__file__"], outputs, declared)
    _write_all(outdir, outputs)
