"""Freezing (``lean`` and ``freeze``): resting particles deep in the deposit out of the
integration, and buried ones out of the contact search, woken before anything can reach them.

The interface a deposit uses: ``Freezer.freeze_buried`` after each check, ``unbury_reachable``
before the next one, ``thaw_all`` at the end, ``frozen`` (the particles not integrated) and
``counts`` (scene.json's "freezing"). Whom to freeze and how far a particle may come are pure
tests on arrays (core.burial).
"""

import numpy as np
from yade import O

from core import burial, rest
from core.domain import smallest_gaps
from stops import Unstable


class Freezer:
    """Freezing of the particles ``grains`` (grains.Grains) in ``scene`` (scene.Scene) for
    parameters ``p``; ``unbury_travel``: the gap (m) a dynamic particle may close in one check
    (burial.unbury_travel).

    Attributes: ``frozen`` (body ids made non-dynamic), ``buried`` (frozen ids whose radius is
    shrunk in the scene; grains.radius keeps the true one), ``just_thawed`` (thawed after the
    last check: still where they were frozen), ``rest_checks`` (body id -> consecutive checks
    at rest), ``counts``.
    """

    def __init__(self, p, scene, grains, unbury_travel):
        self.p, self.scene, self.grains = p, scene, grains
        self.unbury_travel = unbury_travel
        self.frozen, self.buried, self.just_thawed = set(), set(), set()
        self.rest_checks = {}
        self.counts = {"frozen": 0, "thawed": 0, "buried": 0, "unburied": 0,
                       "frozen_at_end": 0, "buried_at_end": 0}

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
        arrays in ids order (m, m/s, m; true radii, as Grains.positions gives them).
        """
        ids, inlet = self.grains.ids, self.scene.inlet
        moving = rest.moving(vel, inlet.speed)
        thaw = set()
        for k in np.flatnonzero(moving):
            for contact in O.bodies[ids[k]].intrs():
                other = contact.id2 if contact.id1 == ids[k] else contact.id1
                if contact.isReal and other in self.frozen and other not in self.buried:
                    thaw.add(other)
        for i in thaw:
            self.set_frozen(i, False)
        self.just_thawed = thaw
        for k, i in enumerate(ids):
            self.rest_checks[i] = 0 if moving[k] else self.rest_checks.get(i, 0) + 1
        candidates = [k for k, i in enumerate(ids) if i not in self.frozen
                      and self.rest_checks[i] >= burial.FREEZE_REST_CHECKS]
        if candidates:
            lateral = np.column_stack([pos[:, 0], pos @ inlet.cross])
            deep = burial.deep_in_column(lateral, inlet.upstream(pos), candidates,
                                         inlet.upstream(pos[candidates]), self.p["d_max"])
            for k in np.asarray(candidates)[deep]:
                self.set_frozen(ids[k], True)
        index = {i: k for k, i in enumerate(ids)}
        spheres = set(ids)
        # the upkeep removes a particle outside the domain once it touches nothing, which a
        # buried one does not: a particle resting past the domain's planes stays unburied
        outside = self.scene.outside(pos)
        ready = []
        for i in self.frozen.difference(self.buried):
            others = [c.id2 if c.id1 == i else c.id1 for c in O.bodies[i].intrs() if c.isReal]
            # a particle with no contact yet (just given its radius back) waits for them
            if others and not outside[index[i]] and \
                    all(j in self.frozen or j not in spheres for j in others):
                ready.append(index[i])
        if not ready:
            return
        dynamic = [k for k, i in enumerate(ids) if i not in self.frozen]
        gaps = smallest_gaps(pos[ready], rad[ready], pos[dynamic], rad[dynamic])
        for k in np.asarray(ready)[gaps >= self.unbury_travel]:
            i = ids[k]
            self.buried.add(i)
            O.bodies[i].shape.radius = self.grains.radius[i] * burial.BURIED_RADIUS_FRACTION
            self.counts["buried"] += 1

    def unbury_reachable(self, pos, rad):
        """Before a check: give their radius back to the buried particles that a dynamic
        particle could reach during it (gap below unbury_travel), and make the collider see
        them at once (resort). ``pos`` (n, 3), ``rad`` (n,): every centre and true radius in
        ids order (m).

        Raises Unstable if one already overlaps a dynamic particle other than a neighbour
        thawed after the last check (which has not moved since both were frozen, resting in
        contact): nothing may reach a buried particle unseen (it has no contacts, so a particle
        inside it feels nothing until its radius comes back, and then a force that can throw
        both off: measured, 1500 m/s from 1.4 radii of overlap).
        """
        all_ids = self.grains.ids
        index = {i: k for k, i in enumerate(all_ids)}
        ids = list(self.buried)
        at = [index[i] for i in ids]
        dynamic = [k for k, i in enumerate(all_ids) if i not in self.frozen]
        moved = [k for k in dynamic if all_ids[k] not in self.just_thawed]
        thawed = [k for k in dynamic if all_ids[k] in self.just_thawed]
        # each dynamic particle's distances computed once: the moved ones for the overlap test,
        # both kinds for the reach
        inside = smallest_gaps(pos[at], rad[at], pos[moved], rad[moved])
        gaps = np.minimum(inside, smallest_gaps(pos[at], rad[at], pos[thawed], rad[thawed]))
        near = np.flatnonzero(gaps < self.unbury_travel)
        if inside.size and inside.min() < 0.0:
            k = int(np.argmin(inside))
            raise Unstable("buried particle %d overlaps a moving one by %.3g of its radius at "
                           "t=%.4g s: a particle reached it unseen"
                           % (ids[k], -inside[k] / rad[at[k]], O.time), [ids[k]])
        for k in near:
            O.bodies[ids[k]].shape.radius = self.grains.radius[ids[k]]
            self.buried.discard(ids[k])
            self.counts["unburied"] += 1
        if len(near):
            self.scene.resort()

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
                body.shape.radius = self.grains.radius[body_id]
                self.buried.discard(body_id)
        self.counts["frozen" if frozen else "thawed"] += 1

    def thaw_all(self):
        """Thaw every frozen particle, give the buried ones their radius back, and run one step
        in which the collider, made to sort (resort), makes their contacts again (the contact
        statistics count them)."""
        self.counts["frozen_at_end"] = len(self.frozen)
        self.counts["buried_at_end"] = len(self.buried)
        for i in list(self.frozen):
            self.set_frozen(i, False)
        self.scene.resort()
        O.step()
