"""The repository's root folder, found once: the scripts, studies and docs are read from it."""

import os

# core/ sits at the repository's root
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
