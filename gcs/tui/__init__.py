"""The operator's terminal UI (Textual): ``gcs tui --sitl`` or ``gcs tui --connect URL``.

``from gcs.tui.app import GcsApp, run_tui``. The app displays and dispatches: what the
operator may do to the vehicle (keep-alive, abort, start/stop, shutdown) is
:class:`gcs.runtime.operator.Operator`. Panels are in :mod:`gcs.tui.widgets`, what they
show in :mod:`gcs.tui.views`, profile edits in :mod:`gcs.tui.edits` and their inputs and
keys in :mod:`gcs.tui.editing`, the quit and help modals in :mod:`gcs.tui.screens`.
Importing this package does not import Textual.
"""
