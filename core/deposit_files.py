"""The files of a deposit folder: what a run writes and what ``fouling analyze`` adds to it.

The deposit runner (``core.rundeposit``) replaces with ``--force`` only a folder holding nothing
else; the analysis (``analysis.analyze``) names its figures from here.
"""

# The PNG figures of the analysis of one deposit.
FIGURES = ("section.png", "boxcount_pore_contour.png", "surface_profile.png",
           "boxcount_surface_profile.png", "porosity_vs_distance.png")
# Every file a deposit folder may hold: a finished, stopped or failed run's, and the analysis.
DEPOSIT_FILES = ("packing.csv", "scene.json", "deposit.vtk", "target.vtk", "yade.log",
                 "last_state.csv", "analysis.json") + FIGURES
