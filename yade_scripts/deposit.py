"""Fly-ash deposit on a tube or a plate: Hertz-Mindlin DEM in YADE.

Particles of one material enter from a seeded feed spread uniformly over the inlet, fly without
gas along their parabola, hit the target (tube or plate) or the deposit, bounce, slide, roll and
come to rest or leave the domain. Contacts: Hertz normal force with viscous damping, Mindlin
tangential spring, Coulomb slip (yade_scripts/physics.py). No numerical damping.

The same script runs four ways:
    fouling deposit --scene tube --out DIR [--set NAME=VALUE ...]
    .venv/bin/python -m fouling.yadelaunch yade_scripts/deposit.py [--out DIR] [NAME=VALUE ...]
    yade -n -x yade_scripts/deposit.py [--out DIR] [NAME=VALUE ...]
    yade-batch studies/demo.table yade_scripts/deposit.py      (one row = one deposit)
The first two run it in YADE's Python with nothing listening (fouling/yadelaunch.py); the yade
launcher, and so yade-batch, opens YADE's console and info server on all interfaces.
It writes DIR/packing.csv (id,x,y,z,r; SI; %.17g), DIR/scene.json and DIR/deposit.vtk,
DIR/target.vtk, into a temporary directory renamed to DIR when complete.
Exit codes: 0 deposit complete and at rest; 2 bad parameters; 3 stopped at a time or feed limit
(files written, scene.json says complete=false and why); 4 numerically unstable (DIR then holds
what shows why, no packing: scene.json with complete=false, stop_reason=unstable and the
offending particles under "unstable", and last_state.csv, every particle at the failing check).
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
sys.path[:0] = [HERE, os.path.dirname(HERE)]

import math  # noqa: E402
import random  # noqa: E402
import shutil  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from yade import (O, Bo1_Facet_Aabb, Bo1_GridConnection_Aabb, Bo1_Sphere_Aabb,  # noqa: E402
                  ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator, utils)
from yade.config import version  # noqa: E402

import export  # noqa: E402
import feed  # noqa: E402
import physics  # noqa: E402
import targets  # noqa: E402
from fouling import schema, stability  # noqa: E402
from fouling.jsonfile import write_json  # noqa: E402

EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_UNSTABLE = 2, 3, 4
PROGRESS_EVERY_S = 15.0
# A contact overlap beyond this fraction of the sphere radius means the integration blew up
# (Hertz overlaps at 100 m/s and E/1000 stay below ~0.15 r).
UNSTABLE_OVERLAP = 0.3
# A particle faster than this many inlet speeds (plus what gravity adds over the domain) means
# the integration created energy (check_stable).
EJECT_FACTOR = 1.5
# Lean feed: the next particle enters once the kinetic energy has fallen below this fraction of
# one inlet particle's: the previous impact is over.
FEED_KE_FRACTION = 0.01
# A particle slower than this fraction of the inlet speed is at rest for the fast-forward test.
MOVING_FRACTION = 1e-3
# Chord sag of the parabola casts, of r_min: a particle enters ~0.4 sags before its contact
# (feed.parabola_first_hit, with its one refinement).
SAG_FRACTION = 0.01
# A free flier's velocity is off its parabola's by more than this fraction of the inlet speed
# only if something touched it (rounding over 1e6 steps: ~1e-10)
LANDED_SPEED_FRACTION = 1e-6
# Free particles tested at once by Deposit.within_reach (its memory: 24 bytes x this x n).
REACH_BLOCK = 256
# Second rest test: no centre moved more than REST_DISPLACEMENT * r_min over the last
# REST_WINDOW_CHUNKS checks. It catches deposits whose only motion is the undamped rolling
# spring of YADE's Mindlin law rocking a particle in place (amplitude ~1e-10 m), which the
# kinetic-energy test can take milliseconds of simulated time to pass.
REST_WINDOW_CHUNKS, REST_DISPLACEMENT = 50, 1e-3
# Longest free flight followed (s); a particle still flying after it has left for good.
MAX_FLIGHT_S = 10.0
# Freezing (lean and freeze): a particle at rest (slower than MOVING_FRACTION of the inlet speed)
# for FREEZE_REST_CHECKS checks in a row, and at least FREEZE_DEPTH_DMAX * d_max below the
# outermost particle of its column along the flow (columns d_max square), is made non-dynamic.
# The depth only chooses whom to freeze: a frozen particle any moving one touches is thawed.
FREEZE_REST_CHECKS, FREEZE_DEPTH_DMAX = 20, 3.0
# A frozen particle whose contacts are all with frozen particles or the target is buried: its
# radius shrunk to this fraction, so that YADE computes none of its contacts (YADE 2023.02a
# keeps computing contacts between non-dynamic bodies, and an erased contact between
# overlapping bodies is made again the next step: tests/test_benchmarks_freezing.py).
BURIED_RADIUS_FRACTION = 1e-6
# A buried particle gets its radius back before a check in which a dynamic particle could reach
# it: within this many times the distance the speed limit of check_stable allows in one check
# (the limit is tested only between checks, so a particle may briefly exceed it within one).
UNBURY_TRAVEL_FACTOR = 2.0


def smallest_gaps(centres, radii, others, other_radii):
    """Smallest surface gap (m) of each sphere ``centres`` (n, 3), ``radii`` (n,) to the spheres
    ``others`` (m, 3), ``other_radii`` (m,): shape (n,), negative for an overlap, inf if m = 0.
    Rows go in blocks of about 2^20 pairs, to bound the memory."""
    gaps = np.full(len(radii), np.inf)
    if len(other_radii) == 0:
        return gaps
    block = max(1, 2 ** 20 // len(other_radii))
    for start in range(0, len(radii), block):
        rows = slice(start, start + block)
        distance = np.linalg.norm(centres[rows, None, :] - others[None, :, :], axis=2)
        gaps[rows] = np.min(distance - other_radii[None, :], axis=1) - radii[rows]
    return gaps


class Unstable(Exception):
    """The integration left the physical regime (NaN, huge overlap, through the wall).

    ``body_ids``: the particles that show it (none when no particle does), which the failed
    run's scene.json describes."""

    def __init__(self, message, body_ids=()):
        super().__init__(message)
        self.body_ids = [int(i) for i in body_ids]


def crossed_plate(before, after, point, normal, in_plane, half_extents):
    """Bool array (n,): whether each centre's move from ``before`` to ``after`` ((n, 3), m)
    crossed the plate's plane inside its rectangle (``point``, ``normal``, ``in_plane`` (2, 3)
    and ``half_extents`` (2,) m, as ``Deposit.plate``): the sphere went through the plate.

    The plate has no thickness, so a centre past its plane got there either through the
    rectangle or round its rim, and only where the centre crossed the plane tells which: a
    centre below the plate and within its footprint may have gone round the rim and under it.
    The move is taken as straight: between two checks a centre moves at most ~1.5 r_min
    (check_steps, speed_limit), so one rolling round the rim turns less than half a turn
    about it, and the chord of such an arc crosses the plane on the arc's side of the rim.
    """
    s0, s1 = (before - point) @ normal, (after - point) @ normal
    crossed = (s0 > 0.0) != (s1 > 0.0)
    fraction = np.where(crossed, s0 / np.where(crossed, s0 - s1, 1.0), 0.0)
    at = before + fraction[:, None] * (after - before)
    return crossed & np.all(np.abs((at - point) @ in_plane.T) <= half_extents, axis=1)


def crossed_tube_wall(before, after, radius_m, x_range, sector_rad):
    """Bool array (n,): whether each centre's move from ``before`` to ``after`` ((n, 3), m)
    crossed the cylinder of radius ``radius_m`` about the x axis where a wall is built: x in
    ``x_range`` (m) and the angle (facetCylinder's, from -z towards +y) in ``sector_rad``
    (lo, hi), so not through an open tube end or the open back of a sector.

    The move is taken as straight, as in crossed_plate; the chord of an arc round the rim of an
    end or a sector edge crosses the cylinder on the arc's side of it.
    """
    q0, q1 = before[:, 1:], after[:, 1:]
    step = q1 - q0
    c0 = np.einsum("ij,ij->i", q0, q0) - radius_m ** 2
    c1 = np.einsum("ij,ij->i", q1, q1) - radius_m ** 2
    crossed = (c0 < 0.0) != (c1 < 0.0)
    a = np.where(crossed, np.einsum("ij,ij->i", step, step), 1.0)
    b = np.einsum("ij,ij->i", q0, step)
    root = np.sqrt(np.maximum(b * b - a * c0, 0.0))
    # |q0 + f step| = radius has one root in [0, 1]: the first one coming in, the second going out
    fraction = np.where(crossed, (-b + np.where(c0 < 0.0, root, -root)) / a, 0.0)
    at = before + fraction[:, None] * (after - before)
    lo, hi = sector_rad
    angle = np.arctan2(at[:, 1], -at[:, 2])
    in_sector = np.mod(angle - lo, 2.0 * math.pi) <= hi - lo
    return crossed & in_sector & (at[:, 0] >= x_range[0]) & (at[:, 0] <= x_range[1])


def inside_capsule(points, depth_m, radius_m, x_range):
    """Bool array (n,): whether each point (n, 3) m lies deeper than ``depth_m`` (n,) inside
    the capsule of radius ``radius_m`` round the x axis between ``x_range`` (the smooth
    cylinder with its round ends)."""
    axial = np.clip(points[:, 0], x_range[0], x_range[1])
    distance = np.hypot(np.hypot(points[:, 1], points[:, 2]), points[:, 0] - axial)
    return distance < radius_m - depth_m


def rows(vectors):
    """(n, 3) float array of n minieigen Vector3s. Read by index: tuple() iterates a Vector3 to
    its IndexError, 8x slower (1000 vectors: 10.4 ms against 1.2 ms, YADE 2023.02a, session 9);
    it was 17 % of a thick-plate run's CPU."""
    return np.array([(v[0], v[1], v[2]) for v in vectors], dtype=float).reshape(-1, 3)


def fail(message, code):
    print("deposit.py: error: %s" % message, flush=True)
    sys.exit(code)


def read_arguments(argv):
    """Output directory and parameter values from the command line, or the yade-batch table."""
    out, given = None, {}
    args = list(argv[1:])
    while args:
        arg = args.pop(0)
        if arg == "--out":
            if not args:
                raise schema.ParamError("--out needs a directory")
            out = args.pop(0)
        elif arg.startswith("--out="):
            out = arg[len("--out="):]
        else:
            name, value = schema.parse_assignment(arg)
            given[name] = value
    if utils.runningInBatch():
        utils.readParamsFromTable(noTableOk=True, unknownOk=False, **schema.defaults())
        from yade.params import table
        given.update({name: getattr(table, name) for name in schema.PARAMS})
        if out is None:
            stem = os.path.splitext(os.path.basename(os.environ["YADE_BATCH"].split(":")[0]))[0]
            out = os.path.join("runs", stem, O.tags["description"].strip("'\""))
    params = schema.resolve(given)
    stability.check_stability(params)
    if out is None:
        out = "deposit-%s-seed%d" % (params["scene"], params["seed"])
    return params, out


class Deposit:
    """One deposit run: the scene, the feed, the domain, the stop criteria."""

    def __init__(self, params):
        self.p = params
        self.rng = random.Random(params["seed"])
        self.r_min = 0.5 * params["d_min"]
        self.r_max = 0.5 * params["d_max"]
        self.ke_in = 0.5 * feed.mean_particle_mass(params) * params["inlet_speed"] ** 2
        self.counts = {"fed": 0, "inserted": 0, "skipped_missing": 0, "removed_rebound": 0,
                       "removed_missed": 0, "fast_forwarded": 0, "feed_waits": 0}
        self.born = {}  # body id -> iteration it entered at
        self.mass = {}  # body id -> mass (kg), kept for the kinetic-energy tests
        self.states = {}  # body id -> its State (live: YADE moves it), for positions
        self.radius = {}  # body id -> true radius (m), for positions
        self.last_centre = {}  # body id -> centre (3,) m at the last check or its entry
        self.rest_by = None  # which rest test ended the run
        self.ids = []  # sphere body ids in the domain, in insertion order
        self.frozen = set()  # body ids made non-dynamic by freeze_buried
        self.buried = set()  # frozen body ids whose radius is shrunk in the scene (true: radius)
        self.just_thawed = set()  # thawed after the last check: still where they were frozen
        self.rest_checks = {}  # body id -> consecutive checks it has been at rest
        self.freeze_counts = {"frozen": 0, "thawed": 0, "buried": 0, "unburied": 0,
                              "frozen_at_end": 0, "buried_at_end": 0}
        self.next_feed_time = 0.0
        self.last_insert_time = 0.0  # simulated time of the last particle inserted, s
        # feed_after_landing: the last particle fed while it has touched nothing, as (body id,
        # simulated time s, velocity (3,) m/s then): its free flight's reference
        self.first_flight = None
        self.build()

    # --- the scene -------------------------------------------------------------------------
    def build(self):
        p = self.p
        O.reset()
        self.particle_mat, self.target_mat = physics.make_materials(p)
        O.materials.append(self.particle_mat)
        O.materials.append(self.target_mat)
        self.inlet = feed.Inlet(p, self.far_distance())
        if p["scene"] == "tube":
            self.target, self.target_ids = targets.build_tube(
                p, self.target_mat, self.r_min, self.inlet.flow, sector_only=p["lean"])
        else:
            self.target, self.target_ids = targets.build_plate(
                p, self.target_mat, self.inlet.flow, self.inlet.cross)
        t = self.target
        # the plate as the flight casts take it: point, normal, in-plane axes, half extents
        self.plate = None if t["type"] == "tube" else (
            np.array(t["point"]), np.array(t["normal"]), np.array(t["in_plane_axes"]),
            np.asarray(t["half_extents"], dtype=float))
        # Upstream coordinates (along -flow, 0 at the target centre) of the domain's downstream
        # plane and of the target's front.
        if p["scene"] == "tube":
            self.low_s, self.target_front = 0.0, self.target["radius"]
        else:
            self.low_s, self.target_front = -p["d_max"], 0.0
        ig2, ip2, law2 = physics.contact_functors(p, self.particle_mat, self.target_mat)
        target_bound = (Bo1_GridConnection_Aabb() if self.target["surface"] == "cylinder"
                        else Bo1_Facet_Aabb())
        self.collider = InsertionSortCollider([Bo1_Sphere_Aabb(), target_bound],
                                              verletDist=0.2 * self.r_min)
        O.engines = [
            ForceResetter(),
            self.collider,
            InteractionLoop(ig2, ip2, law2),
            NewtonIntegrator(damping=0.0, gravity=tuple(self.inlet.gravity)),
        ]
        O.dt = physics.time_step(p, self.r_min)
        self.chunk_steps = physics.check_steps(p, self.r_min)

    def stream_solid_fraction(self):
        """Solid fraction of the particle stream the feed rate stands for: feed_rate x mean
        particle volume / (inlet area x inlet speed). Well above a few per cent the flow is not
        dilute: the straightforward scene's inlet plane cannot take particles that fast, and a
        deposit depends on the rate (measured: docs/performance.md section 1)."""
        p = self.p
        volume = feed.mean_particle_mass(p) / p["density"]
        return p["feed_rate"] * volume / (self.inlet.width * p["section_length"] * p["inlet_speed"])

    def far_distance(self):
        """Distance of the inlet plane upstream of the target centre (m): beyond the target and
        a generous estimate of the deposit's thickness (solid fraction 0.1 over half the inlet:
        sticky particles build open, dendritic deposits; measured 0.4 was too dense for a
        600-particle column on a 0.6 mm plate)."""
        p = self.p
        volume = p["n_particles"] * feed.mean_particle_mass(p) / p["density"]
        if p["scene"] == "tube":
            reach, width = 0.5 * p["tube_diameter"], 0.5 * p["tube_diameter"]
        else:
            reach, width = 0.0, p["plate_width"]
        thickness = volume / (0.1 * width * p["section_length"])
        return reach + thickness + 10.0 * p["d_max"]

    # --- feed --------------------------------------------------------------------------------
    def positions(self, start=0):
        """Centres (n, 3), velocities (n, 3), radii (n,) of the spheres in the domain (of
        ``self.ids[start:]``); a buried particle's true radius, not its shrunk one (the flight
        casts and overlap tests must see it: measured, a particle fast-forwarded past a shrunk
        one landed 1.4 radii inside it).

        Every check reads every particle, so the per-body work is kept small: each body's
        State is looked up once, at insertion (``self.states``), radii come from
        ``self.radius`` (a radius changes only while buried), and each minieigen vector is read
        by its three indices (``rows``)."""
        states = [self.states[i] for i in self.ids[start:]]
        pos = rows([s.pos for s in states])
        vel = rows([s.vel for s in states])
        rad = np.array([self.radius[i] for i in self.ids[start:]], dtype=float)
        return pos, vel, rad

    def chord_hit(self, centres, radii):
        """Function (point, unit direction, reach) -> distance to the first obstacle: the given
        spheres or the target."""
        t = self.target

        def hit(point, direction, reach):
            d = feed.ray_hit_spheres(point, direction, reach, centres, radii)
            if t["type"] == "tube":
                return min(d, feed.ray_hit_tube(point, direction, reach, t["radius"], t["x_range"]))
            return min(d, feed.ray_hit_plate(point, direction, reach, *self.plate))
        return hit

    def flight_time_left(self, pos, vel):
        """Time (s) until a free particle crosses the downstream plane of the domain, at most
        MAX_FLIGHT_S."""
        inlet = self.inlet
        c = float(inlet.upstream(pos[None, :])[0]) - self.low_s  # height above the plane
        b = -float(vel @ inlet.flow)                             # upstream speed
        a = 0.5 * float(inlet.gravity @ -inlet.flow)             # half upstream acceleration
        if a < 0.0:
            t = (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
        elif a == 0.0 and b < 0.0:
            t = -c / b
        else:  # nothing brings it back downstream
            t = math.inf
        return min(t, MAX_FLIGHT_S)

    def safe_flight_time(self, pos, vel, radius, centres, radii):
        """Time (s) the particle can fly freely on its parabola and stay clear of every obstacle;
        inf if it leaves the domain without touching anything."""
        front = self.target_front
        if len(radii):
            front = max(front, float(np.max(self.inlet.upstream(centres) + radii)))
        return feed.parabola_first_hit(
            np.asarray(pos, dtype=float), np.asarray(vel, dtype=float), self.inlet.gravity, radius,
            self.chord_hit(centres, radii), front, -self.inlet.flow,
            self.flight_time_left(np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)),
            sag_m=SAG_FRACTION * self.r_min)

    def within_reach(self, idx, pos, rad):
        """Bool array (len(idx),): whether each particle ``idx`` (indices into ``pos``, (n, 3) m,
        and ``rad``, (n,) m) lies within a flight cast's widened reach (its radius plus twice
        the sag) of the target or of another particle where it is now; for such a particle
        ``safe_flight_time`` is 0. One vectorised test for a check's free particles: a particle
        chattering on a wall, out of contact at the check, is the common case (measured: such
        casts were 37 % of the CPU of a 100-particle plate run without adhesion)."""
        if len(idx) == 0:
            return np.zeros(0, dtype=bool)
        points = pos[idx]
        reach = rad[idx] + 2.0 * SAG_FRACTION * self.r_min
        t = self.target
        if t["type"] == "tube":
            near = feed.within_widened_tube(points, reach, t["radius"], t["x_range"])
        else:
            near = feed.within_widened_plate(points, reach, *self.plate)
        for start in range(0, len(idx), REACH_BLOCK):  # blocks bound the memory: (block, n, 3)
            rows = slice(start, start + REACH_BLOCK)
            w = points[rows, None, :] - pos[None, :, :]
            gap2 = np.einsum("ijk,ijk->ij", w, w)
            gap2[np.arange(len(gap2)), idx[rows]] = np.inf  # not itself
            near[rows] |= np.any(gap2 < (rad[None, :] + reach[rows, None]) ** 2, axis=1)
        return near

    def add_sphere(self, pos, vel, radius, ang_vel=(0.0, 0.0, 0.0)):
        body = utils.sphere(tuple(pos), radius, material=self.particle_mat)
        body.state.vel = tuple(vel)
        body.state.angVel = tuple(ang_vel)
        self.ids.append(O.bodies.append(body))
        self.born[self.ids[-1]] = O.iter
        self.mass[self.ids[-1]] = body.state.mass
        self.states[self.ids[-1]] = body.state
        self.radius[self.ids[-1]] = radius
        self.last_centre[self.ids[-1]] = np.array(pos, dtype=float)

    def feed(self, centres, radii, quiet):
        """Insert the particles due now, as long as fewer than n_particles are present.

        Straightforward scene: at the feed rate, on the inlet plane. Lean: one particle as soon
        as the previous impacts have died out (``quiet``) or the feed interval has passed, placed
        on its exact parabola just before its first possible contact (impacts of a dilute flow
        are isolated, so their order, not their timing, is what the deposit remembers); with
        ``feed_after_landing``, not before the last one fed has touched something or left
        (``first_flight``, see ``has_touched``).
        """
        p, inlet = self.p, self.inlet
        due = O.time >= self.next_feed_time or (p["lean"] and quiet)
        if due and self.first_flight is not None:
            self.counts["feed_waits"] += 1
            return
        while due and len(self.ids) < p["n_particles"]:
            state = self.rng.getstate()
            radius = 0.5 * feed.sample_diameters(self.rng, p, 1)[0]
            p0 = inlet.start_point(self.rng)
            v0 = inlet.speed * inlet.flow
            t = 0.0
            if p["lean"]:
                t = self.safe_flight_time(p0, v0, radius, centres, radii)
                if t == math.inf:  # flies past everything: never integrated
                    self.counts["fed"] += 1
                    self.counts["skipped_missing"] += 1
                    continue
                if t == 0.0:
                    raise Unstable("the deposit has grown up to the inlet plane "
                                   "(%.3g m upstream of the target)" % inlet.far_distance)
            pos, vel = inlet.state_at(p0, t)
            if feed.overlaps(pos, radius, centres, radii):
                self.rng.setstate(state)  # the same particle tries again after the next chunk
                return
            self.add_sphere(pos, vel, radius)
            centres = np.vstack([centres, pos])
            radii = np.append(radii, radius)
            self.counts["fed"] += 1
            self.counts["inserted"] += 1
            self.last_insert_time = O.time
            if p["lean"]:
                self.next_feed_time = O.time + 1.0 / p["feed_rate"]
                if p["feed_after_landing"]:
                    self.first_flight = (self.ids[-1], O.time, np.asarray(vel, dtype=float))
                return
            self.next_feed_time += 1.0 / p["feed_rate"]
            due = O.time >= self.next_feed_time

    # --- domain ------------------------------------------------------------------------------
    def remove(self, k, velocity):
        """Erase particle ``k`` (index into ids), counted as a rebound if ``velocity`` (3,)
        points upstream, else as a miss."""
        if self.first_flight is not None and self.ids[k] == self.first_flight[0]:
            self.first_flight = None
        O.bodies.erase(self.ids[k])
        rebound = -float(velocity @ self.inlet.flow) > 0.0
        self.counts["removed_rebound" if rebound else "removed_missed"] += 1

    def outside(self, points):
        """Bool mask of the points (n, 3) outside the domain (see update_domain)."""
        inlet = self.inlet
        cross = np.abs(points @ inlet.cross)
        return (inlet.upstream(points) < self.low_s) | (cross > 0.5 * inlet.width + inlet.margin) | \
            (points[:, 0] < -inlet.margin) | (points[:, 0] > inlet.length + inlet.margin)

    def update_domain(self, pos, vel, rad):
        """Remove free particles that left the domain; with ``lean``, move every other free
        particle along its parabola to just before its next possible contact.

        The domain: downstream up to the plane through the tube's axis (the plate's face), across
        the flow the inlet's width and along x the section, each widened by d_max; upstream it is
        open (gravity brings a rebounding particle back unless it drifts out sideways).
        Returns the arrays of the particles kept.
        """
        if len(self.ids) == 0:
            return pos, vel, rad
        inlet = self.inlet
        outside = self.outside(pos)
        moving = np.einsum("ij,ij->i", vel, vel) > (MOVING_FRACTION * inlet.speed) ** 2
        keep = np.ones(len(self.ids), dtype=bool)
        # where each particle will be after this update, and which are still there: a particle
        # moved along its parabola is an obstacle at its new place for the next one's cast
        # (measured: two particles of a stream moved against each other's old places landed
        # 20 um into each other, and the contact threw them off at 700 m/s)
        placed, alive = pos.copy(), np.ones(len(self.ids), dtype=bool)
        moved = []
        # real contacts per body id, counted in one C++ loop instead of walking each body's
        # interactions from Python; a body erased below had none, so the others' counts hold
        contacts = utils.numIntrsOfEachBody()
        if self.first_flight is not None and self.has_touched(self.first_flight, vel, contacts):
            self.first_flight = None
        young = O.iter - 2 * self.chunk_steps
        free = [k for k in np.flatnonzero(outside | (moving if self.p["lean"] else False))
                if not contacts[self.ids[k]] and self.born[self.ids[k]] <= young]
        # which free particles lie within a flight cast's reach of something, all in one go:
        # their safe flight is 0 (nothing to do) while no particle has been moved or removed
        near = self.within_reach(np.array(free, dtype=int), pos, rad)
        changed = False
        for k, near_k in zip(free, near):
            if outside[k]:
                self.remove(k, vel[k])
                keep[k] = alive[k] = False
                changed = True
                continue
            if near_k and not changed:
                continue
            others = alive.copy()
            others[k] = False
            t = self.safe_flight_time(pos[k], vel[k], rad[k], placed[others], rad[others])
            if t == math.inf:
                self.remove(k, vel[k])
                keep[k] = alive[k] = False
                changed = True
            elif t > 2.0 * self.chunk_steps * O.dt:
                new_pos = pos[k] + vel[k] * t + 0.5 * inlet.gravity * t * t
                if feed.overlaps(new_pos, rad[k], placed[others], rad[others]):
                    continue
                placed[k] = new_pos
                new_vel = vel[k] + inlet.gravity * t
                ang_vel = O.bodies[self.ids[k]].state.angVel
                O.bodies.erase(self.ids[k])
                keep[k] = False
                moved.append((new_pos, new_vel, rad[k], ang_vel, self.ids[k]))
                self.counts["fast_forwarded"] += 1
                changed = True
        for group in self.free_clusters(moving, keep, contacts):
            self.fly_cluster(group, pos, vel, rad, keep, placed, alive)
        if not keep.all():
            self.ids = [i for i, k in zip(self.ids, keep) if k]
            pos, vel, rad = pos[keep], vel[keep], rad[keep]
        for new_pos, new_vel, radius, ang_vel, old_id in moved:
            self.add_sphere(new_pos, new_vel, radius, ang_vel)
            if self.first_flight is not None and old_id == self.first_flight[0]:
                self.first_flight = (self.ids[-1], O.time, new_vel)  # the same flight, a new body
            pos, vel = np.vstack([pos, new_pos]), np.vstack([vel, new_vel])
            rad = np.append(rad, radius)
        return pos, vel, rad

    def has_touched(self, flight, vel, contacts):
        """Whether the particle of ``flight`` (body id, time s, velocity (3,) m/s then) has
        touched something since: it is in contact now, or its velocity (``vel``, (n, 3) m/s, in
        ``self.ids`` order) is off its free parabola's (a rebound can begin and end between two
        checks, unseen by the contact count; free flight changes the velocity by gravity alone,
        exactly up to rounding)."""
        body_id, t_ref, v_ref = flight
        if contacts[body_id]:
            return True
        free = v_ref + self.inlet.gravity * (O.time - t_ref)
        k = self.ids.index(body_id)
        return float(np.linalg.norm(vel[k] - free)) > LANDED_SPEED_FRACTION * self.inlet.speed

    def free_clusters(self, moving, keep, contacts):
        """Groups of two or more moving particles (indices into ``self.ids``) that touch only
        each other: clusters that rebounded and fly, which the single-particle rules above never
        see because their particles are in contact. ``contacts``: real contacts per body id
        (``utils.numIntrsOfEachBody``); a particle with none is no cluster's member."""
        index = {i: k for k, i in enumerate(self.ids)}
        seen, clusters = set(), []
        for start in np.flatnonzero(moving & keep):
            if start in seen or not contacts[self.ids[start]]:
                continue
            seen.add(start)
            group, stack, attached = [], [start], False
            while stack:
                k = stack.pop()
                group.append(k)
                attached |= O.iter - self.born[self.ids[k]] < 2 * self.chunk_steps
                for contact in O.bodies[self.ids[k]].intrs():
                    if not contact.isReal:
                        continue
                    other = index.get(contact.id2 if contact.id1 == self.ids[k] else contact.id1)
                    if other is None or not moving[other]:  # the target, or a resting particle
                        attached = True
                    elif other not in seen:
                        seen.add(other)
                        stack.append(other)
            if not attached and len(group) > 1:
                clusters.append(group)
        return clusters

    def fly_cluster(self, group, pos, vel, rad, keep, placed, alive):
        """Remove a free cluster that left the domain or will touch nothing again; with ``lean``,
        move it rigidly along its centre of mass's parabola to just before its bounding sphere
        can touch anything (its spin is not advanced over the jump: the one approximation of the
        lean scene, for the rare rebounding cluster). The obstacles are the particles still
        there (``alive``) at their places after this update (``placed``)."""
        masses = np.array([self.mass[self.ids[k]] for k in group])
        centre = masses @ pos[group] / masses.sum()
        velocity = masses @ vel[group] / masses.sum()
        bound = float(np.max(np.linalg.norm(pos[group] - centre, axis=1) + rad[group]))
        others = alive.copy()
        others[group] = False
        t = 0.0
        leaves = bool(self.outside(centre[None, :])[0])
        # the parabola cast assumes its sphere starts clear of everything: a bounding sphere
        # that already overlaps a neighbour or the target is integrated as it is
        if not leaves and (feed.overlaps(centre, bound, placed[others], rad[others])
                           or self.target_clearance(centre) < bound):
            return
        if not leaves and self.p["lean"]:
            t = self.safe_flight_time(centre, velocity, bound, placed[others], rad[others])
            leaves = t == math.inf
        if leaves:
            for k in group:
                self.remove(k, velocity)
                keep[k] = alive[k] = False
        elif t > 2.0 * self.chunk_steps * O.dt:
            shift = velocity * t + 0.5 * self.inlet.gravity * t * t
            for k in group:
                state = O.bodies[self.ids[k]].state
                state.pos = tuple(pos[k] + shift)
                state.vel = tuple(vel[k] + self.inlet.gravity * t)
                pos[k], vel[k] = pos[k] + shift, vel[k] + self.inlet.gravity * t
                placed[k] = pos[k]
            self.counts["fast_forwarded"] += len(group)

    def target_clearance(self, point):
        """Distance (m) of ``point`` (3,) from the target's surface: the tube's cylinder or the
        plate's plane (edges ignored, so never more than the true clearance)."""
        t = self.target
        if t["type"] == "tube":
            return float(np.hypot(point[1], point[2])) - t["radius"]
        plate_point, normal = self.plate[:2]
        return float((point - plate_point) @ normal)

    def speed_limit(self):
        """Fastest a particle may move (m/s) before check_stable calls the run unstable."""
        return EJECT_FACTOR * self.p["inlet_speed"] + math.sqrt(
            2.0 * self.p["gravity"] * self.inlet.far_distance)

    def check_stable(self, pos, rad, vel, before):
        """Raise Unstable if the state at this check is unphysical: a position not finite, a
        particle faster than speed_limit, or one whose centre went through the target's wall
        since the last check. ``pos``, ``vel``, ``rad``: (n, 3) m, (n, 3) m/s, (n,) m in
        ``self.ids`` order; ``before``: (n, 3) m, each centre at the last check (or where it
        entered)."""
        bad = ~np.all(np.isfinite(pos), axis=1)
        if np.any(bad):
            raise Unstable("a particle position became NaN/inf at t=%.4g s" % O.time,
                           np.asarray(self.ids)[bad])
        # Without gas nothing accelerates a particle beyond its inlet speed but gravity (and the
        # adhesive well, whose depth F_ad delta is ~1 % of the inlet energy): a particle far
        # faster than that means the integration created energy.
        speed2 = np.einsum("ij,ij->i", vel, vel)
        fastest = float(np.sqrt(np.max(speed2))) if len(vel) else 0.0
        limit = self.speed_limit()
        if fastest > limit:
            raise Unstable("a particle reached %.3g m/s at t=%.4g s, beyond the %.3g m/s the "
                           "inlet speed and gravity allow: the integration created energy"
                           % (fastest, O.time, limit), [self.ids[int(np.argmax(speed2))]])
        t = self.target
        if t["type"] == "plate":
            through = crossed_plate(before, pos, *self.plate)
        elif t["surface"] == "cylinder":
            # a closed solid: a sphere wholly inside it came through its surface
            through = inside_capsule(pos, rad, t["radius"], t["x_range"])
        else:
            # the facets' own circle (their planes' distance from the axis; two facets make a
            # segment) and where they are built: a centre that came in through an open end or
            # the open back of a lean sector crossed that circle elsewhere, or not at all
            half_angle = (t["sector_rad"][1] - t["sector_rad"][0]) / t["facets"]
            through = crossed_tube_wall(before, pos, t["radius"] * math.cos(half_angle),
                                        t["x_range"], t["sector_rad"])
        if np.any(through):
            raise Unstable("%d particle(s) passed through the target wall at t=%.4g s"
                           % (int(through.sum()), O.time), np.asarray(self.ids)[through])

    # --- freezing ----------------------------------------------------------------------------
    def unbury_travel(self):
        """Gap (m) a dynamic particle may close in the next check: UNBURY_TRAVEL_FACTOR times
        the speed limit of check_stable times the check's duration."""
        return UNBURY_TRAVEL_FACTOR * self.speed_limit() * self.chunk_steps * O.dt

    def freeze_buried(self, pos, vel, rad):
        """Thaw what a moving particle touches, then freeze and bury resting deep particles.

        Impacts come along the flow, so a particle deep in its column is mostly reached only
        through the particles above it. Resting and deep, it is frozen (non-dynamic, at rest);
        frozen, touching only frozen particles or the target, and farther than a check's travel
        (unbury_travel) from every dynamic particle, it is buried (radius shrunk, so its
        contacts vanish and cost nothing). A frozen particle touched by a moving one is thawed;
        unbury_reachable gives a buried one its radius back before any check that could bring
        a dynamic particle to it (the collider then makes its contacts again; each starts with
        no tangential force: in a resting deposit that force holds only the particles' weight,
        ~1e-5 of the adhesive pull-off force). ``pos``, ``vel``, ``rad``: (n, 3), (n, 3), (n,)
        arrays in ``self.ids`` order (m, m/s, m; true radii, as positions gives them).
        """
        moving = np.einsum("ij,ij->i", vel, vel) > (MOVING_FRACTION * self.inlet.speed) ** 2
        thaw = set()
        for k in np.flatnonzero(moving):
            for contact in O.bodies[self.ids[k]].intrs():
                other = contact.id2 if contact.id1 == self.ids[k] else contact.id1
                if contact.isReal and other in self.frozen and other not in self.buried:
                    thaw.add(other)
        for i in thaw:
            self.set_frozen(i, False)
        self.just_thawed = thaw
        for k, i in enumerate(self.ids):
            self.rest_checks[i] = 0 if moving[k] else self.rest_checks.get(i, 0) + 1
        candidates = [k for k, i in enumerate(self.ids) if i not in self.frozen
                      and self.rest_checks[i] >= FREEZE_REST_CHECKS]
        if candidates:
            cell = self.p["d_max"]
            lateral = np.column_stack([pos[:, 0], pos @ self.inlet.cross])
            column = np.floor((lateral - lateral.min(axis=0)) / cell).astype(int)
            top = np.full(column.max(axis=0) + 1, -np.inf)
            np.maximum.at(top, (column[:, 0], column[:, 1]), self.inlet.upstream(pos))
            s = self.inlet.upstream(pos[candidates])
            deep = s + FREEZE_DEPTH_DMAX * cell <= top[column[candidates, 0],
                                                       column[candidates, 1]]
            for k in np.asarray(candidates)[deep]:
                self.set_frozen(self.ids[k], True)
        index = {i: k for k, i in enumerate(self.ids)}
        spheres = set(self.ids)
        # update_domain removes a particle outside the domain once it touches nothing, which a
        # buried one does not: a particle resting past the domain's planes stays unburied
        outside = self.outside(pos)
        ready = []
        for i in self.frozen.difference(self.buried):
            others = [c.id2 if c.id1 == i else c.id1 for c in O.bodies[i].intrs() if c.isReal]
            # a particle with no contact yet (just given its radius back) waits for them
            if others and not outside[index[i]] and \
                    all(j in self.frozen or j not in spheres for j in others):
                ready.append(index[i])
        if not ready:
            return
        dynamic = [k for k, i in enumerate(self.ids) if i not in self.frozen]
        gaps = smallest_gaps(pos[ready], rad[ready], pos[dynamic], rad[dynamic])
        for k in np.asarray(ready)[gaps >= self.unbury_travel()]:
            i = self.ids[k]
            self.buried.add(i)
            O.bodies[i].shape.radius = self.radius[i] * BURIED_RADIUS_FRACTION
            self.freeze_counts["buried"] += 1

    def unbury_reachable(self, pos, rad):
        """Before a check: give their radius back to the buried particles that a dynamic
        particle could reach during it (gap below unbury_travel), and make the collider see
        them at once (resort). ``pos`` (n, 3), ``rad`` (n,): every centre and true radius in
        ``self.ids`` order (m).

        Raises Unstable if one already overlaps a dynamic particle other than a neighbour
        thawed after the last check (which has not moved since both were frozen, resting in
        contact): nothing may reach a buried particle unseen (it has no contacts, so a particle
        inside it feels nothing until its radius comes back, and then a force that can throw
        both off: measured, 1500 m/s from 1.4 radii of overlap).
        """
        index = {i: k for k, i in enumerate(self.ids)}
        ids = list(self.buried)
        at = [index[i] for i in ids]
        dynamic = [k for k, i in enumerate(self.ids) if i not in self.frozen]
        moved = [k for k in dynamic if self.ids[k] not in self.just_thawed]
        thawed = [k for k in dynamic if self.ids[k] in self.just_thawed]
        # each dynamic particle's distances computed once: the moved ones for the overlap test,
        # both kinds for the reach
        inside = smallest_gaps(pos[at], rad[at], pos[moved], rad[moved])
        gaps = np.minimum(inside, smallest_gaps(pos[at], rad[at], pos[thawed], rad[thawed]))
        near = np.flatnonzero(gaps < self.unbury_travel())
        if inside.size and inside.min() < 0.0:
            k = int(np.argmin(inside))
            raise Unstable("buried particle %d overlaps a moving one by %.3g of its radius at "
                           "t=%.4g s: a particle reached it unseen"
                           % (ids[k], -inside[k] / rad[at[k]], O.time), [ids[k]])
        for k in near:
            O.bodies[ids[k]].shape.radius = self.radius[ids[k]]
            self.buried.discard(ids[k])
            self.freeze_counts["unburied"] += 1
        if len(near):
            self.resort()

    def resort(self):
        """Make the collider sort from scratch now. It runs only when a body has moved beyond
        its Verlet distance or the body count changed, so without this a radius given back
        stays out of the contact search, possibly for many checks in a resting deposit
        (tests/test_benchmarks_freezing.py)."""
        self.collider.doSort = True
        self.collider()

    def set_frozen(self, body_id, frozen):
        """Freeze (non-dynamic, at rest) or thaw a body (dynamic again, its radius back)."""
        body = O.bodies[body_id]
        body.dynamic = not frozen
        self.rest_checks[body_id] = 0
        if frozen:
            body.state.vel = body.state.angVel = (0.0, 0.0, 0.0)
            self.frozen.add(body_id)
        else:
            self.frozen.discard(body_id)
            if body_id in self.buried:
                body.shape.radius = self.radius[body_id]
                self.buried.discard(body_id)
        self.freeze_counts["frozen" if frozen else "thawed"] += 1

    def thaw_all(self):
        """Thaw every frozen particle, give the buried ones their radius back, and run one step
        in which the collider, made to sort (resort), makes their contacts again (the contact
        statistics count them)."""
        self.freeze_counts["frozen_at_end"] = len(self.frozen)
        self.freeze_counts["buried_at_end"] = len(self.buried)
        for i in list(self.frozen):
            self.set_frozen(i, False)
        self.resort()
        O.step()

    # --- contacts ----------------------------------------------------------------------------
    def contact_statistics(self):
        """Mean coordination number (sphere-sphere contacts only), wall contacts, and the largest
        overlap as a fraction of the smaller sphere radius; and the body ids of the spheres in
        that deepest contact (empty without contacts)."""
        sphere_ids = set(self.ids)
        pair_contacts, wall_contacts, worst, deepest = 0, 0, 0.0, []
        for i in O.interactions:
            if not i.isReal:
                continue
            a, b = i.id1 in sphere_ids, i.id2 in sphere_ids
            r = min(O.bodies[j].shape.radius for j in (i.id1, i.id2) if j in sphere_ids)
            if i.geom.penetrationDepth / r > worst:
                worst = i.geom.penetrationDepth / r
                deepest = [j for j in (i.id1, i.id2) if j in sphere_ids]
            if a and b:
                pair_contacts += 1
            else:
                wall_contacts += 1
        n = max(1, len(self.ids))
        return {"coordination_number": 2.0 * pair_contacts / n, "sphere_contacts": pair_contacts,
                "wall_contacts": wall_contacts, "max_overlap_over_radius": worst}, deepest

    def translational_energy(self, vel):
        """Kinetic energy of the particles' centres (J). The rest criterion uses it: the rolling
        spring of YADE's Mindlin law has no damping, so a resting particle keeps a tiny rotational
        oscillation (amplitude ~ cap / krot, 1e-5 rad) that moves no centre."""
        masses = np.array([self.mass[i] for i in self.ids])
        return 0.5 * float(np.sum(masses * np.einsum("ij,ij->i", vel, vel))) if len(masses) else 0.0

    # --- the run -----------------------------------------------------------------------------
    def run(self):
        p = self.p
        self.started = start = last_print = time.time()
        pos, vel, rad = self.positions()
        stop, chunk, snapshot = None, 0, None
        kinetic = self.translational_energy(vel)
        while stop is None:
            self.feed(pos, rad, quiet=kinetic < FEED_KE_FRACTION * self.ke_in)
            if self.buried:  # pos, rad: the state since the last check, and the particles fed
                fed, _, fed_rad = self.positions(start=len(rad))
                self.unbury_reachable(np.vstack([pos, fed]), np.append(rad, fed_rad))
            fresh = [i for i in self.ids if O.iter - self.born[i] < physics.FRESH_CHECKS * self.chunk_steps]
            physics.run_check(p, self.chunk_steps, fresh)
            pos, vel, rad = self.positions()
            before = np.array([self.last_centre[i] for i in self.ids]).reshape(-1, 3)
            self.check_stable(pos, rad, vel, before)
            pos, vel, rad = self.update_domain(pos, vel, rad)
            # where the next check's moves start: a jump along a parabola (update_domain) is
            # cast against the target, not checked as a move
            self.last_centre = dict(zip(self.ids, pos))
            if p["lean"] and p["freeze"]:
                self.freeze_buried(pos, vel, rad)
            chunk += 1
            kinetic = self.translational_energy(vel)
            if len(self.ids) >= p["n_particles"] and \
                    kinetic < p["rest_ke_fraction"] * self.ke_in * len(self.ids):
                stop, self.rest_by = "rest", "kinetic_energy"
            elif len(self.ids) >= p["n_particles"] and chunk % REST_WINDOW_CHUNKS == 0:
                if snapshot is not None and snapshot[0] == self.ids and \
                        np.max(np.linalg.norm(pos - snapshot[1], axis=1)) < \
                        REST_DISPLACEMENT * self.r_min:
                    stop, self.rest_by = "rest", "displacement"
                snapshot = (list(self.ids), pos.copy())
            elif self.counts["fed"] >= p["max_feed_factor"] * p["n_particles"]:
                stop = "feed_limit"
            elif O.time >= p["max_sim_time"]:
                stop = "sim_time_limit"
            elif time.time() - start >= p["max_wall_time"]:
                stop = "wall_time_limit"
            now = time.time()
            if now - last_print >= PROGRESS_EVERY_S:
                last_print = now
                self.progress(now - start, kinetic)
        if self.frozen:
            self.thaw_all()
        stats, deepest = self.contact_statistics()
        if stats["max_overlap_over_radius"] > UNSTABLE_OVERLAP:
            raise Unstable("largest overlap %.3g of a radius" % stats["max_overlap_over_radius"],
                           deepest)
        return stop, time.time() - start, stats

    def progress(self, wall, kinetic):
        done = len(self.ids)
        if done >= self.p["n_particles"]:  # settling: how far the rest test is
            bound = self.p["rest_ke_fraction"] * self.ke_in * done
            state = "settling, kinetic energy %.2g x the rest bound" % (kinetic / bound)
        else:
            rate = done / wall if wall > 0 else 0.0
            eta = (self.p["n_particles"] - done) / rate if rate > 0 else float("nan")
            state = "ETA %.0f s to feed" % eta
        print("[deposit] %d/%d in the domain  fed %d  t_sim %.4g s  wall %.0f s  %s"
              % (done, self.p["n_particles"], self.counts["fed"], O.time, wall, state), flush=True)

    # --- output ------------------------------------------------------------------------------
    def write(self, out, stop, wall, stats):
        """Write the deposit (packing.csv, the VTK views, scene.json) to ``out``."""
        spheres = []
        for i in self.ids:
            b = O.bodies[i]
            x, y, z = b.state.pos
            spheres.append((x, y, z, b.shape.radius))

        def files(folder):
            export.write_packing_csv(os.path.join(folder, "packing.csv"), spheres)
            if self.p["vtk"]:
                export.write_spheres_vtk(os.path.join(folder, "deposit.vtk"), spheres)
                triangles = targets.surface_triangles(self.target, self.target_ids)
                export.write_facets_vtk(os.path.join(folder, "target.vtk"), triangles)
        publish(out, self.scene_record(stop, wall, stats, len(spheres)), files)

    def write_failed(self, out, exc, wall):
        """Write what shows why the run stopped as unstable (``exc``, an Unstable) to ``out``:
        last_state.csv (every particle now, see export.write_state_csv) and scene.json with
        ``complete`` false, ``stop_reason`` "unstable" and ``unstable`` (the message, the time
        and the offending particles' body ids, centres, velocities and radii). No packing.csv:
        the folder is not a deposit."""
        pos, vel, rad = self.positions()
        scene = self.scene_record("unstable", wall, self.contact_statistics()[0], len(self.ids))
        index = {i: k for k, i in enumerate(self.ids)}
        scene["unstable"] = {
            "message": str(exc), "time_s": O.time,
            "particles": [{"id": i, "position_m": pos[index[i]].tolist(),
                           "velocity_m_s": vel[index[i]].tolist(),
                           "radius_m": float(rad[index[i]])}
                          for i in exc.body_ids if i in index]}
        publish(out, scene, lambda folder: export.write_state_csv(
            os.path.join(folder, "last_state.csv"), self.ids, pos, vel, rad))

    def scene_record(self, stop, wall, stats, deposited):
        """scene.json's content: the run's parameters, target, counts and state (``stop``: why
        it stopped; ``wall``: s; ``stats``: contact_statistics; ``deposited``: spheres kept)."""
        p = self.p
        counts = dict(self.counts, deposited=deposited)
        return {
            "complete": stop == "rest",
            "stop_reason": stop,
            "rest_by": self.rest_by,
            "params": p,
            "seed": p["seed"],
            "target": self.target,
            "counts": counts,
            "capture_efficiency": deposited / counts["fed"] if counts["fed"] else 0.0,
            "dt": O.dt,
            "steps": O.iter,
            "sim_time_s": O.time,
            "wall_time_s": wall,
            "yade_version": version,
            "model_beta": physics.model_beta(p),
            "yade_betan": physics.yade_betan(p),
            "inlet": {"far_distance_m": self.inlet.far_distance, "width_m": self.inlet.width,
                      "flow_dir": list(self.inlet.flow), "speed_m_s": p["inlet_speed"],
                      "solid_fraction": self.stream_solid_fraction(),
                      "inserted_per_s": (self.counts["inserted"] / self.last_insert_time
                                         if self.last_insert_time > 0.0 else None)},
            "contacts": stats,
            "freezing": dict(self.freeze_counts, depth_m=FREEZE_DEPTH_DMAX * p["d_max"],
                             rest_checks=FREEZE_REST_CHECKS),
            "ke_in_J": self.ke_in,
            "kinetic_energy_J": utils.kineticEnergy(),
            "translational_kinetic_energy_J": self.translational_energy(self.positions()[1]),
            "coordinates": "x tube axis, z up, gravity -z; SI units",
        }

def publish(out, scene, write_files):
    """Make the run's folder ``out``: ``write_files(folder)`` and ``scene`` (as scene.json) go
    into ``out``.partial, renamed to ``out`` once complete, so a reader sees all of it or none."""
    partial = out.rstrip("/") + ".partial"
    if os.path.exists(partial):
        shutil.rmtree(partial)
    os.makedirs(partial)
    write_files(partial)
    write_json(os.path.join(partial, "scene.json"), scene)
    if os.path.isdir(out) and not os.listdir(out):
        os.rmdir(out)
    os.replace(partial, out)


def main():
    try:
        params, out = read_arguments(sys.argv)
    except schema.ParamError as exc:
        fail(str(exc), EXIT_BAD_INPUT)
    if os.path.exists(out) and (not os.path.isdir(out) or os.listdir(out)):
        fail("output directory %s exists and is not empty" % out, EXIT_BAD_INPUT)
    deposit = Deposit(params)
    print("[deposit] scene=%s n_particles=%d seed=%d dt=%.4g s, %d steps per check"
          % (params["scene"], params["n_particles"], params["seed"], O.dt, deposit.chunk_steps),
          flush=True)
    try:
        stop, wall, stats = deposit.run()
    except Unstable as exc:
        deposit.write_failed(out, exc, time.time() - deposit.started)
        fail("numerically unstable: %s; the last state is in %s (no packing: not a deposit)"
             % (exc, out), EXIT_UNSTABLE)
    deposit.write(out, stop, wall, stats)
    deposit.progress(wall, deposit.translational_energy(deposit.positions()[1]))
    print("[deposit] stop: %s; %d deposited of %d fed; wrote %s"
          % (stop, len(deposit.ids), deposit.counts["fed"], out), flush=True)
    sys.exit(0 if stop == "rest" else EXIT_INCOMPLETE)


if __name__ == "__main__":  # yade -x and yade-batch; tests import the module
    main()
