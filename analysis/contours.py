"""Phase boundaries of a 2-D image as OpenCV contours, and the fractal dimension of them.

A contour is the closed chain of boundary pixels of one connected part of the True phase (or
of a hole in it), as ``cv2.findContours`` traces it (8-connected, every pixel kept).
"""

import dataclasses

import cv2
import numpy as np

from analysis.boxcount import box_count_dimension


def _phase(mask, region):
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ValueError("the image must be 2-D, got an array of shape %s" % (mask.shape,))
    phase = mask != 0
    if region is not None:
        region = np.asarray(region, dtype=bool)
        if region.shape != phase.shape:
            raise ValueError("the region mask has shape %s but the image %s"
                             % (region.shape, phase.shape))
        phase &= region
    return phase


def find_contours(mask, region=None):
    """Boundaries of the True phase (inside ``region`` when given).

    Parameters
    ----------
    mask : ndarray, shape (h, w)
        The phase: nonzero pixels.
    region : ndarray of bool, shape (h, w), optional
        Pixels outside it count as background.

    Returns
    -------
    list of ndarray of int, each shape (n, 2)
        One contour per outer boundary and per hole, as (x, y) pixel indices (column, row).
    """
    phase = _phase(mask, region)
    found, _ = cv2.findContours(phase.astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    return [c.reshape(-1, 2).astype(np.int64) for c in found]


def four_connected(points, closed=False, inside=None):
    """Insert the corner pixel of every diagonal step of an 8-connected pixel chain.

    A diagonal step leaves the two pixels touching at a corner only: boxes of side s around
    such a chain cover 2s - 1 px per step where the curve itself needs 2s, which biases box
    counts by about -1/(2s) along diagonal stretches. With the corner (x1, y0) added the chain
    is 4-connected and covers like the continuous curve.

    Parameters
    ----------
    points : ndarray of int, shape (n, 2)
        (x, y) pixels, consecutive ones 8-adjacent.
    closed : bool
        Whether the last point steps back to the first.
    inside : ndarray of bool, shape (h, w), optional
        Prefer the corner (x0, y1) to (x1, y0) where only it lies in ``inside`` (keeps a
        contour on its phase's pixels).

    Returns
    -------
    ndarray of int, shape (n + d, 2)
        The chain's pixels and the d corners (not in chain order).
    """
    points = np.asarray(points, dtype=np.int64)
    nxt = np.roll(points, -1, axis=0) if closed else points[1:]
    cur = points if closed else points[:-1]
    step = nxt - cur
    diagonal = (step[:, 0] != 0) & (step[:, 1] != 0)
    corners = np.column_stack([nxt[diagonal, 0], cur[diagonal, 1]])
    if inside is not None:
        other = np.column_stack([cur[diagonal, 0], nxt[diagonal, 1]])
        swap = ~inside[corners[:, 1], corners[:, 0]] & inside[other[:, 1], other[:, 0]]
        corners[swap] = other[swap]
    return np.vstack([points, corners])


def draw_contours(shape, contours, inside=None):
    """Contours drawn as 1-px, 4-connected curves (see ``four_connected``, which takes
    ``inside``) into a bool image of ``shape`` (h, w)."""
    canvas = np.zeros(shape, dtype=bool)
    for c in contours:
        xy = four_connected(c, closed=True, inside=inside)
        canvas[xy[:, 1], xy[:, 0]] = True
    return canvas


def contour_dimension(mask, region=None, **options):
    """Box-counting dimension of the boundary of the True phase.

    The contours are found, drawn as 1-px curves and box-counted
    (:func:`analysis.boxcount.box_count_dimension`, which takes ``options``). Boundary pixels on
    the edge of the region (default: the whole image) are left out: that edge is where the
    image was cut, not an interface of the phase.

    Parameters
    ----------
    mask : ndarray, shape (h, w)
        The phase: nonzero pixels.
    region : ndarray of bool, shape (h, w), optional
        Where the phase is defined.

    Returns
    -------
    FractalFit
    """
    phase = _phase(mask, region)
    if not phase.any() or phase.all():
        raise ValueError("the image holds a single phase: it has no boundary to measure")
    curve = draw_contours(phase.shape, find_contours(phase), inside=phase)
    region = np.ones(phase.shape, bool) if region is None else np.asarray(region, dtype=bool)
    inner = cv2.erode(region.astype(np.uint8), np.ones((3, 3), np.uint8),
                      borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
    curve &= inner
    if not curve.any():
        raise ValueError("the phase has no boundary inside the region (or the image)")
    fit = box_count_dimension(curve, **options)
    return dataclasses.replace(fit, method="contours, " + fit.method)
