"""Sub-commands of the ``fouling`` CLI, one module each."""
