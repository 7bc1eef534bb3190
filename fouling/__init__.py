"""Fly-ash fouling deposits: DEM in YADE, porosity and fractal analysis.

This package is the ``fouling`` command line (``cli``, one module per command in ``commands``).
The YADE-free base (parameter schema, stability rule, errors, atomic files, the YADE launcher,
the deposit runner) lives in ``core/``, the analysis in ``analysis/``, the
references in ``validation/``; YADE scenes in ``yade_scripts/``.
"""

__version__ = "0.1.0"
