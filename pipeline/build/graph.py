"""The build graph, read from the stage modules themselves.

A stage says at its top, in plain literals, what it writes and reads::

    WRITES = {"fa_phs.csv": "what the file holds", ...}  # a tuple key: files sharing one line
    READS = ("table2.csv", ...)                         # the files of results/ it reads

A stage lives under ``pipeline/stages/`` or ``derivations/`` and writes into
results/, or under ``pipeline/figures/`` and writes into paper_figs/
(``check`` refuses a declaration anywhere else). A figure module draws one
label of the paper (or of beyond it), and its files follow from its name::

    LABEL = "fig:nsee"          # "tab:zcf", "beyond:nfr", ...
    READS = (...)
    ABOUT = "what it shows"     # its line in paper_figs/README.md
    CAPTION = "..."             # beyond the paper only (the paper's captions: data/paper.toml)
    BY_GAIN_DEFINITION = True   # also <name>_<definition>, per vocabulary.GAIN_DEFINITIONS
    TABLE = True                # also <name>.csv, .md, .tex
    FIGURE = False              # no <name>.pdf, .png: a table only

or several labels drawn the same way, each under its own stem, sharing the
module's READS and BY_GAIN_DEFINITION unless an entry says otherwise::

    FIGURES = {"fa_phs": {"label": "fig:fa_phs", "about": "..."}, "fa_dfs": {...}}

A stage that lists other stages (a folder's README.md, rendered by
``readme``; the report's manifest) declares ``INDEX = True``: it depends on
every module.

A stage whose outputs do not depend on the params file (SymPy's findings)
declares ``SHARED = True``: it writes into vocabulary.SHARED_FOLDER, one copy
for every OUT, its rule has no params prerequisite, and a stage that READS
one of its files depends on that copy.

A core module that reads a file of the repository declares it,
``DATA = ("data/paper.toml",)``; every stage importing it depends on it.

Nothing here imports a stage: the declarations are read with ``ast``, so
``python -m pipeline.build.graph`` runs on the system Python before .venv
exists and writes the Makefile's rules (``build/graph.mk``). The tests,
the report's manifest and the two folders' README indexes read the same
lists (``stages()``).
"""

import ast
import hashlib
import json
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from pipeline.model.result_names import GAIN_DEFINITIONS, SHARED_FOLDER

REPO = Path(__file__).resolve().parents[2]
SOURCES = ("pipeline/*.py", "pipeline/*/*.py", "derivations/*.py")
FIGURE_FOLDER = "pipeline/figures"
STAGE_FOLDERS = ("pipeline/stages", FIGURE_FOLDER, "derivations")
FIGURE_FORMATS = ("pdf", "png")
TABLE_FORMATS = ("csv", "md", "tex")


@dataclass(frozen=True)
class Figure:
    """One label of the paper (or beyond it) that a figure module draws, and its files."""

    stem: str
    label: str
    reads: tuple
    about: str
    caption: str
    files: tuple  # in paper_figs/: a table first (the headline of a tab: label), then the figure's stems


@dataclass(frozen=True)
class Stage:
    """One entry point of ``make all``: a module, what it writes and what it depends on.

    ``writes`` maps each group of output names (a tuple) to its description;
    ``imports`` are the repository modules it imports, transitively, and
    ``data`` the repository files those declare.
    """

    module: str
    path: str
    folder: str  # "results", "paper_figs", or "shared" (SHARED = True: params-free, one copy in SHARED_FOLDER for every OUT)
    writes: dict
    reads: tuple
    imports: tuple
    data: tuple
    figures: tuple = ()  # the labels a figure module draws
    index: bool = False  # lists other stages (INDEX): its output is the same for every params file

    @property
    def outputs(self):
        """Every file name it writes, in declaration order."""
        return [name for group in self.writes for name in group]

    @property
    def summary(self):
        """Its module docstring's first paragraph, on one line."""
        return " ".join(_module(self.path).docstring.split("\n\n")[0].split())


@dataclass(frozen=True)
class _Module:
    """What the graph reads of a module: its docstring, its literal declarations (as their repr) and the names its import statements import."""

    docstring: str
    declarations: str
    imports: tuple


def _read(path):
    """_Module of the module at ``path``, from its syntax tree."""
    tree = ast.parse((REPO / path).read_text(encoding="utf-8"), filename=path)
    found = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                found[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                continue
    names = []
    for node in _statements(tree.body):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    return _Module(ast.get_docstring(tree) or "", repr(found), tuple(names))


# Parsing every module's syntax tree again in each stage that lists every
# stage (the two indexes, the report) is wasted work: ``python -m
# pipeline.build.graph`` keeps what it read of each module here, under the SHA-256
# of its bytes, and a module whose bytes have another hash is parsed again.
CACHE = REPO / "build" / "graph_cache.json"


@cache
def _cached():
    try:
        return json.loads(CACHE.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


@cache
def _digest(path):
    return hashlib.sha256((REPO / path).read_bytes()).hexdigest()


@cache
def _module(path):
    entry = _cached().get(path)
    if entry is not None and entry[0] == _digest(path):
        return _Module(entry[1], entry[2], tuple(entry[3]))
    return _read(path)


def write_cache(target=CACHE):
    """Write what was read of every module (sources()) to ``target``, atomically."""
    entries = {}
    for path in sources():
        m = _module(path)
        entries[path] = [_digest(path), m.docstring, m.declarations, list(m.imports)]
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(json.dumps(entries, indent=0, sort_keys=True) + "\n", encoding="utf-8")
    tmp.replace(target)


@cache
def _declarations(path):
    return ast.literal_eval(_module(path).declarations)


def declarations(path):
    """{NAME: value} of the module's top-level assignments of literals (``ast.literal_eval``)."""
    return dict(_declarations(path))


def _module_files(name):
    """The repository files importing the dotted ``name`` runs: each package's __init__.py, then the module."""
    parts = name.split(".")
    found = [REPO.joinpath(*parts[:i], "__init__.py") for i in range(1, len(parts) + 1)]
    found.append(REPO.joinpath(*parts[:-1], parts[-1] + ".py"))
    return [str(p.relative_to(REPO)) for p in found if p.is_file()]


def _statements(body):
    """Every statement of ``body``, and of the blocks inside them: an import is a statement, so no expression is entered."""
    for node in body:
        yield node
        for block in ("body", "orelse", "finalbody", "handlers", "cases"):
            inner = getattr(node, block, None)
            if isinstance(inner, list):
                yield from _statements(inner)


@cache
def _direct_imports(path):
    """The repository files the import statements of ``path`` name (with their packages' __init__.py)."""
    found = set()
    for name in _module(path).imports:
        found.update(_module_files(name))
    return found


@cache
def imports(path):
    """The repository modules ``path`` imports, transitively (repo-relative paths, sorted)."""
    # the packages a module lives in run their __init__.py first
    seen = {f for f in _module_files(".".join(Path(path).with_suffix("").parts)) if f != path}
    todo = [path, *seen]
    while todo:
        for f in _direct_imports(todo.pop()):
            if f not in seen and f != path:
                seen.add(f)
                todo.append(f)
    return tuple(sorted(seen))


FIGURE_KEYS = ("label", "reads", "about", "caption", "by_gain_definition", "table", "figure")


def _figure(stem, d):
    """A Figure from its declaration ``d`` (the keys of FIGURE_KEYS)."""
    unknown = set(d) - set(FIGURE_KEYS)
    if unknown:
        raise ValueError(f"figure {stem}: unknown keys {sorted(unknown)} (known: {FIGURE_KEYS})")
    stems = [stem] + ([f"{stem}_{g}" for g in GAIN_DEFINITIONS] if d.get("by_gain_definition") else [])
    files = [f"{stem}.{ext}" for ext in TABLE_FORMATS] if d.get("table") else []
    files += [f"{s}.{ext}" for s in stems for ext in FIGURE_FORMATS] if d.get("figure", True) else []
    return Figure(stem, d["label"], tuple(d.get("reads", ())), d.get("about", ""), d.get("caption", ""), tuple(files))


def _figures(path, d):
    """The figures a module declares: FIGURES = {stem: {...}}, or one, named for the module, by LABEL, READS, ..."""
    if "FIGURES" in d:  # the module's READS and BY_GAIN_DEFINITION hold for each, unless it says otherwise
        shared = {k.lower(): d[k] for k in ("READS", "BY_GAIN_DEFINITION") if k in d}
        return tuple(_figure(stem, {**shared, **f}) for stem, f in d["FIGURES"].items())
    if "LABEL" in d:
        return (_figure(Path(path).stem, {k.lower(): d[k] for k in (k.upper() for k in FIGURE_KEYS) if k in d}),)
    return ()


def _writes(path, d):
    """(figures, {group of names: description}, reads) a module declares."""
    figures = _figures(path, d)
    if figures:
        return figures, {f.files: f.about for f in figures}, tuple(dict.fromkeys(r for f in figures for r in f.reads))
    if "WRITES" in d:
        return (
            (),
            {(k,) if isinstance(k, str) else tuple(k): v for k, v in d["WRITES"].items()},
            tuple(d.get("READS", ())),
        )
    return (), {}, ()


def declared_outputs(path):
    """The file names the module at ``path`` declares it writes (its own declarations only: cheap)."""
    rel = str(Path(path).resolve().relative_to(REPO))
    return [name for group in _writes(rel, declarations(rel))[1] for name in group]


def _stage(path):
    d = declarations(path)
    figures, writes, reads = _writes(path, d)
    if not writes:
        return None
    # an index lists every stage: it depends on every module's declarations
    deps = tuple(f for f in sources() if f != path) if d.get("INDEX") else imports(path)
    data = tuple(sorted({f for p in (path, *deps) for f in declarations(p).get("DATA", ())}))
    return Stage(
        module=".".join(Path(path).with_suffix("").parts),
        path=path,
        folder="shared" if d.get("SHARED") else "paper_figs" if path.startswith(FIGURE_FOLDER + "/") else "results",
        writes=writes,
        reads=reads,
        imports=deps,
        data=data,
        figures=figures,
        index=bool(d.get("INDEX")),
    )


def sources():
    """Every module of the pipeline and the derivations (repo-relative paths, sorted)."""
    return sorted(str(p.relative_to(REPO)) for pattern in SOURCES for p in REPO.glob(pattern))


@cache
def stages():
    """Every stage of ``make all``: the results stages first, then paper_figs/, each by path."""
    found = [s for s in map(_stage, sources()) if s]
    return tuple(sorted(found, key=lambda s: (s.folder != "results", s.path)))


def writer():
    """{results/ file name: the Stage that writes it}."""
    return {name: s for s in stages() if s.folder == "results" for name in s.outputs}


def check():
    """Raise ValueError if a stage lives outside the stage folders, two write one file, or one reads a file none writes."""
    for s in stages():
        if str(Path(s.path).parent) not in STAGE_FOLDERS:
            raise ValueError(f"{s.path} declares outputs outside the stage folders {STAGE_FOLDERS}")
    written = {}
    for s in stages():
        for name in s.outputs:
            if (s.folder, name) in written:
                raise ValueError(f"{s.path} and {written[s.folder, name]} both write {s.folder}/{name}")
            written[s.folder, name] = s.path
    for s in stages():
        missing = [name for name in s.reads if ("results", name) not in written and ("shared", name) not in written]
        if missing:
            raise ValueError(f"{s.path} reads results/{missing[0]}, which no stage writes")


# -- the folders' indexes ------------------------------------------------------


def _names(names):
    """Output names in a table cell: by stem, each stem's extensions once ("`sea` (.pdf, .png)")."""
    by_ext = {}
    for n in names:
        stem, _, ext = n.rpartition(".")
        by_ext.setdefault(ext, []).append(stem)
    stems = list(dict.fromkeys(n.rpartition(".")[0] for n in names))
    if len(set(map(tuple, by_ext.values()))) == 1 and len(by_ext) > 1:
        return ", ".join(f"`{st}`" for st in stems) + " (" + ", ".join(f".{e}" for e in by_ext) + ")"
    return ", ".join(f"`{n}`" for n in names)


def readme(folder, intro, outro):
    """The Markdown index of ``folder`` ("results" or "paper_figs"): one row per group of files a stage writes."""
    head = "| file | stage | what it holds |" if folder == "results" else "| file | module | what it is |"
    from pipeline.model.published import (
        PAPER,  # the paper's order of its figures and tables (not needed for the Makefile)
    )

    order = list(PAPER["captions"])

    def rank(row):
        label, path = row[0], row[1]
        return (0, order.index(label), "") if label in order else (1 if label else 2, 0, path)

    found = []  # (label, module path, files, about)
    for s in stages():
        if s.folder != folder:
            continue
        if s.figures:
            found += [
                (
                    f.label,
                    s.path,
                    f.files,
                    (f"beyond the paper (`{f.label}`): " if f.label.startswith("beyond:") else f"`{f.label}`: ")
                    + f.about,
                )
                for f in s.figures
            ]
        else:
            found += [("", s.path, group, about) for group, about in s.writes.items()]
    rows = [f"| {_names(files)} | `{path}` | {about} |" for _, path, files, about in sorted(found, key=rank)]
    return "\n".join([intro.strip(), "", head, "|---|---|---|", *rows, "", outro.strip(), ""])


# -- the Makefile's rules ------------------------------------------------------

FOLDER_VARIABLE = {"results": "$(RES)", "paper_figs": "$(FIGS)", "shared": SHARED_FOLDER}


def makefile():
    """The rules of every stage, and the lists RESULTS and PAPER_FIGS, as Make text."""
    check()
    lines = [
        "# Written by pipeline/build/graph.py from the stage modules' declarations; do not edit.",
        "",
        f"SHARED := {SHARED_FOLDER}",
    ]
    for folder, var in (("results", "RESULTS"), ("paper_figs", "PAPER_FIGS")):
        files = [f"{FOLDER_VARIABLE[folder]}/{n}" for s in stages() if s.folder == folder for n in s.outputs]
        lines.append(f"{var} := " + " ".join(files))
    lines.append("")
    shared = {n for s in stages() if s.folder == "shared" for n in s.outputs}
    for s in stages():
        out = FOLDER_VARIABLE[s.folder]
        targets = " ".join(f"{out}/{n}" for n in s.outputs)
        reads = [f"{SHARED_FOLDER if n in shared else '$(RES)'}/{n}" for n in s.reads]
        prereqs = [s.path, *s.imports, *s.data, *reads] + ([] if s.folder == "shared" else ["$(PARAMS)"])
        args = (
            SHARED_FOLDER
            if s.folder == "shared"
            else "$(PARAMS) $(RES)" + (" $(FIGS)" if s.folder == "paper_figs" else "")
        )
        lines += [
            f"# {s.summary}",
            f"{targets} &: {' '.join(prereqs)} | $(VENV_STAMP) $(BYTECODE)",
            f"\t@$(RUN) -m {s.module} {args}",
            "",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.stdout.write(makefile())
    write_cache()
