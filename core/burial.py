"""Whom freezing takes out of the integration: resting particles deep in their column along the
flow, and how far a moving one may come before a buried one must be back. SI units."""

import numpy as np

# A particle at rest for FREEZE_REST_CHECKS checks in a row, and at least FREEZE_DEPTH_DMAX *
# d_max below the outermost particle of its column along the flow (columns d_max square), is
# frozen (made non-dynamic). The depth only chooses whom to freeze: a frozen particle any
# moving one touches is thawed.
FREEZE_REST_CHECKS, FREEZE_DEPTH_DMAX = 20, 3.0
# A frozen particle whose contacts are all with frozen particles or the target is buried: its
# radius shrunk to this fraction, so that YADE computes none of its contacts (YADE 2023.02a
# keeps computing contacts between non-dynamic bodies, and an erased contact between
# overlapping bodies is made again the next step: tests/test_benchmarks_freezing.py).
BURIED_RADIUS_FRACTION = 1e-6
# A buried particle gets its radius back before a check in which a dynamic particle could reach
# it: within this many times the distance the speed limit (rest.speed_limit) allows in one
# check (the limit is tested only between checks, so a particle may briefly exceed it within
# one).
UNBURY_TRAVEL_FACTOR = 2.0


def deep_in_column(lateral, upstream_s, candidates, candidate_s, cell_m):
    """Bool array (len(candidates),): whether each candidate lies at least FREEZE_DEPTH_DMAX
    cells below the outermost particle of its column.

    Parameters
    ----------
    lateral : (n, 2) array
        Every particle's coordinates across the flow (x, and across it in y-z), m.
    upstream_s : (n,) array
        Every particle's upstream coordinate, m.
    candidates : (k,) int array or list
        Indices of the particles tested.
    candidate_s : (k,) array
        Their upstream coordinates (``upstream_s[candidates]``, as the caller computes them).
    cell_m : float
        Side of a column's square cell (d_max), m.
    """
    column = np.floor((lateral - lateral.min(axis=0)) / cell_m).astype(int)
    top = np.full(column.max(axis=0) + 1, -np.inf)
    np.maximum.at(top, (column[:, 0], column[:, 1]), upstream_s)
    return candidate_s + FREEZE_DEPTH_DMAX * cell_m <= top[column[candidates, 0],
                                                            column[candidates, 1]]


def unbury_travel(speed_limit_m_s, steps, dt_s):
    """Gap (m) a dynamic particle may close in the next check of ``steps`` steps of ``dt_s``
    (s): UNBURY_TRAVEL_FACTOR times the speed limit (m/s) times the check's duration."""
    return UNBURY_TRAVEL_FACTOR * speed_limit_m_s * steps * dt_s
