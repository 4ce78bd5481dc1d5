"""`hil tune`: tuning a cueing configuration for vestibular fidelity under the hard constraints.

An Optuna study (DIR/tune.sqlite, resumable) whose trials are evaluated on the Dask cluster of
`hil campaign`: the file (spec), one trial's evaluation (objective), the loop (driver), the
Pareto front and the chosen trial (front), the report and tuned.yaml (report), the command
(commands). docs/tuning.md.
"""
