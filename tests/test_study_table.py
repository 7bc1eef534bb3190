"""The study table checker: yade-batch's format, refused before any job starts."""

import glob
import json
import math
import os
import textwrap

import pytest

from core import yadelaunch
from core.errors import UserError
from studies.table import read_table

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write(tmp_path, text, name="t.table"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return str(path)


def test_repeat_marker_copies_the_row_above_and_star_keeps_the_default(tmp_path):
    path = write(tmp_path, """
        # a comment line
        description scene    d_min  d_max  seed  friction   # trailing comment
        a           'plate'  3e-05  6e-05  1     0.3

        b           =        =      =      2     *
        c           =        2e-05  =      =     =
        """)
    a, b, c = read_table(path)
    assert (a.line, b.line, c.line) == (3, 5, 6)
    assert b.values == {"scene": "plate", "d_min": 3e-05, "d_max": 6e-05, "seed": 2}
    assert b.params["friction"] == 0.4  # the schema default, as '*' asks
    assert c.values == {"scene": "plate", "d_min": 2e-05, "d_max": 6e-05, "seed": 2}
    assert c.params["friction"] == 0.4  # '=' repeats the '*' above, i.e. the default again


def test_threads_column_sets_the_row_threads(tmp_path):
    path = write(tmp_path, """
        description !THREADS seed
        a           2        1
        b           =        2
        """)
    assert [r.threads for r in read_table(path)] == [2, 2]


@pytest.mark.parametrize("table, expected", [
    ("description seed porosity\na 1 0.5\n",
     "line 1: unknown column porosity: allowed description, !THREADS, !OMP_NUM_THREADS and "
     "parameters"),
    ("description seed !SCRIPT\na 1 'x.py'\n", "line 1: special column !SCRIPT is not supported"),
    ("description seed!\na 1\n", "line 1: special column seed! is not supported"),
    ("seed friction\n1 0.3\n", "line 1: no description column"),
    ("description seed seed\na 1 2\n", "line 1: column seed appears twice"),
    ("description seed\na 1\nb 2\nc 1.5\n", "line 4, row 'c', column seed: seed=1.5: allowed int"),
    ("description friction\na 0.3\nb -0.1\n",
     "line 3, row 'b', column friction: friction=-0.1 -: allowed float in [0, 2]"),
    ("description scene\na 'pipe'\n",
     "line 2, row 'a', column scene: scene='pipe': allowed one of tube|plate"),
    ("description scene\na tube\n", "line 2, row 'a', column scene: tube is not a Python literal"),
    ("description d_min\na 3e-5*2\n", "line 2, row 'a', column d_min: 3e-5*2 is not a Python"),
    ("description d_min d_max\na 6e-05 3e-05\n", "line 2, row 'a': d_min=6e-05 m > d_max=3e-05 m"),
    ("description restitution beta\na 0.5 0.1\n", "line 2, row 'a': restitution and beta are both"),
    ("description !THREADS\na 0\n", "line 2, row 'a', column !THREADS: 0: allowed an integer >= 1"),
    ("description seed\na 1 2\n", "line 2: 3 cells for 2 columns"),
    ("description seed\na 1\na 2\n", "line 3: description 'a' repeats line 2"),
    ("description seed\n'a' 1\n", "line 2: description \"'a'\": allowed letters"),
    ("description seed\n../a 1\n", "line 2: description '../a': allowed letters"),
    ("description seed\n= 1\n", "line 2, column description: '=' repeats the row above, but this "
     "is the first row"),
    ("# only a comment\n", "empty table"),
    ("description seed\n", "the table has columns but no rows"),
])
def test_bad_table_is_refused_naming_line_row_and_column(tmp_path, table, expected):
    path = write(tmp_path, table)
    with pytest.raises(UserError) as info:
        read_table(path)
    message = str(info.value)
    assert expected in message
    assert "\n" not in message


def test_missing_table_is_a_one_line_error(tmp_path):
    with pytest.raises(UserError, match="cannot read table .*nothing.table"):
        read_table(str(tmp_path / "nothing.table"))


SHIPPED = sorted(glob.glob(os.path.join(REPO, "studies", "*.table")))


@pytest.mark.parametrize("table", SHIPPED, ids=os.path.basename)
def test_shipped_table_passes_the_checker_with_seeds_replicated(table):
    rows = read_table(table)
    settings = {}
    for row in rows:
        key = tuple(sorted((k, v) for k, v in row.params.items() if k != "seed"))
        settings.setdefault(key, set()).add(row.params["seed"])
    minimum = 1 if os.path.basename(table) == "demo.table" else 3
    assert min(len(seeds) for seeds in settings.values()) >= minimum


YADE_READER = """
import json, sys
from yade.utils import TableParamReader
rows = TableParamReader(sys.argv[1]).paramDict()
print('ROWS=' + json.dumps({str(k): v for k, v in rows.items()}))
"""


@pytest.mark.skipif(not SHIPPED, reason="no shipped tables yet")
def test_yade_batch_reads_the_shipped_tables_as_the_checker_does(tmp_path):
    """yade-batch's own reader (inside YADE) sees the same rows, lines and cell texts."""
    script = tmp_path / "read.py"
    script.write_text(YADE_READER)
    for table in SHIPPED:
        out = yadelaunch.run(script, [table], capture_output=True, text=True, timeout=120)
        line = [t for t in out.stdout.splitlines() if t.startswith("ROWS=")]
        assert line, out.stdout + out.stderr
        yade_rows = json.loads(line[0][5:])
        ours = read_table(table)
        assert sorted(int(k) for k in yade_rows) == [r.line for r in ours]
        for row in ours:
            theirs = yade_rows[str(row.line)]
            assert theirs["description"] == row.description
            for name, value in row.values.items():
                # readParamsFromTable evaluates the cell text in math's namespace
                assert eval(theirs[name], dict(math.__dict__)) == value, (table, row.line, name)


def test_table_with_a_utf8_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "bom.table"  # as Notepad and spreadsheets save UTF-8
    path.write_bytes(b"\xef\xbb\xbfdescription seed\na 1\n")
    (row,) = read_table(str(path))
    assert (row.description, row.values) == ("a", {"seed": 1})
