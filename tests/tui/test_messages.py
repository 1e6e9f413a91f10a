"""What the operator reads: every message past the 200 the runtime's lists keep, and the
reason a mission ended, which later messages must not push off the screen."""

import logging

from gcs.link.codec import Codec, mavlink

from .conftest import connected, press, until

SIZE = (100, 30)


def statustext(text: str) -> bytes:
    """A STATUSTEXT frame as the vehicle (sysid 1, compid 1) sends it."""
    return Codec(1, 1).encode(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, text.encode(), 0, 0))


def status_line(app) -> str:
    return str(app.query_one("#status").render())


async def test_the_201st_and_250th_messages_reach_the_screen(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        for i in range(1, 251):
            app.session.note(f"note {i}")
            if i in (201, 250):
                await until(pilot, lambda i=i: f"session: note {i}" in status_line(app), f"note {i} on screen")
        for i in range(1, 251):
            app.session.link.feed(statustext(f"st {i}"))
            if i in (201, 250):
                await until(pilot, lambda i=i: f"vehicle: st {i}" in status_line(app), f"statustext {i} on screen")
        assert len(app.session.notes) == 200 and len(app.session.vehicle.tm.statustext) == 200
        assert {"vehicle: st 201", "vehicle: st 250"} <= set(app.messages)


async def test_why_the_mission_ended_stays_until_the_operator_dismisses_it(tuned_profile, make_app):
    # a mission that refuses to fly: the freshly booted vehicle's EKF is not ready within the
    # profile's (tiny) ready timeout. (A missing depth source no longer gets that far: the
    # preflight on connect fails and blocks the start, tests/tui/test_preflight_screen.py.)
    from dataclasses import replace

    assert tuned_profile.sim.boot_elapsed_s == 0.0
    profile = replace(tuned_profile, mission=replace(tuned_profile.mission, ready_timeout_s=0.2))
    app = make_app(profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        ended = app.query_one("#ended")
        assert not ended.display
        await press(app, "s")
        await until(pilot, lambda: ended.display, "the end reason")
        assert "mission failed: the vehicle's EKF is not ready after 0.2 s" in str(ended.render())
        for i in range(20):
            app.session.link.feed(statustext(f"Disarming motors {i}"))
        await until(pilot, lambda: "Disarming motors 19" in status_line(app), "the vehicle's messages")
        app.refresh_panels()
        assert ended.display and "EKF is not ready after 0.2 s" in str(ended.render())
        await press(app, "x")
        await until(pilot, lambda: not ended.display, "the dismiss key to clear it")
        app.refresh_panels()
        assert not ended.display


async def test_app_warnings_reach_the_screen_and_the_root_handlers_stay(tuned_profile, make_app):
    from gcs.tui.app import logging_into

    root = logging.getLogger()
    before = list(root.handlers)
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        with logging_into(app.log_records):
            assert root.handlers == before
            logging.getLogger("gcs.runtime.mission").warning("a warning from the app")
            await until(pilot, lambda: "warning: a warning from the app" in status_line(app), "the warning")
    assert root.handlers == before and not logging.getLogger("gcs").handlers
    assert logging.getLogger("gcs").propagate is True
