"""The Link panel shows requested vs seen stream rates and the other station on the link, and
the operator is told once when another station slows the streams (issue 13)."""

import asyncio
import re

from tests.app.other_station import OtherStation

from .conftest import fly_to, mission_at, press, until

SIZE = (100, 30)


def _rate(text: str, name: str) -> tuple[float, float]:
    m = re.search(rf"{name} (\S+)/(\S+)", text)
    assert m, text
    return float(m.group(1)), float(m.group(2))


async def test_link_panel_shows_rates_and_the_station_slowing_them(tuned_profile, make_app):
    station = OtherStation(rate_hz=4, every_s=0.1, start_s=6.0)  # a tug of war from 6 s after arming
    app = make_app(tuned_profile)
    task = asyncio.get_running_loop().create_task(station.run(app.session, app.simulator))
    try:
        async with app.run_test(size=SIZE) as pilot:
            await fly_to(pilot, app, 2.5, arm_first=True)
            app.refresh_panels()
            link = app.query_one("#link").plain
            seen, asked = _rate(link, "ATT")
            assert asked == 50 and seen >= 45, link
            assert _rate(link, "SP2")[1] == 50 and "+ GCS sysid 255 compid 230" in link
            # 2 s into the tug of war: slowed, not yet stopped (the rate stop comes rate_restore_s later)
            await mission_at(pilot, app, 8.0)
            app.refresh_panels()
            link = app.query_one("#link").plain
            seen, asked = _rate(link, "ATT")
            assert seen < 25 and asked == 50, link
            notes = [m for m in app.messages if "stream rates:" in m]
            assert len(notes) == 1 and "ATTITUDE at" in notes[0] and "GCS sysid 255 compid 230" in notes[0]
            await press(app, "e")
            await until(pilot, lambda: not app.mission_active(), "the mission to end")
    finally:
        task.cancel()
