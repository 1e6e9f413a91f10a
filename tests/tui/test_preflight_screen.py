"""The preflight checklist in the TUI (a real Textual app driven by its Pilot, on the
lock-step simulator): it runs on connect, a failing check opens the checklist, blocks ``s``
with its reason and stays on the main screen; ``r`` in the checklist runs it again."""

from dataclasses import replace

from gcs.tui.screens import ChecklistScreen

from .conftest import connected, press, until

SIZE = (110, 34)


def said(app, text: str) -> bool:
    return any(text in m for m in list(app.messages)[-12:])


async def test_a_failing_check_blocks_start_until_the_vehicle_is_fixed(tuned_profile, make_app):
    # depth from LOCAL_POSITION_NED on a stock vehicle (no DVL): the preflight must fail
    profile = replace(tuned_profile, sim=replace(tuned_profile.sim, positioning=False, boot_elapsed_s=30.0),
                      mission=replace(tuned_profile.mission, depth_source="local_position_ned"))
    app = make_app(profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        await until(pilot, lambda: isinstance(app.screen, ChecklistScreen), "the checklist to open by itself")

        def rows() -> str:
            found = app.screen.query("#checklist-rows")  # empty until the screen has composed
            return str(found.first().render()) if found else ""
        await until(pilot, lambda: "FAIL" in rows(), "the checklist's rows")
        rows = rows()
        assert "FAIL signal LOCAL_POSITION_NED: no LOCAL_POSITION_NED (stock vehicle, no DVL" in rows
        assert "-> set mission.depth_source:" in rows and "OK   vehicle: ArduSub 4.7.0-dev" in rows
        await press(app, "k")
        await until(pilot, lambda: not isinstance(app.screen, ChecklistScreen), "k to close the checklist")

        line = app.query_one("#preflight")
        app.refresh_panels()
        assert line.display and line.has_class("-bad")
        assert "PREFLIGHT FAIL — signal LOCAL_POSITION_NED" in str(line.render())
        await press(app, "s")
        await until(pilot, lambda: said(app, "start refused: preflight: signal LOCAL_POSITION_NED"), "the refusal")
        assert app.mission is None and not app.simulator.armed
        app.refresh_panels()
        assert line.display and line.has_class("-bad")  # still in view after the refusal

        # the vehicle gets its DVL; the operator runs the checks again from the checklist
        app.simulator.positioning = True
        await press(app, "k")
        await until(pilot, lambda: isinstance(app.screen, ChecklistScreen), "k to open the checklist")
        first = app.operator.preflight_obs
        await press(app, "r")
        await until(pilot, lambda: app.operator.preflight_obs is not first and not app.operator.preflight_running(),
                    "the checks to run again")
        app.screen.refresh_rows()
        assert "OK   signal LOCAL_POSITION_NED" in str(app.screen.query_one("#checklist-rows").render())
        await press(app, "enter")
        await until(pilot, lambda: not isinstance(app.screen, ChecklistScreen), "Enter to close the checklist")
        app.refresh_panels()
        assert not line.has_class("-bad") and "0 fail" in str(line.render())
        await press(app, "s")
        await until(pilot, lambda: app.mission is not None, "the mission to start")


async def test_passing_checks_stay_out_of_the_way(tuned_profile, make_app):
    app = make_app(replace(tuned_profile, sim=replace(tuned_profile.sim, boot_elapsed_s=30.0)))
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        assert app.operator.preflight_checks is not None
        app.refresh_panels()
        assert not isinstance(app.screen, ChecklistScreen)
        line = app.query_one("#preflight")
        assert line.display and not line.has_class("-bad") and "24 ok, 0 warn, 0 fail" in str(line.render())
