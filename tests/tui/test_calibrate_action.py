"""The surface calibration from the TUI's checklist (a real Textual app driven by its Pilot, on
the lock-step simulator): a vehicle powered on at 0.3 m fails the start-depth check with the
calibration reason once it has floated up; ``c`` in the checklist calibrates, the checks run
again and pass; armed, ``c`` is refused without a command sent."""

from dataclasses import replace

from gcs.tui.screens import ChecklistScreen

from .conftest import checked, connected, press, sim_time_passes, until

SIZE = (110, 34)


def said(app, text: str) -> bool:
    return any(text in m for m in list(app.messages)[-12:])


def _start_depth(app):
    checks = app.operator.checks_for(app.profile) or []
    return next((c for c in checks if c.name == "start depth"), None)


async def test_c_in_the_checklist_calibrates_a_vehicle_booted_at_depth(tuned_profile, make_app):
    profile = replace(tuned_profile, sim=replace(tuned_profile.sim, boot_depth_m=0.3, initial_depth_m=0.3,
                                                 boot_elapsed_s=0.0))
    app = make_app(profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        await until(pilot, lambda: isinstance(app.screen, ChecklistScreen), "the checklist to open by itself")
        first = _start_depth(app)
        assert first is not None and first.level == "fail" and "calibrated" in first.seen, first
        assert "gcs calibrate-surface" in first.action
        await sim_time_passes(pilot, app, 15.0)  # floated up and settled at the surface
        obs = app.operator.preflight_obs
        await press(app, "c")
        await until(pilot, lambda: said(app, "calibrated at the surface: BARO2_GND_PRESS"), "the calibration", 60.0)
        await until(pilot, lambda: app.operator.preflight_obs is not obs and not app.operator.preflight_running(),
                    "the checks to run again", 60.0)
        again = _start_depth(app)
        assert again.level == "ok" and "calibrated" not in again.seen, again
        assert app.simulator.baro_saved_pa is not None
        assert abs(app.session.vehicle.depth("scaled_pressure2").value) < 0.02


async def test_c_is_refused_while_armed(tuned_profile, make_app):
    profile = replace(tuned_profile, sim=replace(tuned_profile.sim, boot_elapsed_s=30.0))
    app = make_app(profile)
    async with app.run_test(size=SIZE) as pilot:
        await checked(pilot, app)
        await press(app, "a")
        await until(pilot, lambda: app.simulator.armed and app.session.vehicle.tm.armed, "the vehicle to arm")
        await press(app, "k")
        await until(pilot, lambda: isinstance(app.screen, ChecklistScreen), "k to open the checklist")
        await press(app, "c")
        await until(pilot, lambda: said(app, "calibrate refused: the vehicle is armed"), "the refusal")
        assert app.simulator.baro_saved_pa is None
