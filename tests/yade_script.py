"""Run a YADE script written by a test and read the JSON it writes (the tests' one way into
YADE's Python, which the project's Python never imports)."""

import json
from pathlib import Path

from core import yadelaunch

REPO = Path(__file__).resolve().parent.parent


def run_deposit_script(tmp, name, script, **values):
    """Write ``script`` (a %-template taking ``scripts`` and ``repo``, the paths to put on
    sys.path, and any ``values`` the test passes) to ``tmp``/``name``.py, run it in YADE with the
    output path as its argument, and return the JSON it wrote; fails the test with YADE's last
    output when it does not exit 0."""
    path, out = tmp / (name + ".py"), tmp / "out.json"
    path.write_text(script % dict(values, scripts=str(REPO / "yade_scripts"), repo=str(REPO)))
    done = yadelaunch.run(path, [out], capture_output=True, text=True, timeout=300, cwd=tmp)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return json.loads(out.read_text())
