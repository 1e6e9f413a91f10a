"""Session-wide setup of the test suite, as the entry points (``gcs``, ``python -m sitl``) do it."""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    # Process-wide: the MAVLink 2 ardupilotmega dialect for every mavutil the tests open
    # (reading tlogs, a second GCS), set once here instead of by importing gcs.link.codec.
    from gcs.link.codec import use_mavlink2

    use_mavlink2()
