"""Reproduce the paper's evidence: batch comparisons (``gcs compare``) and reports (``gcs report``).

Modules
-------
runs
    Read a run directory into arrays, from ``telemetry.csv`` or from ``mission.tlog`` alone.
metrics
    The report's numbers recomputed from those arrays (RMSE windows of NOTES 7, eq. 40).
paper
    The paper's published table and gains, and the labels "paper gains, read as SI" /
    "tuned in the simulator".
build
    ``report.md``, ``summary.json`` and the figures of a set of runs; ``report_from_dirs``.
figures
    The PNG figures (matplotlib, optional extra ``report``).
compare
    Dry-run profiles x t_b sweep x seeds in parallel processes; ``run_compare``..

Usage::

    from gcs.report.build import build_report
    from gcs.report.runs import find_run_dirs, load_run
    runs = [load_run(d) for d in find_run_dirs(["reports/compare-.../runs"])]
    build_report(runs, "reports/mine")
"""
