"""Parameter studies in layers: the yade-batch table (table), the study folder and one row's run
(rows), where rows run (backends), summary.csv and report.html (report), the study (runner)."""
