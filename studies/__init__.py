"""Parameter studies: yade-batch tables, the study runner, its backends and its report."""
