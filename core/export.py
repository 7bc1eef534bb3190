"""Files a deposit leaves: packing.csv (full precision), last_state.csv (a failed run's particles
with their velocities) and VTK for ParaView (scene.json goes through core.jsonfile, which
core.rundeposit also writes it with).

Standard library only, so the exporters are the contract itself: ``id,x,y,z,r`` in SI with
``%.17g`` (YADE's own exporters write 6 digits).
"""


def write_packing_csv(path, spheres):
    """Write spheres as CSV with header ``id,x,y,z,r``.

    Parameters
    ----------
    path : str
    spheres : list of (x, y, z, r) tuples, metres
        Written in the given order with ids 0..n-1.
    """
    with open(path, "w") as f:
        f.write("id,x,y,z,r\n")
        for i, (x, y, z, r) in enumerate(spheres):
            f.write("%d,%.17g,%.17g,%.17g,%.17g\n" % (i, x, y, z, r))


def write_state_csv(path, ids, centres, velocities, radii):
    """Write the particles' state as CSV with header ``id,x,y,z,r,vx,vy,vz`` (SI, ``%.17g``).

    Parameters
    ----------
    path : str
    ids : sequence of int
        Body ids (n,), as a failed run's scene.json names its offending particles.
    centres, velocities : (n, 3) sequences
        Metres, metres per second.
    radii : (n,) sequence
        Metres.
    """
    with open(path, "w") as f:
        f.write("id,x,y,z,r,vx,vy,vz\n")
        for i, (x, y, z), r, (vx, vy, vz) in zip(ids, centres, radii, velocities):
            f.write("%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n" % (i, x, y, z, r, vx, vy, vz))


def write_spheres_vtk(path, spheres):
    """Legacy-VTK polydata of sphere centres with a ``radius`` point array, metres (in ParaView:
    Glyph filter, Sphere glyph, scale by ``radius``)."""
    with open(path, "w") as f:
        f.write("# vtk DataFile Version 3.0\nfouling deposit spheres (SI units)\nASCII\n")
        f.write("DATASET POLYDATA\nPOINTS %d double\n" % len(spheres))
        for x, y, z, _ in spheres:
            f.write("%.17g %.17g %.17g\n" % (x, y, z))
        f.write("VERTICES %d %d\n" % (len(spheres), 2 * len(spheres)))
        for i in range(len(spheres)):
            f.write("1 %d\n" % i)
        f.write("POINT_DATA %d\nSCALARS radius double 1\nLOOKUP_TABLE default\n" % len(spheres))
        for _, _, _, r in spheres:
            f.write("%.17g\n" % r)


def write_facets_vtk(path, triangles):
    """Legacy-VTK polydata of triangles, each a tuple of three (x, y, z) vertices in metres."""
    with open(path, "w") as f:
        f.write("# vtk DataFile Version 3.0\nfouling target facets (SI units)\nASCII\n")
        f.write("DATASET POLYDATA\nPOINTS %d double\n" % (3 * len(triangles)))
        for tri in triangles:
            for v in tri:
                f.write("%.17g %.17g %.17g\n" % tuple(v))
        f.write("POLYGONS %d %d\n" % (len(triangles), 4 * len(triangles)))
        for i in range(len(triangles)):
            f.write("3 %d %d %d\n" % (3 * i, 3 * i + 1, 3 * i + 2))


