"""One way to write the project's JSON files (scene.json and the records beside it).

Standard library only: the deposit scene inside YADE (yade_scripts/deposit.py) and the project's
Python (fouling.rundeposit, adding the run's CPU) both write scene.json through it, so the file
has one format; the benchmarks write their results through it too, in their own key order.
"""

import json
import os


def write_json(path, data, sort_keys=True):
    """Write ``data`` as JSON (indent 1, sorted keys unless ``sort_keys`` is false, final
    newline) to ``path`` through a temporary file and a rename, so a reader never sees half a
    file."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, sort_keys=sort_keys)
        f.write("\n")
    os.replace(tmp, path)
