"""The operator's terminal UI (Textual): ``gcs tui --sitl`` or ``gcs tui --connect URL``.

``from gcs.tui.app import GcsApp, run_tui``. Panels are in :mod:`gcs.tui.widgets`, what
they show in :mod:`gcs.tui.views`, profile edits in :mod:`gcs.tui.edits`, the quit and
help modals in :mod:`gcs.tui.screens`. Importing this package does not import Textual.
"""
