"""The targets particles deposit on: a horizontal facet tube or a plate facing the flow.

Runs inside YADE. Each builder adds fixed facets of the target material to ``O.bodies`` and
returns a JSON-ready description (written to scene.json, read by the analysis) and the facet ids.
The tube's axis is the x axis (through y = z = 0), its section x in [0, section_length]; the plate
is centred on (section_length/2, 0, 0) and faces the flow.
"""

import math

from yade import O, Quaternion, geom, utils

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


def build_tube(params, material, r_min_m, flow, sector_only):
    """Facet tube along x; only the reachable sector when ``sector_only``."""
    radius = 0.5 * params["tube_diameter"]
    length = params["section_length"]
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
    description = {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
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
    description = {"type": "plate", "point": list(centre), "normal": list(normal),
                   "in_plane_axes": [list(ax), list(cross)],
                   "x_range": [0.0, length], "y_range": [-0.5 * width, 0.5 * width],
                   "half_extents": [0.5 * length, 0.5 * width], "facets": len(ids)}
    return description, ids
