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


def draw_contours(shape, contours):
    """Contours drawn as 1-px, 8-connected curves into a bool image of ``shape`` (h, w)."""
    canvas = np.zeros(shape, dtype=np.uint8)
    cv2.drawContours(canvas, [np.asarray(c, dtype=np.int32).reshape(-1, 1, 2) for c in contours],
                     -1, 1, thickness=1)
    return canvas.astype(bool)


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
    curve = draw_contours(phase.shape, find_contours(phase))
    region = np.ones(phase.shape, bool) if region is None else np.asarray(region, dtype=bool)
    inner = cv2.erode(region.astype(np.uint8), np.ones((3, 3), np.uint8),
                      borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
    curve &= inner
    if not curve.any():
        raise ValueError("the phase has no boundary inside the region (or the image)")
    fit = box_count_dimension(curve, **options)
    return dataclasses.replace(fit, method="contours, " + fit.method)
