"""The app's control runtime: mission sequence, control loop, dry runs.

    from gcs.runtime.runner import dry_run, run_live

``build`` turns a profile into the loop's stages (``stages``: telemetry -> estimator ->
reference -> controller -> supervisor -> allocator -> output); ``mission`` runs them once
per period and hands each step's frozen ``record.StepRecord`` to its observers;
``runner`` and ``fleet`` are the entry points (``process`` holds what they set once per
process).
"""
