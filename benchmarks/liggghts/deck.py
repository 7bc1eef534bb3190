"""Write a straightforward LIGGGHTS 3.8 run of the project's tube or plate scene: deck and meshes.

The scene is the one ``fouling deposit --set lean=false`` runs in YADE, from the same schema
parameters: the whole facet tube (an ASCII STL of the same number of segments) or the plate,
particles of the same material and size range fed at the feed rate from an inlet plane at the
same distance upstream with the inlet velocity, Hertz contacts with the model's normal dashpot, Coulomb friction, the rolling
moment's cap, and the same fixed time step. What LIGGGHTS cannot do the same way is in
benchmarks/liggghts/README.md; what it cannot express at all (a restitution below what its
dashpot reaches, twisting resistance) is refused. Needs numpy and scipy (the model's damping
ratio, validation/integrator.py):

    .venv/bin/python -m benchmarks.liggghts.deck OUT_DIR [NAME=VALUE ...]

writes OUT_DIR/in.deposit, tube.stl or plate.stl, face.stl and deck.json (the parameters and every derived
value), then ``cd OUT_DIR && liggghts -in in.deposit`` runs it; the last snapshot of
OUT_DIR/post/deposit.dump is the packing (analysis.packing reads LIGGGHTS dumps).
"""

import json
import math
import os
import sys

from core import schema
from core.jsonfile import write_text
from validation.integrator import beta_for_restitution, dimensionless_restitution

# Radii of the discrete size distribution LIGGGHTS inserts (it has no continuous one): this many
# equally likely sizes at the centres of equal bins of the uniform distribution.
SIZE_CLASSES = 8
# Facet chord sag as a fraction of r_min, as yade_scripts/targets.py builds the tube.
SAG_FRACTION = 0.02
# Largest-particle diameters of slab the inserter fills each time it runs.
INSERT_SLAB_DMAX = 3.0
# Steps between checks of the stop rule (removal of particles below the domain, rest test).
CHECK_STEPS = 2000
# LIGGGHTS' hertz dashpot is 2 sqrt(5/6) beta_L sqrt(m* S_n), S_n the tangent stiffness
# 1.5 kn sqrt(delta); the model's is 2 beta sqrt(m* kn sqrt(delta)) (secant): the same
# equation when beta_L = beta / sqrt(1.5 * 5/6).
LIGGGHTS_BETA_PER_MODEL_BETA = 1.0 / math.sqrt(1.5 * 5.0 / 6.0)
# LIGGGHTS 3.8 refuses a coefficientRestitution outside (0.05, 1].
LIGGGHTS_LOWEST_RESTITUTION = 0.05


def tube_segments(radius_m, r_min_m):
    """Segments of the full circle, as yade_scripts/targets.tube_segments."""
    half_angle = math.acos(max(-1.0, 1.0 - SAG_FRACTION * r_min_m / radius_m))
    return int(min(4000, max(24, math.ceil(math.pi / half_angle))))


def stl(triangles):
    """ASCII STL text of triangles ((3, 3) vertex lists, m)."""
    lines = ["solid mesh"]
    for a, b, c in triangles:
        n = [(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
             (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
             (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])]
        norm = math.sqrt(sum(x * x for x in n))
        lines.append("facet normal %.17g %.17g %.17g" % tuple(x / norm for x in n))
        lines.append("outer loop")
        lines.extend("vertex %.17g %.17g %.17g" % tuple(v) for v in (a, b, c))
        lines.append("endloop")
        lines.append("endfacet")
    lines.append("endsolid mesh")
    return "\n".join(lines) + "\n"


def tube_triangles(radius_m, length_m, segments):
    """Two triangles per segment of the cylinder of axis x, x in [0, length]."""
    tris = []
    for k in range(segments):
        a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
        p = [(x, radius_m * math.cos(a), radius_m * math.sin(a))
             for x in (0.0, length_m) for a in (a0, a1)]
        tris += [(p[0], p[1], p[3]), (p[0], p[3], p[2])]
    return tris


def primes_from(start, count):
    """The first ``count`` primes >= ``start``: LIGGGHTS refuses random seeds that are not
    primes above 10000."""
    out, n = [], start
    while len(out) < count:
        if n > 1 and all(n % q for q in range(2, int(math.isqrt(n)) + 1)):
            out.append(n)
        n += 1
    return out


def mean_diameter_moment(d_min, d_max, k):
    """E[d^k] of the uniform diameter distribution on [d_min, d_max] (m^k)."""
    if d_max == d_min:
        return d_min ** k
    return (d_max ** (k + 1) - d_min ** (k + 1)) / ((k + 1) * (d_max - d_min))


def liggghts_restitution(p):
    """coefficientRestitution that gives LIGGGHTS' hertz dashpot the model's (same equation).

    LIGGGHTS turns e_L into beta_L = -ln e_L / sqrt(ln^2 e_L + pi^2), the linear
    spring-dashpot's ratio, and takes e_L in (0.05, 1] only; the model's beta (``beta``, or
    solved from ``restitution`` by the model's own Hertz impact) maps to
    beta_L = beta * LIGGGHTS_BETA_PER_MODEL_BETA. Raises ParamError where the e_L needed is
    0.05 or less: LIGGGHTS' hertz cannot damp so much (its nominal e = 0.1 is the model's 0.253).
    """
    beta = p["beta"] if p["beta"] is not None else beta_for_restitution(p["restitution"])
    beta_l = beta * LIGGGHTS_BETA_PER_MODEL_BETA
    e_l = (math.exp(-math.pi * beta_l / math.sqrt(1.0 - beta_l ** 2)) if beta_l < 1.0
           else 0.0)
    if e_l <= LIGGGHTS_LOWEST_RESTITUTION:
        log_e = math.log(LIGGGHTS_LOWEST_RESTITUTION)
        beta_max = -log_e / math.sqrt(log_e ** 2 + math.pi ** 2) / LIGGGHTS_BETA_PER_MODEL_BETA
        lowest = dimensionless_restitution(beta_max)
        raise schema.ParamError(
            "restitution %.3g (model beta %.3g): LIGGGHTS' hertz dashpot gives the model's "
            "damping only for restitution > %.3f; allowed restitution > %.3f (or beta < %.3f)"
            % (dimensionless_restitution(beta), beta, lowest, lowest, beta_max))
    return e_l


def derived(p):
    """Every number of the deck that is not a schema parameter, with its unit in the name."""
    if p["size_dist"] != "uniform" or p["inlet_angle_deg"] != 0.0:
        raise schema.ParamError("the LIGGGHTS deck is written for size_dist=uniform, "
                                "inlet_angle_deg=0 only (scene=tube or plate)")
    if p["twisting_resistance"] != 0.0:
        raise schema.ParamError("twisting_resistance=%g: LIGGGHTS 3.8 has no twisting "
                                "resistance; allowed 0" % p["twisting_resistance"])
    radius, length = 0.5 * p["tube_diameter"], p["section_length"]
    r_min, r_max = 0.5 * p["d_min"], 0.5 * p["d_max"]
    mean_volume = math.pi / 6.0 * mean_diameter_moment(p["d_min"], p["d_max"], 3)
    mean_mass = p["density"] * mean_volume
    tube = p["scene"] == "tube"
    # yade_scripts/deposit.py far_distance: beyond the target and a deposit of solid fraction
    # 0.1 over the tube's radius or the plate's width
    reach, spread = (radius, radius) if tube else (0.0, p["plate_width"])
    thickness = p["n_particles"] * mean_volume / (0.1 * spread * length)
    far = reach + thickness + 10.0 * p["d_max"]
    young = p["young"] * p["stiffness_scale"]
    dt = p["dt_fraction"] * r_min / math.sqrt(young / p["density"])
    ke_in = 0.5 * mean_mass * p["inlet_speed"] ** 2
    # the inlet of core/feed.py: a little wider than the tube, or the plate
    width = p["tube_diameter"] + 2.0 * p["d_max"] if tube else p["plate_width"]
    # YADE removes a free particle past the plane through the tube's axis, or d_max below the
    # plate's face; across the flow and along x beyond the inlet widened by d_max
    delete_below = 0.0 if tube else -p["d_max"]
    # upstream the YADE domain is open: the box reaches above any rebound, whose speed cannot
    # exceed the inlet speed plus the fall from the inlet (no energy is created)
    rebound = p["inlet_speed"] ** 2 / (2.0 * p["gravity"]) if p["gravity"] > 0 else 0.0
    # SJKR cohesion: force k A over the contact area A ~ 2 pi R* delta. k = 4 gamma / delta_max
    # makes its work over an impact's peak overlap delta_max, k pi R* delta_max^2, equal the
    # DMT adhesion's 4 pi gamma R* delta_max (two mean particles head-on at the inlet speed).
    r_mean = 0.25 * (p["d_min"] + p["d_max"])
    e_star = young / (2.0 * (1.0 - p["poisson"] ** 2))
    kno = 4.0 / 3.0 * e_star * math.sqrt(0.5 * r_mean)
    m_star = 0.5 * p["density"] * 4.0 / 3.0 * math.pi * r_mean ** 3
    delta_max = (1.25 * m_star * p["inlet_speed"] ** 2 / kno) ** 0.4
    bins = [p["d_min"] + (k + 0.5) * (p["d_max"] - p["d_min"]) / SIZE_CLASSES
            for k in range(SIZE_CLASSES)]
    low = -radius - p["d_max"] if tube else delete_below - p["d_max"]
    return {
        "tube_radius_m": radius, "section_length_m": length,
        "segments": tube_segments(radius, r_min), "far_distance_m": far, "inlet_width_m": width,
        "dt_s": dt, "check_steps": CHECK_STEPS, "delete_below_z_m": delete_below,
        "skin_m": 0.2 * r_min, "ke_in_J": ke_in, "young_sim_pa": young,
        "target_young_sim_pa": p["target_young"] * p["stiffness_scale"],
        "liggghts_restitution": liggghts_restitution(p),
        "cohesion_energy_density_j_m3": (4.0 * p["surface_energy"] / delta_max
                                         if p["surface_energy"] > 0 else 0.0),
        "delta_max_m": delta_max, "size_class_diameters_m": bins,
        "box_m": [[-p["d_max"], length + p["d_max"]],
                  [-0.5 * width - p["d_max"], 0.5 * width + p["d_max"]],
                  [low, far + (INSERT_SLAB_DMAX + 2.0) * p["d_max"] + rebound]],
    }


def contact_lines(p, d, title, box):
    """Deck lines up to the time step: the SI granular box ``box`` ((3, 2), m) for the particles
    (type 1) and the target (type 2), their materials and the contact law of the model."""
    (x0, x1), (y0, y1), (z0, z1) = box
    mu, mu_t = p["friction"], p["target_friction"]
    e = d["liggghts_restitution"]
    k = d["cohesion_energy_density_j_m3"]
    eta = p["rolling_resistance"]
    lines = [
        "# %s; written by benchmarks/liggghts/deck.py" % title,
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "region domain block %.17g %.17g %.17g %.17g %.17g %.17g units box"
        % (x0, x1, y0, y1, z0, z1),
        "create_box 2 domain",
        "neighbor %.17g bin" % d["skin_m"],
        "neigh_modify delay 0",
        "# real moduli (7e10 Pa and up) exceed LIGGGHTS' SI guard of 1e9 Pa",
        "hard_particles yes",
        "# type 1 particles, type 2 the %s" % p["scene"],
        "fix m1 all property/global youngsModulus peratomtype %.17g %.17g"
        % (d["young_sim_pa"], d["target_young_sim_pa"]),
        "fix m2 all property/global poissonsRatio peratomtype %.17g %.17g"
        % (p["poisson"], p["target_poisson"]),
        "# the model's damping ratio in LIGGGHTS' form (deck.liggghts_restitution), not e itself",
        "fix m3 all property/global coefficientRestitution peratomtypepair 2 %.17g %.17g %.17g "
        "%.17g" % (e, e, e, e),
        "fix m4 all property/global coefficientFriction peratomtypepair 2 %g %g %g %g"
        % (mu, mu_t, mu_t, mu_t),
    ]
    if eta > 0:
        lines.append("fix m5 all property/global coefficientRollingFriction peratomtypepair 2 "
                     "%g %g %g %g" % (eta, eta, eta, eta))
    if k > 0:
        lines.append("fix m6 all property/global cohesionEnergyDensity peratomtypepair 2 "
                     "%.17g %.17g %.17g %.17g" % (k, k, k, k))
    return lines + ["pair_style gran %s" % contact_model(p, d), "pair_coeff * *",
                    "timestep %.17g" % d["dt_s"]]


def contact_model(p, d):
    """The ``model ...`` words of pair_style and wall/gran, with their settings: limitForce, as
    the total normal force of YADE's law never pulls without adhesion, and no tangential
    dashpot, as the model has none."""
    cohesion = " cohesion sjkr" if d["cohesion_energy_density_j_m3"] > 0 else ""
    rolling = " rolling_friction epsd2" if p["rolling_resistance"] > 0 else ""
    return ("model hertz tangential history%s%s limitForce on tangential_damping off"
            % (cohesion, rolling))


def wall_line(p, d, mesh):
    """The wall/gran fix of the target mesh fix ``mesh`` (its settings after the mesh list)."""
    words = contact_model(p, d).split()
    cut = words.index("limitForce")
    return "fix walls all wall/gran %s mesh n_meshes 1 meshes %s %s" % (
        " ".join(words[:cut]), mesh, " ".join(words[cut:]))


def deck_text(p, d):
    """The LIGGGHTS input deck (text) for parameters ``p`` and derived values ``d``."""
    n_sizes = len(d["size_class_diameters_m"])
    seeds = primes_from(15485863 + 1000 * p["seed"], n_sizes + 2)
    templates = []
    for i, diameter in enumerate(d["size_class_diameters_m"], 1):
        templates.append("fix pts%d all particletemplate/sphere %d atom_type 1 density constant "
                         "%.17g radius constant %.17g volume_limit 1e-20"
                         % (i, seeds[i - 1], p["density"], 0.5 * diameter))
    weights = " ".join("pts%d %.17g" % (i, 1.0 / n_sizes) for i in range(1, n_sizes + 1))
    target = "tube" if p["scene"] == "tube" else "plate"
    lines = contact_lines(p, d, "Straightforward LIGGGHTS run of the %s scene" % target,
                          d["box_m"])
    lines += [
        "fix gravi all gravity %.17g vector 0.0 0.0 -1.0" % p["gravity"],
        "fix target all mesh/surface file %s.stl type 2" % target,
        wall_line(p, d, "target"),
        "fix face all mesh/surface/planar file face.stl type 1",
    ] + templates + [
        "fix pdd all particledistribution/discrete/numberbased %d %d %s"
        % (seeds[-2], n_sizes, weights),
        "group nve_group region domain",
        "fix ins nve_group insert/stream seed %d distributiontemplate pdd nparticles %d "
        "particlerate %.17g overlapcheck yes all_in no "
        "vel constant 0.0 0.0 %.17g insertion_face face extrude_length %.17g"
        % (seeds[-1], p["n_particles"], p["feed_rate"], -p["inlet_speed"],
           INSERT_SLAB_DMAX * p["d_max"]),
        "fix integr nve_group nve/sphere",
        "# particles past the plane YADE's domain ends at have missed the %s" % target,
        "region below block INF INF INF INF INF %.17g units box" % d["delete_below_z_m"],
        "compute kea all ke/atom",
        "compute ket all reduce sum c_kea",
        "variable ke equal c_ket",
        "variable bound equal %.17g*atoms" % (p["rest_ke_fraction"] * d["ke_in_J"]),
        "thermo_style custom step time atoms c_ket",
        "thermo %d" % (10 * CHECK_STEPS),
        "thermo_modify lost ignore norm no",
        "run 1",
        "label loop",
        "run %d post no" % CHECK_STEPS,
        "delete_atoms region below",
        "if \"$(time) > %.17g\" then \"jump SELF done\"" % p["max_sim_time"],
        # the inserter fills a slab INSERT_SLAB_DMAX d_max deep each time it runs: all are in
        # once the feed time and one more slab have passed
        "if \"$(time) < %.17g\" then \"jump SELF loop\""
        % (p["n_particles"] / p["feed_rate"] + 2.0 * INSERT_SLAB_DMAX * p["d_max"]
           / p["inlet_speed"]),
        "if \"$(c_ket) > $(v_bound)\" then \"jump SELF loop\"",
        "label done",
        "print \"STOP time $(time) atoms $(atoms) ke $(c_ket) bound $(v_bound)\"",
        "write_dump all custom post/deposit.dump id type x y z vx vy vz radius",
    ]
    return "\n".join(lines) + "\n"


def target_description(p, d):
    """The target as yade_scripts/targets.py describes it in scene.json (what the analysis
    reads), for parameters ``p`` and derived values ``d``."""
    length = d["section_length_m"]
    if p["scene"] == "tube":
        return {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
                "radius": d["tube_radius_m"], "x_range": [0.0, length]}
    half = 0.5 * p["plate_width"]
    return {"type": "plate", "point": [0.5 * length, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
            "in_plane_axes": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "x_range": [0.0, length],
            "y_range": [-half, half], "half_extents": [0.5 * length, half]}


def impact_text(p, d, pair, speed_m_s, gap_fraction=1e-3):
    """A deck of one head-on impact through the deposit deck's contact law, no gravity: a
    mean-size particle (radius r) on the plate (``pair`` "target", mesh plate.stl: write it with
    ``plate_triangles(6 r, 6 r)``) or on a free twin (``pair`` "particle"), at ``speed_m_s``
    relative, from a gap of ``gap_fraction`` r. It prints ``VZ`` and the two particles' vertical
    velocities (m/s) once they have separated past that gap: the restitution LIGGGHTS realises.
    """
    r = 0.25 * (p["d_min"] + p["d_max"])
    gap = gap_fraction * r
    lines = contact_lines(p, d, "Impact of a mean particle on the %s" % pair,
                          [[-r, 7.0 * r], [-4.0 * r, 4.0 * r], [-4.0 * r, 8.0 * r]])
    if pair == "target":
        atoms = [(r + gap, -speed_m_s)]
        lines += ["fix target all mesh/surface file plate.stl type 2", wall_line(p, d, "target")]
        apart = "$(z[1]) < %.17g" % (r + gap)
    else:
        atoms = [(2.0 * r, 0.5 * speed_m_s), (4.0 * r + gap, -0.5 * speed_m_s)]
        apart = "$(z[2]-z[1]) < %.17g" % (2.0 * r + gap)
    for k, (z, vz) in enumerate(atoms, 1):
        lines += ["create_atoms 1 single %.17g 0 %.17g units box" % (3.0 * r, z),
                  "set atom %d diameter %.17g density %.17g" % (k, 2.0 * r, p["density"]),
                  "velocity all set NULL NULL %.17g sum no units box" % vz
                  if k == 1 else "set atom %d vz %.17g" % (k, vz)]
    return "\n".join(lines + [
        "fix integr all nve/sphere",
        "thermo_modify lost error",
        "label flight",
        "run 100 post no",
        "if \"%s\" then \"jump SELF flight\"" % apart,
        "print \"VZ %s\"" % " ".join("$(vz[%d])" % k for k in range(1, len(atoms) + 1)),
    ]) + "\n"


def plate_triangles(length_m, width_m, z_m=0.0):
    """The rectangle x in [0, length], |y| <= width / 2 at height z, as two triangles."""
    half = 0.5 * width_m
    a, b, c, e = (0.0, -half, z_m), (length_m, -half, z_m), (length_m, half, z_m), (0.0, half, z_m)
    return [(a, b, c), (a, c, e)]


def write_deck(out_dir, params):
    """Write the deck, meshes and deck.json into ``out_dir``; return the derived values."""
    p = schema.resolve(params)
    d = derived(p)
    os.makedirs(os.path.join(out_dir, "post"), exist_ok=True)
    if p["scene"] == "tube":
        target = ("tube.stl", tube_triangles(d["tube_radius_m"], d["section_length_m"],
                                             d["segments"]))
    else:  # the plate of yade_scripts/targets.build_plate facing the flow along gravity
        target = ("plate.stl", plate_triangles(p["section_length"], p["plate_width"]))
    files = {
        target[0]: stl(target[1]),
        # the inlet rectangle at the far distance above the target's centre (its normal does
        # not matter: the inserter uses the velocity)
        "face.stl": stl(plate_triangles(d["section_length_m"], d["inlet_width_m"],
                                        d["far_distance_m"])),
        "in.deposit": deck_text(p, d),
        "deck.json": json.dumps({"params": p, "derived": d}, indent=1) + "\n",
    }
    for name, text in files.items():
        write_text(os.path.join(out_dir, name), text)
    return d


def main(argv):
    if len(argv) < 2:
        raise SystemExit("usage: deck.py OUT_DIR [NAME=VALUE ...]")
    given = dict(schema.parse_assignment(a) for a in argv[2:])
    try:
        write_deck(argv[1], given)
    except schema.ParamError as exc:
        raise SystemExit("deck.py: error: %s" % exc)


if __name__ == "__main__":
    main(sys.argv)
