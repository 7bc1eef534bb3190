"""The YADE behaviour the active zone (yade_scripts/active_zone.py, freeze=true) is built on.

Two touching spheres on YADE 2023.02a, with the deposit's contact law: a non-dynamic sphere stays
put under a contact force, but YADE still computes the contact between two non-dynamic spheres,
and a contact erased between overlapping spheres is made again the next step; a sphere shrunk
to a point leaves the contact search but not the integrator's and collider's loops over bodies
(measured: each such body still costs 40-70 ns a step). So the active zone takes a resting grain out of
YADE altogether (erased, kept in core.store) rather than making it non-dynamic or shrinking it.
Once the collider has sorted with it shrunk, a radius given back stays out of the contact
search, even with the spheres overlapping, until the collider sorts again, which nothing
triggers while no body moves (setting its doSort alone does not either); so Scene.resort
(yade_scripts/scene.py) sets doSort and calls the collider at once. One YADE subprocess of a
few seconds.
"""

import json
import shutil

import pytest

from core import yadelaunch

# the shrink factor tried: small enough that no AABB of a point-sized sphere reaches a neighbour
SHRUNK_RADIUS_FRACTION = 1e-6

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")


SCRIPT = r"""
import json, sys
from yade import *
from yade.utils import sphere
BURIED_RADIUS_FRACTION = %(fraction)s
collider = InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=1e-6)
O.engines = [ForceResetter(), collider,
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_MindlinPhys()],
                             [Law2_ScGeom_MindlinPhys_Mindlin()]),
             NewtonIntegrator(damping=0.0)]
O.materials.append(FrictMat(young=1e9, density=2300))
r = 1e-5
a = O.bodies.append(sphere((0, 0, 0), r))
b = O.bodies.append(sphere((0, 0, 1.99 * r), r))
O.dt = 1e-10

def force():
    if not (O.interactions.has(a, b) and O.interactions[a, b].isReal):
        return 0.0
    return O.interactions[a, b].phys.normalForce.norm()

out = {}
O.bodies[a].dynamic = False
O.step(); O.step()
out["frozen_and_active"] = force()
out["frozen_moved_m"] = O.bodies[a].state.pos.norm()
O.bodies[b].dynamic = False
O.bodies[b].state.vel = (0, 0, 0)
O.step()
out["both_frozen"] = force()
O.interactions.erase(a, b)
O.step()
out["both_frozen_after_erase"] = force()
O.bodies[b].shape.radius = BURIED_RADIUS_FRACTION * r
O.step()
out["shrunk"] = force()
collider.doSort = True  # the collider sorts while a particle is buried, forgetting the pair
collider()
O.step()
out["shrunk_sorted"] = force()
O.bodies[b].shape.radius = r
for k in range(100):
    O.step()
out["restored_100_steps"] = force()
collider.doSort = True
O.step()
out["restored_do_sort_flag"] = force()
collider.doSort = True  # Scene.resort
collider()
O.step()
out["restored_resorted"] = force()
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("freezing")
    script, out = tmp / "contacts.py", tmp / "out.json"
    script.write_text(SCRIPT % {"fraction": repr(SHRUNK_RADIUS_FRACTION)})
    done = yadelaunch.run(script, [out], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return json.loads(out.read_text())


@pytest.mark.parametrize("case, computed", [("frozen_and_active", True), ("both_frozen", True),
                                            ("both_frozen_after_erase", True), ("shrunk", False),
                                            ("shrunk_sorted", False),
                                            ("restored_100_steps", False),
                                            ("restored_do_sort_flag", False),
                                            ("restored_resorted", True)])
def test_which_contacts_yade_computes_when_spheres_are_frozen_erased_or_shrunk(outcome, case,
                                                                             computed):
    assert (outcome[case] > 0.0) is computed


def test_a_frozen_sphere_does_not_move_under_a_contact_force(outcome):
    assert outcome["frozen_and_active"] > 0.0
    assert outcome["frozen_moved_m"] == 0.0
