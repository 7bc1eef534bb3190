"""The study table: read and check a yade-batch table, one Row per line.

The format is yade-batch's (``yade-batch TABLE yade_scripts/deposit.py`` runs the same table):
``#`` starts a comment, the first non-empty line names the columns, ``=`` repeats the value of the
row above, ``*`` leaves the parameter at its default, values are Python literals (strings quoted).
The ``description`` column names each row; the special columns ``!THREADS`` and
``!OMP_NUM_THREADS`` give a row's YADE threads. Every other column must be a parameter of
``core.schema``.
"""

import ast
import re
from dataclasses import dataclass

from core import schema, stability
from core.errors import UserError

THREAD_COLUMNS = ("!THREADS", "!OMP_NUM_THREADS")
# A description names a directory and yade-batch's log file: no separators, no leading dot.
DESCRIPTION_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.=+-]*$")


@dataclass(frozen=True)
class Row:
    """One row of a study table.

    Attributes
    ----------
    line : int
        Line number in the table file (1-based, as an editor and yade-batch show it).
    description : str
        The row's name: its directory under ``DIR/rows`` and its yade-batch log name.
    values : dict
        The parameters the row sets (checked and typed); columns holding ``*`` are absent.
    params : dict
        Every parameter of the run (``schema.resolve(values)``).
    threads : int
        YADE threads for this row (``!THREADS`` column, default 1).
    """

    line: int
    description: str
    values: dict
    params: dict
    threads: int = 1


def _table_error(path, line, message, row=None, column=None):
    where = "%s line %d" % (path, line)
    if row is not None:
        where += ", row %r" % row
    if column is not None:
        where += ", column %s" % column
    return UserError("%s: %s" % (where, message))


def _raw_lines(path):
    """(line number, cell list) of every non-empty line, comments removed as yade-batch does."""
    try:
        # utf-8-sig: a byte-order mark (as some editors and spreadsheets write) is not a heading
        with open(path, encoding="utf-8-sig") as f:
            text = f.read()
    except OSError as exc:
        raise UserError("cannot read table %s: %s" % (path, exc.strerror or exc)) from None
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        cells = re.sub(r"\s*#.*", "", line).split()
        if cells:
            out.append((number, cells))
    return out


def _check_columns(path, line, headings):
    if "description" not in headings:
        raise _table_error(path, line, "no description column: add one naming each row (the "
                           "row's folder DIR/rows/<description> and its yade-batch log)")
    seen = set()
    for name in headings:
        if name in seen:
            raise _table_error(path, line, "column %s appears twice" % name)
        seen.add(name)
        if name == "description" or name in THREAD_COLUMNS:
            continue
        if name.startswith("!") or name.endswith("!"):
            raise _table_error(path, line, "special column %s is not supported: allowed "
                               "description, %s and parameters (fouling params lists them)"
                               % (name, ", ".join(THREAD_COLUMNS)))
        if name not in schema.PARAMS:
            raise _table_error(path, line, "unknown column %s: allowed description, %s and "
                               "parameters (fouling params lists them)"
                               % (name, ", ".join(THREAD_COLUMNS)))


def _literal(path, line, description, column, text):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        raise _table_error(path, line, "%s is not a Python literal (numbers as 3e-05, strings "
                           "quoted: 'tube', booleans True/False)" % text,
                           description, column) from None


def _parse_row(path, line, headings, cells):
    raw = dict(zip(headings, cells))
    description = raw["description"]
    if not DESCRIPTION_RE.match(description):
        raise _table_error(path, line, "description %r: allowed letters, digits and _ . = + - "
                           "(not starting with . or -), no quotes" % description)
    values, threads = {}, 1
    for column, text in raw.items():
        if column == "description" or text == "*":
            continue
        value = _literal(path, line, description, column, text)
        if column in THREAD_COLUMNS:
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise _table_error(path, line, "%s: allowed an integer >= 1" % text,
                                   description, column)
            threads = value
            continue
        try:
            values[column] = schema.check_value(column, value)
        except schema.ParamError as exc:
            raise _table_error(path, line, str(exc), description, column) from None
    try:
        params = schema.resolve(values)
        stability.check_stability(params)
    except schema.ParamError as exc:
        raise _table_error(path, line, str(exc), description) from None
    return Row(line, description, values, params, threads)


def read_table(path):
    """Read and check a whole study table before anything runs.

    Parameters
    ----------
    path : str
        A yade-batch table (see the module docstring).

    Returns
    -------
    list of Row
        In table order.

    Raises
    ------
    UserError
        One line naming the file, line, row and column of the first problem: an unknown column,
        a bad value, a wrong number of cells, a repeated or unsafe description, an ``=`` with no
        row above.
    """
    lines = _raw_lines(path)
    if not lines:
        raise UserError("%s: empty table: the first non-comment line names the columns" % path)
    head_line, headings = lines[0]
    _check_columns(path, head_line, headings)
    if len(lines) == 1:
        raise UserError("%s: the table has columns but no rows" % path)
    rows, previous, lines_of = [], None, {}
    for line, cells in lines[1:]:
        if len(cells) != len(headings):
            raise _table_error(path, line, "%d cells for %d columns (%s)"
                               % (len(cells), len(headings), " ".join(headings)))
        for i, text in enumerate(cells):
            if text == "=":
                if previous is None:
                    raise _table_error(path, line, "'=' repeats the row above, but this is the "
                                       "first row", column=headings[i])
                cells[i] = previous[i]
        previous = cells
        row = _parse_row(path, line, headings, cells)
        if row.description in lines_of:
            raise _table_error(path, line, "description %r repeats line %d: each row needs its "
                               "own" % (row.description, lines_of[row.description]))
        lines_of[row.description] = line
        rows.append(row)
    return rows
