"""The paper's printed numbers of its equations, figures and tables.

The code names them by their LaTeX labels ("tns", "fa_phs", "zcf"); a
reader of the paper knows them as (8), Fig. 7 and Table II. ``eq``,
``fig_number`` and ``table_number`` give the printed name of one label;
``render`` rewrites the label references of a Markdown report into printed
names, so that every report a stage writes cites the paper as it is printed.
The order comes from ``data/paper.toml [numbering]`` (checked against the
paper's source by tests/test_figures.py).
"""

import re

from pipeline.model.published import PAPER

_NUMBERING = PAPER["numbering"]
EQUATIONS = tuple(_NUMBERING["equations"])
FIGURES = tuple(_NUMBERING["figures"])
TABLES = tuple(_NUMBERING["tables"])
_ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X")


def eq(label):
    """The paper's printed number of equation ``label``: eq("tns") is "(8)"."""
    return f"({EQUATIONS.index(label) + 1})"


def fig_number(stem):
    """The paper's printed figure name: fig_number("fa_phs") is "Fig. 7"."""
    return f"Fig. {FIGURES.index(stem) + 1}"


def table_number(stem):
    """The paper's printed table name: table_number("zcf") is "Table II"."""
    return f"Table {_ROMAN[TABLES.index(stem)]}"


def panel(k):
    """The paper's label of the k-th panel (from 0) of a figure: "(a)", "(b)", ...; "(27)" past "(z)"."""
    return f"({chr(ord('a') + k)})" if 0 <= k < 26 else f"({k + 1})"


def printed(label):
    """The printed name of a LaTeX label "fig:x" or "tab:x"; other labels unchanged."""
    kind, _, stem = label.partition(":")
    if kind == "fig" and stem in FIGURES:
        return fig_number(stem)
    if kind == "tab" and stem in TABLES:
        return table_number(stem)
    return label


_EQ_LABEL = "|".join(sorted(map(re.escape, EQUATIONS), key=len, reverse=True))
_EQ_ITEM = rf"(?:\((?:{_EQ_LABEL})\)|(?:{_EQ_LABEL})\b)"
# "eq. (tns)", "eq. tns", "eqs. (kdes), (tns)", "eqs. (wsat) and (kdes)": every item a label
_EQ_LIST = re.compile(rf"\b([Ee]qs?\.) ({_EQ_ITEM}(?:(?:, | and |-){_EQ_ITEM})*)")
_EQ_ONE = re.compile(rf"\(({_EQ_LABEL})\)|\b({_EQ_LABEL})\b")
_FIG_LABEL = "|".join(sorted(map(re.escape, FIGURES), key=len, reverse=True))
# "Fig. fa_phs", "Figs. phs, fbs", "Figs. phsresult and dfsresult": every item a label
_FIG_LIST = re.compile(rf"\b(Figs?\.) ((?:{_FIG_LABEL})\b(?:(?:, | and | / |/)(?:{_FIG_LABEL})\b)*)")
_FIG_ONE = re.compile(rf"\b({_FIG_LABEL})\b")
_LATEX_LABEL = re.compile(r"`?\b((?:fig|tab):[a-z_]+)\b`?")


def _equations(match):
    """The printed form of one matched "eq. ..." list."""
    return f"{match.group(1)} {_EQ_ONE.sub(lambda i: eq(i.group(1) or i.group(2)), match.group(2))}"


def render(text):
    """``text`` with every reference by label replaced by the paper's printed name.

    "eq. (tns)" and "eq. tns" become "eq. (8)", "eqs. (kdes), (tns)" becomes
    "eqs. (5), (8)", "Fig. fa_phs" and "`fig:fa_phs`" become "Fig. 7",
    "tab:zcf" becomes "Table II". Words that are no label of the paper are left
    as they are ("eq. of motion", "Fig. 3").
    """
    text = _EQ_LIST.sub(_equations, text)
    text = _FIG_LIST.sub(
        lambda m: f"{m.group(1)} {_FIG_ONE.sub(lambda i: fig_number(i.group(1))[len('Fig. ') :], m.group(2))}", text
    )
    return _LATEX_LABEL.sub(lambda m: printed(m.group(1)) if printed(m.group(1)) != m.group(1) else m.group(0), text)
