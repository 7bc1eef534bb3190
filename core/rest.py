"""Speeds, kinetic energy and the deposit's rest tests, on arrays of its particles. SI units."""

import math

import numpy as np

# A particle slower than this fraction of the inlet speed is at rest (the upkeep's fast-forward).
MOVING_FRACTION = 1e-3
# A particle faster than this many inlet speeds (plus what gravity adds over the domain) means
# the integration created energy (speed_limit).
EJECT_FACTOR = 1.5
# Second rest test: no centre moved more than REST_DISPLACEMENT * r_min over the last
# REST_WINDOW_CHUNKS checks. It catches deposits whose only motion is the undamped rolling
# spring of YADE's Mindlin law rocking a particle in place (amplitude ~1e-10 m), which the
# kinetic-energy test can take milliseconds of simulated time to pass.
REST_WINDOW_CHUNKS, REST_DISPLACEMENT = 50, 1e-3


def moving(vel, inlet_speed):
    """Bool array (n,): the particles of velocities ``vel`` (n, 3) m/s faster than
    MOVING_FRACTION of ``inlet_speed`` (m/s)."""
    return np.einsum("ij,ij->i", vel, vel) > (MOVING_FRACTION * inlet_speed) ** 2


def translational_energy(masses, vel):
    """Kinetic energy of the particles' centres (J): ``masses`` (n,) kg, ``vel`` (n, 3) m/s.
    The rest test uses it: the rolling spring of YADE's Mindlin law has no damping, so a
    resting particle keeps a tiny rotational oscillation (amplitude ~ cap / krot, 1e-5 rad)
    that moves no centre."""
    return 0.5 * float(np.sum(masses * np.einsum("ij,ij->i", vel, vel))) if len(masses) else 0.0


def speed_limit(inlet_speed, gravity, far_distance_m):
    """Fastest a particle may move (m/s) before the run is called unstable: without gas nothing
    accelerates it beyond EJECT_FACTOR inlet speeds (m/s) but gravity (m/s^2) over the domain's
    upstream extent ``far_distance_m`` (and the adhesive well, whose depth is ~1 % of the inlet
    energy)."""
    return EJECT_FACTOR * inlet_speed + math.sqrt(2.0 * gravity * far_distance_m)


def at_rest_by_energy(kinetic_j, ke_in_j, n, rest_ke_fraction):
    """Whether ``n`` particles of translational kinetic energy ``kinetic_j`` (J) rest: below
    ``rest_ke_fraction`` of one inlet particle's energy ``ke_in_j`` (J) each."""
    return kinetic_j < rest_ke_fraction * ke_in_j * n


def at_rest_by_displacement(snapshot, ids, pos, r_min):
    """Whether no centre moved more than REST_DISPLACEMENT * ``r_min`` (m) since ``snapshot``
    (the body ids and centres (n, 3) m of REST_WINDOW_CHUNKS checks ago, or None): the same
    particles, now at ``pos`` (n, 3) m, in ``ids`` order."""
    return snapshot is not None and snapshot[0] == ids and \
        np.max(np.linalg.norm(pos - snapshot[1], axis=1)) < REST_DISPLACEMENT * r_min
