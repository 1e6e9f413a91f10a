"""Firmware-in-the-loop tests: run only where ``ARDUSUB_SITL_RUN`` names a run.sh (CI has no
firmware: they are skipped there, with that reason)."""

from __future__ import annotations

import pytest

from tests.firmware.harness import ENV, run_script


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if run_script() is not None:
        return
    skip = pytest.mark.skip(reason=f"no ArduSub SITL firmware ({ENV} does not name an executable run.sh)")
    for item in items:
        if item.get_closest_marker("firmware"):
            item.add_marker(skip)
