"""Analysis of packings on numpy arrays: sections, porosity, contours, fractal dimension (no YADE)."""
