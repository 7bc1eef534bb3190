"""Fly-ash fouling deposits: DEM in YADE, porosity and fractal analysis.

This package holds the parameter schema (standard library only, imported by the YADE scripts
too) and the ``fouling`` command line. The analysis lives in ``analysis/``, the references in
``validation/``; YADE scenes in ``yade_scripts/``.
"""

__version__ = "0.1.0"
