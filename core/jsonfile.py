"""One way to write the project's files: through a temporary name and one rename, so a reader
never sees half a file (scene.json, result records, tables, pages; figures through
``analysis.plots.save_png``).

Standard library only: the deposit scene inside YADE (yade_scripts/deposit.py) and the project's
Python (core.rundeposit, adding the run's CPU) both write scene.json through it, so the file
has one format; the benchmarks write their results through it too, in their own key order.
"""

import contextlib
import json
import os
import secrets


@contextlib.contextmanager
def atomic_path(path):
    """A temporary name beside ``path`` to write to: renamed onto ``path`` when the block ends
    without an error, removed when it raises.

    The name is unique per process and call (pid and a random tag), so two writers of one file
    never share it; it ends in ``path``'s own extension, for writers that read the format from
    the name.
    """
    stem, ext = os.path.splitext(path)
    tmp = "%s.tmp-%d-%s%s" % (stem, os.getpid(), secrets.token_hex(4), ext)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text):
    """Write the string ``text`` to ``path`` atomically (``atomic_path``)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def write_json(path, data, sort_keys=True):
    """Write ``data`` as JSON (indent 1, sorted keys unless ``sort_keys`` is false, final
    newline) to ``path`` atomically (``atomic_path``)."""
    write_text(path, json.dumps(data, indent=1, sort_keys=sort_keys) + "\n")
