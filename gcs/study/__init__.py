"""Studies over many dry runs: ``gcs sweep`` (a grid of profile values x seeds) and ``gcs tune``
(Optuna's search of a controller's gains), on local processes or a Dask cluster.

Modules
-------
pool
    The one job runner (local processes, this process, or ``dask.distributed``), shared
    with ``gcs compare``.
flight
    One dry run as a task: a validated profile in, a summary row out.
limitcycle
    The limit-cycle detector (pure).
grid
    ``--vary KEY=V1,V2`` (relative ``xF`` values) and the grid of combinations.
sweep
    ``gcs sweep``: summary.json, report.md, the runs.
space, tune
    ``gcs tune``: the search space per controller, the objective, the study.
commands
    The two subcommands' arguments.
"""
