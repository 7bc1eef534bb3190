"""Write a straightforward LIGGGHTS 3.8 run of the project's tube scene: input deck and meshes.

The scene is the one ``fouling deposit --set lean=false`` runs in YADE, from the same schema
parameters: the whole facet tube (an ASCII STL of the same number of segments), particles of the
same material and size range fed at the feed rate from an inlet plane at the same distance
upstream with the inlet velocity, Hertz contacts with Coulomb friction, and the same fixed time
step. What LIGGGHTS cannot do the same way is in benchmarks/liggghts/README.md (cohesion,
damping, rolling resistance, size distribution). Pure numpy and the standard library:

    .venv/bin/python benchmarks/liggghts/deck.py OUT_DIR [NAME=VALUE ...]

writes OUT_DIR/in.deposit, tube.stl, face.stl and deck.json (the parameters and every derived
value), then ``cd OUT_DIR && liggghts -in in.deposit`` runs it; the last snapshot of
OUT_DIR/post/deposit.dump is the packing (analysis.packing reads LIGGGHTS dumps).
"""

import json
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)

from fouling import schema  # noqa: E402

# Radii of the discrete size distribution LIGGGHTS inserts (it has no continuous one): this many
# equally likely sizes at the centres of equal bins of the uniform distribution.
SIZE_CLASSES = 8
# Facet chord sag as a fraction of r_min, as yade_scripts/targets.py builds the tube.
SAG_FRACTION = 0.02
# Largest-particle diameters of slab the inserter fills each time it runs.
INSERT_SLAB_DMAX = 3.0
# Steps between checks of the stop rule (removal of particles below the axis plane, rest test).
CHECK_STEPS = 2000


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


def derived(p):
    """Every number of the deck that is not a schema parameter, with its unit in the name."""
    if p["scene"] != "tube" or p["size_dist"] != "uniform" or p["inlet_angle_deg"] != 0.0:
        raise schema.ParamError("the LIGGGHTS deck is written for scene=tube, size_dist=uniform, "
                                "inlet_angle_deg=0 only")
    radius, length = 0.5 * p["tube_diameter"], p["section_length"]
    r_min, r_max = 0.5 * p["d_min"], 0.5 * p["d_max"]
    mean_volume = math.pi / 6.0 * mean_diameter_moment(p["d_min"], p["d_max"], 3)
    mean_mass = p["density"] * mean_volume
    # yade_scripts/deposit.py far_distance: beyond the tube and a generous deposit thickness.
    thickness = p["n_particles"] * mean_volume / (0.4 * radius * length)
    far = radius + thickness + 10.0 * p["d_max"]
    young = p["young"] * p["stiffness_scale"]
    dt = p["dt_fraction"] * r_min / math.sqrt(young / p["density"])
    ke_in = 0.5 * mean_mass * p["inlet_speed"] ** 2
    width = p["tube_diameter"] + 2.0 * p["d_max"]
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
    return {
        "tube_radius_m": radius, "section_length_m": length,
        "segments": tube_segments(radius, r_min), "far_distance_m": far, "inlet_width_m": width,
        "dt_s": dt, "check_steps": CHECK_STEPS,
        "skin_m": 0.2 * r_min, "ke_in_J": ke_in, "young_sim_pa": young,
        "target_young_sim_pa": p["target_young"] * p["stiffness_scale"],
        "cohesion_energy_density_j_m3": (4.0 * p["surface_energy"] / delta_max
                                         if p["surface_energy"] > 0 else 0.0),
        "delta_max_m": delta_max, "size_class_diameters_m": bins,
        "box_m": [[-p["d_max"], length + p["d_max"]],
                  [-0.5 * width - p["d_max"], 0.5 * width + p["d_max"]],
                  [-radius - p["d_max"], far + (INSERT_SLAB_DMAX + 2.0) * p["d_max"]]],
    }


def deck_text(p, d):
    """The LIGGGHTS input deck (text) for parameters ``p`` and derived values ``d``."""
    (x0, x1), (y0, y1), (z0, z1) = d["box_m"]
    mu, mu_t = p["friction"], p["target_friction"]
    e = p["restitution"] if p["restitution"] is not None else 0.1
    k = d["cohesion_energy_density_j_m3"]
    eta = p["rolling_resistance"]
    cohesion = " cohesion sjkr" if k > 0 else ""
    rolling = " rolling_friction epsd2" if eta > 0 else ""
    model = "model hertz tangential history%s%s" % (cohesion, rolling)
    n_sizes = len(d["size_class_diameters_m"])
    seeds = primes_from(15485863 + 1000 * p["seed"], n_sizes + 2)
    templates = []
    for i, diameter in enumerate(d["size_class_diameters_m"], 1):
        templates.append("fix pts%d all particletemplate/sphere %d atom_type 1 density constant "
                         "%.17g radius constant %.17g volume_limit 1e-20"
                         % (i, seeds[i - 1], p["density"], 0.5 * diameter))
    weights = " ".join("pts%d %.17g" % (i, 1.0 / n_sizes) for i in range(1, n_sizes + 1))
    sim_time_limit = p["max_sim_time"]
    lines = [
        "# Straightforward LIGGGHTS run of the tube scene; written by benchmarks/liggghts/deck.py",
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
        "# type 1 particles, type 2 the tube",
        "fix m1 all property/global youngsModulus peratomtype %.17g %.17g"
        % (d["young_sim_pa"], d["target_young_sim_pa"]),
        "fix m2 all property/global poissonsRatio peratomtype %.17g %.17g"
        % (p["poisson"], p["target_poisson"]),
        "fix m3 all property/global coefficientRestitution peratomtypepair 2 %g %g %g %g"
        % (e, e, e, e),
        "fix m4 all property/global coefficientFriction peratomtypepair 2 %g %g %g %g"
        % (mu, mu_t, mu_t, mu_t),
    ]
    if eta > 0:
        lines.append("fix m5 all property/global coefficientRollingFriction peratomtypepair 2 "
                     "%g %g %g %g" % (eta, eta, eta, eta))
    if k > 0:
        lines.append("fix m6 all property/global cohesionEnergyDensity peratomtypepair 2 "
                     "%.17g %.17g %.17g %.17g" % (k, k, k, k))
    lines += [
        "pair_style gran %s" % model,
        "pair_coeff * *",
        "timestep %.17g" % d["dt_s"],
        "fix gravi all gravity %.17g vector 0.0 0.0 -1.0" % p["gravity"],
        "fix tube all mesh/surface file tube.stl type 2",
        "fix walls all wall/gran %s mesh n_meshes 1 meshes tube" % model,
        "fix face all mesh/surface/planar file face.stl type 1",
    ] + templates + [
        "fix pdd all particledistribution/discrete/numberbased %d %d %s"
        % (seeds[-2], n_sizes, weights),
        "group nve_group region domain",
        "fix ins nve_group insert/stream seed %d distributiontemplate pdd nparticles %d "
        "particlerate %.17g overlapcheck yes all_in yes "
        "vel constant 0.0 0.0 %.17g insertion_face face extrude_length %.17g"
        % (seeds[-1], p["n_particles"], p["feed_rate"], -p["inlet_speed"],
           INSERT_SLAB_DMAX * p["d_max"]),
        "fix integr nve_group nve/sphere",
        "# particles past the plane through the tube axis have missed it (the YADE domain's rule)",
        "region below block INF INF INF INF INF 0.0 units box",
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
        "if \"$(time) > %.17g\" then \"jump SELF done\"" % sim_time_limit,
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


def write_deck(out_dir, params):
    """Write the deck, meshes and deck.json into ``out_dir``; return the derived values."""
    p = schema.resolve(params)
    d = derived(p)
    os.makedirs(os.path.join(out_dir, "post"), exist_ok=True)
    files = {
        "tube.stl": stl(tube_triangles(d["tube_radius_m"], d["section_length_m"],
                                       d["segments"])),
        "face.stl": stl(_face_triangles(p, d)),
        "in.deposit": deck_text(p, d),
        "deck.json": json.dumps({"params": p, "derived": d}, indent=1) + "\n",
    }
    for name, text in files.items():
        tmp = os.path.join(out_dir, name + ".tmp")
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, os.path.join(out_dir, name))
    return d


def _face_triangles(p, d):
    """The inlet rectangle at the far distance above the axis, as two triangles (normal +z
    after LIGGGHTS' orientation check does not matter: the inserter uses the velocity)."""
    z, half, length = d["far_distance_m"], 0.5 * d["inlet_width_m"], d["section_length_m"]
    a, b, c, e = (0.0, -half, z), (length, -half, z), (length, half, z), (0.0, half, z)
    return [(a, b, c), (a, c, e)]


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
