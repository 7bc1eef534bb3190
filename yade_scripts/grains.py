"""The particles in a deposit's domain: their body ids and what every check reads of them.

Every check reads every particle, so the per-body work is kept small: each body's State is
looked up once, at insertion, radii are kept here (a radius changes in the scene only while its
particle is buried), and each minieigen vector is read by its three indices (``rows``).
"""

import numpy as np
from yade import O, utils


def rows(vectors):
    """(n, 3) float array of n minieigen Vector3s. Read by index: tuple() iterates a Vector3 to
    its IndexError, 8x slower (1000 vectors: 10.4 ms against 1.2 ms, YADE 2023.02a); it was 17 %
    of a thick-plate run's CPU."""
    return np.array([(v[0], v[1], v[2]) for v in vectors], dtype=float).reshape(-1, 3)


class Grains:
    """The spheres in the domain, in insertion order, made of ``material``.

    Attributes: ``ids`` (body ids), per body id ``born`` (iteration it entered at), ``mass``
    (kg), ``states`` (its live State), ``radius`` (true radius, m) and ``last_centre`` ((3,) m,
    at the last check or its entry); ``flight``: the last particle fed while it has touched
    nothing, as (body id, simulated time s, velocity (3,) m/s then), or None (the feed waits on
    it with ``feed_after_landing``).
    """

    def __init__(self, material):
        self.material = material
        self.ids = []
        self.born, self.mass, self.states, self.radius, self.last_centre = {}, {}, {}, {}, {}
        self.flight = None

    def add(self, pos, vel, radius, ang_vel=(0.0, 0.0, 0.0)):
        """Insert a sphere of ``radius`` (m) at ``pos`` (3,) m with velocity ``vel`` (3,) m/s and
        spin ``ang_vel`` (3,) rad/s."""
        body = utils.sphere(tuple(pos), radius, material=self.material)
        body.state.vel = tuple(vel)
        body.state.angVel = tuple(ang_vel)
        self.ids.append(O.bodies.append(body))
        self.born[self.ids[-1]] = O.iter
        self.mass[self.ids[-1]] = body.state.mass
        self.states[self.ids[-1]] = body.state
        self.radius[self.ids[-1]] = radius
        self.last_centre[self.ids[-1]] = np.array(pos, dtype=float)

    def positions(self, start=0):
        """Centres (n, 3), velocities (n, 3), radii (n,) of the spheres in the domain (of
        ``ids[start:]``); a buried particle's true radius, not its shrunk one (the flight
        casts and overlap tests must see it: measured, a particle fast-forwarded past a shrunk
        one landed 1.4 radii inside it)."""
        states = [self.states[i] for i in self.ids[start:]]
        pos = rows([s.pos for s in states])
        vel = rows([s.vel for s in states])
        rad = np.array([self.radius[i] for i in self.ids[start:]], dtype=float)
        return pos, vel, rad

    def masses(self):
        """Masses (n,) kg in ``ids`` order."""
        return np.array([self.mass[i] for i in self.ids])
