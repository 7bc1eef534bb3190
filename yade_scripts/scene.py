"""A deposit's scene: materials, the target, the inlet and the collider, and the geometry the
checks ask of them (the domain's bounds, free flights cast against the target and the deposit).
The engines that step it are listed in deposit.py."""

import math

import numpy as np
from yade import (O, Bo1_Facet_Aabb, Bo1_GridConnection_Aabb, Bo1_Sphere_Aabb,
                  InsertionSortCollider)

import physics
import targets
from core import domain, feed, walls

# Chord sag of the parabola casts, of r_min: a particle enters ~0.4 sags before its contact
# (feed.parabola_first_hit, with its one refinement).
SAG_FRACTION = 0.01
# Longest free flight followed (s); a particle still flying after it has left for good.
MAX_FLIGHT_S = 10.0


def far_distance(p):
    """Distance of the inlet plane upstream of the target centre (m) for parameters ``p``:
    beyond the target and a generous estimate of the deposit's thickness (solid fraction 0.1
    over half the inlet: sticky particles build open, dendritic deposits; measured 0.4 was too
    dense for a 600-particle column on a 0.6 mm plate)."""
    volume = p["n_particles"] * feed.mean_particle_mass(p) / p["density"]
    if p["scene"] == "tube":
        reach, width = 0.5 * p["tube_diameter"], 0.5 * p["tube_diameter"]
    else:
        reach, width = 0.0, p["plate_width"]
    thickness = volume / (0.1 * width * p["section_length"])
    return reach + thickness + 10.0 * p["d_max"]


def stream_solid_fraction(p, inlet):
    """Solid fraction of the particle stream the feed rate stands for: feed_rate x mean
    particle volume / (inlet area x inlet speed), for parameters ``p`` and their feed.Inlet.
    Well above a few per cent the flow is not dilute: the straightforward scene's inlet plane
    cannot take particles that fast, and a deposit depends on the rate (measured:
    docs/performance.md, "Lean against straightforward")."""
    volume = feed.mean_particle_mass(p) / p["density"]
    return p["feed_rate"] * volume / (inlet.width * p["section_length"] * p["inlet_speed"])


class Scene:
    """The materials, the target (tube or plate) and the collider of parameters ``p``, built
    into a reset YADE scene.

    Attributes: ``particle_mat``, ``target_mat``; ``inlet`` (feed.Inlet); ``target`` (its
    description, scene.json's "target") and ``target_ids``; ``plate``: the plate as the flight
    casts take it (point, normal, in-plane axes (2, 3), half extents (2,)) or None; ``low_s``,
    ``target_front``: upstream coordinates (m, along -flow, 0 at the target centre) of the
    domain's downstream plane and of the target's front; ``collider``; ``r_min``, ``r_max`` (m).
    """

    def __init__(self, p):
        self.r_min = 0.5 * p["d_min"]
        self.r_max = 0.5 * p["d_max"]
        self.particle_mat, self.target_mat = physics.make_materials(p)
        O.materials.append(self.particle_mat)
        O.materials.append(self.target_mat)
        self.inlet = feed.Inlet(p, far_distance(p))
        if p["scene"] == "tube":
            self.target, self.target_ids = targets.build_tube(
                p, self.target_mat, self.r_min, self.inlet.flow, sector_only=p["lean"])
        else:
            self.target, self.target_ids = targets.build_plate(
                p, self.target_mat, self.inlet.flow, self.inlet.cross)
        t = self.target
        self.plate = None if t["type"] == "tube" else (
            np.array(t["point"]), np.array(t["normal"]), np.array(t["in_plane_axes"]),
            np.asarray(t["half_extents"], dtype=float))
        if p["scene"] == "tube":
            self.low_s, self.target_front = 0.0, self.target["radius"]
        else:
            self.low_s, self.target_front = -p["d_max"], 0.0
        target_bound = (Bo1_GridConnection_Aabb() if t["surface"] == "cylinder"
                        else Bo1_Facet_Aabb())
        self.collider = InsertionSortCollider([Bo1_Sphere_Aabb(), target_bound],
                                              verletDist=0.2 * self.r_min)

    def resort(self):
        """Make the collider sort from scratch now. It runs only when a body has moved beyond
        its Verlet distance or the body count changed, so without this a radius given back
        stays out of the contact search, possibly for many checks in a resting deposit
        (tests/test_benchmarks_freezing.py)."""
        self.collider.doSort = True
        self.collider()

    def outside(self, points):
        """Bool mask of the points (n, 3) outside the domain: downstream up to the plane
        through the tube's axis (the plate's face), across the flow the inlet's width and
        along x the section, each widened by d_max; upstream it is open (gravity brings a
        rebounding particle back unless it drifts out sideways)."""
        inlet = self.inlet
        return domain.outside(inlet.upstream(points), np.abs(points @ inlet.cross), points[:, 0],
                              self.low_s, 0.5 * inlet.width + inlet.margin,
                              (-inlet.margin, inlet.length + inlet.margin))

    def target_clearance(self, point):
        """Distance (m) of ``point`` (3,) from the target's surface (walls.clearance)."""
        return walls.clearance(point, self.target, self.plate)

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
        """Time (s) until a free particle at ``pos`` (3,) m with ``vel`` (3,) m/s crosses the
        downstream plane of the domain, at most MAX_FLIGHT_S."""
        inlet = self.inlet
        return domain.flight_time_left(float(inlet.upstream(pos[None, :])[0]) - self.low_s,
                                       -float(vel @ inlet.flow),
                                       float(inlet.gravity @ -inlet.flow), MAX_FLIGHT_S)

    def safe_flight_time(self, pos, vel, radius, centres, radii):
        """Time (s) the particle can fly freely on its parabola and stay clear of every obstacle
        (the spheres ``centres`` (n, 3), ``radii`` (n,) m and the target); inf if it leaves the
        domain without touching anything."""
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
        return near | domain.near_others(points, reach, idx, pos, rad)

    def through_wall(self, before, pos, rad):
        """Bool array (n,): the particles whose centre went through the target's wall from
        ``before`` to ``pos`` ((n, 3) m; radii ``rad`` (n,) m)."""
        t = self.target
        if t["type"] == "plate":
            return walls.crossed_plate(before, pos, *self.plate)
        if t["surface"] == "cylinder":
            # a closed solid: a sphere wholly inside it came through its surface
            return walls.inside_capsule(pos, rad, t["radius"], t["x_range"])
        # the facets' own circle (their planes' distance from the axis; two facets make a
        # segment) and where they are built: a centre that came in through an open end or the
        # open back of a lean sector crossed that circle elsewhere, or not at all
        half_angle = (t["sector_rad"][1] - t["sector_rad"][0]) / t["facets"]
        return walls.crossed_tube_wall(before, pos, t["radius"] * math.cos(half_angle),
                                       t["x_range"], t["sector_rad"])
