"""Session-wide setup of the test suite, as the entry points (``gcs``, ``python -m sitl``) do it."""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    # Process-wide: the MAVLink 2 ardupilotmega dialect for every mavutil the tests open
    # (reading tlogs, a second GCS), set once here instead of by importing gcs.link.codec.
    from gcs.link.codec import use_mavlink2

    use_mavlink2()


@pytest.fixture(autouse=True)
def _own_vehicle_memory(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """What runs measure of a vehicle (gcs.measured) goes to a directory of the test's own,
    never the developer's ~/.local/state, and no test sees another's."""
    monkeypatch.setenv("BLUEROV_GCS_STATE_DIR", str(tmp_path_factory.mktemp("vehicle-memory")))
