"""The app's control runtime: mission sequence, control loop, dry runs.

    from gcs.runtime import Mission, dry_run, run_live
"""
