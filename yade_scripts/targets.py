"""The targets particles deposit on: a horizontal tube or a plate facing the flow.

Runs inside YADE. Each builder adds fixed bodies of the target material to ``O.bodies`` and
returns a JSON-ready description (written to scene.json, read by the analysis) and the target's
body ids. The tube's axis is the x axis (through y = z = 0), its section x in [0, section_length];
the plate is centred on (section_length/2, 0, 0) and faces the flow.

The tube is a smooth cylinder (``tube_surface=cylinder``: one GridConnection, a capsule whose
round ends lie beyond the section) or a polygon of facet rectangles (``facets``, what a mesh-based
code sees). A facet rectangle is two triangles, and a sphere within ~sqrt(2 r delta) of their
shared diagonal, or within ~r theta/2 of the ridge between two rectangles, touches both: two
contacts, twice the adhesion and about twice the stiffness (measured: 9-30 % of the first layer
on the studies' 1 mm tube; docs/deposition.md). The cylinder has one contact everywhere.
"""

import math

from yade import Body, GridConnection, GridNode, O, Quaternion, Vector3, geom, utils

# Largest sag of a facet chord below the true circle, as a fraction of the smallest particle
# radius: the polygon then stands for the cylinder to well under a percent of a particle.
SAG_FRACTION = 0.02


def tube_segments(radius_m, r_min_m):
    """Facets around the full circumference so that the chord sag R(1-cos(pi/n)) stays below
    SAG_FRACTION * r_min."""
    half_angle = math.acos(max(-1.0, 1.0 - SAG_FRACTION * r_min_m / radius_m))
    return int(min(4000, max(24, math.ceil(math.pi / half_angle))))


def windward_sector(flow, margin_deg=10.0):
    """Angle range (rad) of the tube wall a particle can reach, in facetCylinder's local angle.

    Reached are the windward half (facing -flow) and, since gravity pulls rolling particles down
    over the top, the upper half; each widened by ``margin_deg``. facetCylinder with the axis
    turned to +x measures angles from -z towards +y.
    """
    def local_angle(direction):
        return math.atan2(direction[1], -direction[2])
    top = local_angle([0.0, 0.0, 1.0])
    # the windward angle taken on the same branch as the top's, so the two halves are contiguous
    windward = local_angle([-flow[0], -flow[1], -flow[2]]) - top
    windward = top + math.atan2(math.sin(windward), math.cos(windward))
    half = math.radians(90.0 + margin_deg)
    return min(windward, top) - half, max(windward, top) + half


def smooth_cylinder(start, end, radius_m, material):
    """A fixed smooth cylinder of radius ``radius_m`` (m) from ``start`` to ``end`` (points, m):
    two GridNodes and the GridConnection between them, appended to ``O.bodies``.

    Spheres meet it through ``Ig2_Sphere_GridConnection_ScGridCoGeom`` (sphere-sphere geometry
    with a virtual sphere at the nearest axis point, so R* = r R / (r + R)); the nodes have mask 0,
    so nothing meets them. No node-node interaction is made (gridpfacet.gridConnection makes one
    for the grid's own elasticity): the nodes never move. Returns the connection's body id.
    """
    nodes = []
    for point in (start, end):
        node = Body(shape=GridNode(radius=radius_m))
        utils._commonBodySetup(node, 0.0, Vector3(0, 0, 0), material, pos=point, fixed=True)
        node.bounded, node.mask = False, 0
        nodes.append(node)
        O.bodies.append(node)
    tube = Body(shape=GridConnection(radius=radius_m))
    tube.shape.node1, tube.shape.node2 = nodes
    for node in nodes:
        node.shape.addConnection(tube)
    # a fixed body: mass and inertia never enter its contacts (the law moves only the spheres)
    utils._commonBodySetup(tube, 0.0, Vector3(0, 0, 0), material, pos=start, fixed=True)
    tube.aspherical = False
    return O.bodies.append(tube)


def build_tube(params, material, r_min_m, flow, sector_only):
    """Tube along x: a smooth cylinder, or facets (``tube_surface``; only the reachable sector
    when ``sector_only``: the cylinder is one body, there is nothing to leave out)."""
    radius = 0.5 * params["tube_diameter"]
    length = params["section_length"]
    if params["tube_surface"] == "cylinder":
        tube_id = smooth_cylinder((0.0, 0.0, 0.0), (length, 0.0, 0.0), radius, material)
        description = {"type": "tube", "surface": "cylinder", "axis_point": [0.0, 0.0, 0.0],
                       "axis_dir": [1.0, 0.0, 0.0], "radius": radius, "x_range": [0.0, length]}
        return description, [tube_id]
    n_full = tube_segments(radius, r_min_m)
    if sector_only:
        lo, hi = windward_sector(flow)
        n_seg = max(4, int(math.ceil(n_full * (hi - lo) / (2.0 * math.pi))))
        angle_range = (lo, hi)
    else:
        n_seg, angle_range = n_full, None
    kwargs = dict(center=(0.5 * length, 0.0, 0.0), radius=radius, height=length,
                  orientation=Quaternion((0, 1, 0), math.pi / 2), segmentsNumber=n_seg,
                  wallMask=4, material=material, fixed=True)
    if angle_range is not None:
        kwargs["angleRange"] = angle_range
    ids = O.bodies.append(geom.facetCylinder(**kwargs))
    description = {"type": "tube", "surface": "facets", "axis_point": [0.0, 0.0, 0.0],
                   "axis_dir": [1.0, 0.0, 0.0],
                   "radius": radius, "x_range": [0.0, length], "facets": len(ids),
                   "segments_full_circle": n_full,
                   "sector_rad": list(angle_range) if angle_range else [0.0, 2.0 * math.pi],
                   "sector_convention": "facetCylinder local angle, from -z towards +y"}
    return description, ids


def build_plate(params, material, flow, cross):
    """Rectangular plate of two facets, normal against the flow."""
    length, width = params["section_length"], params["plate_width"]
    centre = (0.5 * length, 0.0, 0.0)
    ax = (1.0, 0.0, 0.0)
    corners = []
    for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        corners.append(tuple(centre[k] + 0.5 * i * length * ax[k] + 0.5 * j * width * cross[k]
                             for k in range(3)))
    normal = tuple(-f for f in flow)
    facets = [utils.facet((corners[0], corners[1], corners[2]), material=material, fixed=True),
              utils.facet((corners[0], corners[2], corners[3]), material=material, fixed=True)]
    ids = O.bodies.append(facets)
    description = {"type": "plate", "surface": "facets", "point": list(centre),
                   "normal": list(normal),
                   "in_plane_axes": [list(ax), list(cross)],
                   "x_range": [0.0, length], "y_range": [-0.5 * width, 0.5 * width],
                   "half_extents": [0.5 * length, 0.5 * width], "facets": len(ids)}
    return description, ids


def surface_triangles(description, body_ids, segments=96):
    """The target's surface as triangles [[(x, y, z) m] * 3] for a VTK view: the facets as
    built, or the smooth cylinder cut into ``segments`` rectangles (a picture only)."""
    if description["surface"] == "facets":
        return [[tuple(O.bodies[f].state.pos + O.bodies[f].state.ori * v)
                 for v in O.bodies[f].shape.vertices] for f in body_ids]
    radius, (x0, x1) = description["radius"], description["x_range"]
    ring = [(radius * math.cos(2 * math.pi * k / segments),
             radius * math.sin(2 * math.pi * k / segments)) for k in range(segments + 1)]
    triangles = []
    for (y0, z0), (y1, z1) in zip(ring[:-1], ring[1:]):
        triangles.append([(x0, y0, z0), (x1, y0, z0), (x1, y1, z1)])
        triangles.append([(x0, y0, z0), (x1, y1, z1), (x0, y1, z1)])
    return triangles
