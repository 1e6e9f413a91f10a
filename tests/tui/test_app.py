"""Pilot tests of the operator UI against the in-process simulator in lock step.

State is asserted on the app (selected controller, t_b, the mission) and, for safety, on
the SIMULATOR itself (armed flag, thruster PWMs), never on the app's belief alone.
"""

import asyncio
import math
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from gcs.profile import load_profile
from gcs.tui.screens import ConfirmQuit, HelpScreen

from .conftest import connected, fly_to, mission_at, press, sim_time_passes, submit, type_into, until

SIZE = (100, 30)


def said(app, text: str) -> bool:
    """The app told the operator ``text`` in one of its last few lines (vehicle STATUSTEXT
    may arrive in between, so not only the very last)."""
    return any(text in m for m in list(app.messages)[-6:])


def _depth_row(text: str) -> tuple[float, float, float]:
    m = re.search(r"depth m\s+(\S+)\s+(\S+)\s+(\S+)", text)
    assert m, text
    return tuple(float(v) for v in m.groups())


def _xi(text: str) -> float:
    m = re.search(r"xi (\S+)", text)
    assert m, text
    return float(m.group(1))


async def test_smcft_tb5_converges_and_the_panels_show_it(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        # pick ASMC then SMC-FT with the keys, then type t_b (7, then 5)
        await press(app, "2")
        await until(pilot, lambda: app.profile.controller.type == "asmc", "ASMC selected")
        assert app.profile.controller.t_b_s is None
        assert "ASMC" in app.query_one("#controller").plain
        await press(app, "3")
        await until(pilot, lambda: app.profile.controller.type == "smcft", "SMC-FT selected")
        for tb in ("7", "5"):
            await submit(app, "b", tb)  # returns once Enter handed the keys back to the commands
            assert app.profile.controller.t_b_s == float(tb), list(app.messages)[-3:]
        await press(app, "a")
        await until(pilot, lambda: app.simulator.armed, "the simulator to arm")
        await press(app, "s")

        # half-way to t_b the time-base generator is mid-way (0 < xi < 1)
        await mission_at(pilot, app, 2.5)
        app.refresh_panels()
        xi_half = _xi(app.query_one("#controller").plain)
        assert 0.05 < xi_half < 0.95, xi_half

        await until(pilot, lambda: app.mission.snapshot.t_s >= 5.0 + 5.0, "t = t_b + 5 s")
        app.refresh_panels()
        tel = app.query_one("#telemetry").plain
        ctrl = app.query_one("#controller").plain
        print(tel, ctrl, sep="\n")
        meas, ref, err = _depth_row(tel)
        assert abs(err) < 0.05, tel
        assert_allclose(meas - ref, err, atol=2e-3)  # rounding of three shown decimals
        # the panel's number is the simulator's truth (depth sensor noise ~1 mm, 50 Hz lag)
        assert abs(app.simulator.sim.depth_m - ref) < 0.05
        assert "SMC-FT" in ctrl and "t_b 5 s" in ctrl
        assert_allclose(_xi(ctrl), 1.0, atol=1e-3)
        assert app.mission.plan.controller_type == "smcft" and app.mission.plan.tb_s == 5.0
        assert "phase running" in tel
        assert app.query_one("#banner").plain == "SAFETY ok"
        loop = app.query_one("#loop").plain
        assert re.search(r"rate (\d+\.\d) Hz", loop) and "deadline misses" in loop
        assert str(app.mission.runlog.dir) in str(app.query_one("#logs").render())
        # the charts hold the last ~30 s of mission time, measured and reference
        chart = app.query_one("#depth-chart")
        assert len(chart.points) > 400 and chart.points[-1][0] == pytest.approx(app.mission.snapshot.t_s, abs=0.5)

        # end the mission: the profile disarms at the end
        await press(app, "e")
        await until(pilot, lambda: not app.mission_active(), "the mission to end")
        assert app.mission.phase == "done"
        assert app.simulator.armed is False


async def test_bad_tb_is_refused_with_the_reason_and_the_old_value_kept(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        assert app.profile.controller.t_b_s == 5.0
        for bad, why in (("-3", "expected a positive number"), ("abc", "expected a positive number"),
                         ("99", "longer than mission.duration_s (20 s)"), ("0.01", "shorter than two loop periods")):
            await type_into(app, "b", bad)
            fb = app.query_one("#feedback")
            await until(pilot, lambda fb=fb, why=why: why in str(fb.render()), f"the reason for {bad!r} as typed")
            assert str(fb.render()).startswith("refused") and fb.has_class("-bad")
            assert app.query_one("#tb").is_valid is False
            await press(app, "enter")
            await until(pilot, lambda: app.focused is None, "Enter")
            assert app.profile.controller.t_b_s == 5.0, bad
            assert any(why in m and "t_b stays 5 s" in m for m in app.messages), list(app.messages)[-4:]
            assert app.query_one("#tb").value == "5"
            assert "t_b 5 s" in app.query_one("#controller").plain

        # gains typed as key=value are validated the same way
        # (the gains the typed key does not name must stay as the shipped profile has them: read them
        # from the profile rather than restating its numbers, which the tuning changes, e.g. kd.yaw)
        kd0 = tuple(app.profile.controller.smc.kd)
        await submit(app, "g", "smc.kd.z=0")
        assert said(app, "refused") and app.profile.controller.smc.kd[2] == 150.0
        assert tuple(app.profile.controller.smc.kd) == kd0
        await submit(app, "g", "smc.kd.z=160 mission.duration_s=25")
        kd = app.profile.controller.smc.kd
        assert kd[2] == 160.0 and app.profile.mission.duration_s == 25.0
        assert [k for i, k in enumerate(kd) if i != 2] == [k for i, k in enumerate(kd0) if i != 2], (kd0, kd)
        shipped = load_profile(Path(__file__).parents[2] / "profiles" / "tuned-smcft-50hz.yaml").controller.smc.kd
        assert kd[3] == shipped[3] and kd[5] == shipped[5]   # roll and yaw as the profile ships them

        # PID needs gains this profile lacks: refused with the parser's reason, SMC-FT kept
        await press(app, "1")
        await until(pilot, lambda: said(app, "PID refused"), "the PID refusal")
        assert app.profile.controller.type == "smcft"
        assert said(app, "controller.pid: required")

        # a profile path that does not parse keeps the old profile
        await submit(app, "p", "/nonexistent.yaml")
        assert said(app, "profile refused") and app.profile.name == "tuned-smcft-50hz"


async def test_abort_from_the_help_screen_leaves_the_simulator_disarmed_and_neutral(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 3.0, arm_first=True)
        # the vertical thrusters are working at this point
        assert np.any(np.abs(np.asarray(app.simulator.sim.pwm_us) - 1500) > 25)
        await press(app, "question_mark")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen), "the help screen")
        await press(app, "escape")  # ABORT from a modal screen
        await until(pilot, lambda: not app.mission_active(), "the mission to stop")
        await sim_time_passes(pilot, app, 0.5)
        assert app.simulator.armed is False
        assert_array_equal(np.asarray(app.simulator.sim.pwm_us), 1500.0)
        assert app.mission.supervisor.latched_reason == "operator ABORT"
        assert isinstance(app.screen, HelpScreen)  # abort did not need the screen closed
        await press(app, "question_mark")
        await until(pilot, lambda: not isinstance(app.screen, HelpScreen), "the help to close")
        app.refresh_panels()
        banner = app.query_one("#banner")
        assert banner.has_class("-alarm") and "operator ABORT" in banner.plain
        # a restart is refused while latched
        await press(app, "r")
        await until(pilot, lambda: said(app, "no mission running"), "the restart refusal")


async def test_quit_while_armed_asks_no_keeps_running_yes_disarms(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        await press(app, "a")
        await until(pilot, lambda: app.simulator.armed, "the simulator to arm")
        # held armed with no mission: the neutral keep-alive beats ArduSub's 3 s pilot-input failsafe
        await sim_time_passes(pilot, app, 5.0)
        assert app.simulator.armed is True
        assert_array_equal(np.asarray(app.simulator.sim.pwm_us), 1500.0)

        await press(app, "q")
        await until(pilot, lambda: isinstance(app.screen, ConfirmQuit), "the quit dialog")
        await press(app, "n")
        await until(pilot, lambda: not isinstance(app.screen, ConfirmQuit), "the dialog to close")
        await sim_time_passes(pilot, app, 1.0)
        assert app.is_running and app.simulator.armed is True
        assert said(app, "quit cancelled")

        await press(app, "q")
        await until(pilot, lambda: isinstance(app.screen, ConfirmQuit), "the quit dialog again")
        await press(app, "y")
        await until(pilot, lambda: not app.is_running, "the app to exit")
    assert app.simulator.armed is False
    assert_array_equal(np.asarray(app.simulator.sim.pwm_us), 1500.0)
    assert app.return_code == 0


async def test_quit_during_a_mission_aborts_it_and_disarms(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await connected(pilot, app)
        await press(app, "s")  # the profile arms by itself
        await mission_at(pilot, app, 2.0)
        await press(app, "ctrl+q")
        await until(pilot, lambda: isinstance(app.screen, ConfirmQuit), "the quit dialog")
        await press(app, "y")
        await until(pilot, lambda: not app.is_running, "the app to exit")
    assert app.mission.supervisor.latched_reason == "operator quit"
    assert app.simulator.armed is False
    assert_array_equal(np.asarray(app.simulator.sim.pwm_us), 1500.0)


async def test_leaving_the_app_any_way_leaves_the_vehicle_disarmed(tuned_profile, make_app):
    """The test harness closing the app mid-mission (as an exception would) still disarms."""
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 2.0)
        assert app.simulator.armed is True
    assert app.simulator.armed is False
    assert not math.isnan(app.mission.snapshot.t_s)


async def test_differentiator_toggle_and_command_palette_entries(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        assert app.profile.differentiator.type == "levant"
        await press(app, "d")
        await until(pilot, lambda: app.profile.differentiator.type == "euler", "Euler selected")
        assert "euler" in app.query_one("#controller").plain
        await press(app, "d")
        await until(pilot, lambda: app.profile.differentiator.type == "levant", "Levant selected")
        titles = {c.title for c in app.get_system_commands(app.screen)}
        assert {"ABORT", "Arm", "Disarm", "Start mission", "End mission", "Restart convergence",
                "Controller PID", "Controller ASMC", "Controller SMC-FT", "Load profile"} <= titles
        await press(app, "question_mark")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen), "the help screen")
        assert "ABORT" in str(app.screen.query_one("#help-keys").render())
        await press(app, "q")  # on the help screen q closes it, it does not quit
        await until(pilot, lambda: not isinstance(app.screen, HelpScreen), "the help to close")
        assert app.is_running


async def test_new_tb_and_restart_convergence_during_a_mission(tuned_profile, make_app):
    app = make_app(tuned_profile)
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 6.0)
        await submit(app, "b", "3")
        m = app.mission
        assert app.profile.controller.t_b_s == 3.0
        assert m.plan.tb_s == 5.0 and m.t0_controller == 0.0  # typing alone changes nothing in flight
        assert said(app, "r restarts the convergence")
        await press(app, "r")
        await until(pilot, lambda: m.t0_controller > 0.0, "the controller to restart")
        t0 = m.t0_controller
        assert m.plan.tb_s == 3.0 and t0 >= 6.0
        await until(pilot, lambda: m.snapshot.t_s >= t0 + 1.0, "t0 + 1 s")
        app.refresh_panels()
        ctrl = app.query_one("#controller").plain
        assert "t_b 3 s" in ctrl
        assert 0.0 < _xi(ctrl) < 0.95  # the time-base generator runs again from 0
        await until(pilot, lambda: m.snapshot.t_s >= t0 + 3.5, "t0 + t_b + 0.5 s")
        app.refresh_panels()
        assert_allclose(_xi(app.query_one("#controller").plain), 1.0, atol=1e-3)
        assert abs(_depth_row(app.query_one("#telemetry").plain)[2]) < 0.05
        await press(app, "e")
        await until(pilot, lambda: not app.mission_active(), "the mission to end")
    assert app.simulator.armed is False


class _Boom(RuntimeError):
    pass


async def test_an_exception_in_the_ui_still_leaves_the_vehicle_disarmed(tuned_profile, make_app):
    app = make_app(tuned_profile)
    with pytest.raises(_Boom):
        async with app.run_test(size=SIZE) as pilot:
            await fly_to(pilot, app, 2.0)
            assert app.simulator.armed is True

            def boom():
                raise _Boom("a bug in a panel")

            app._refresh_panels = boom  # the next 4 Hz refresh crashes the app
            await until(pilot, lambda: not app.is_running, "the app to die", wall_s=10.0)
    assert app.simulator.armed is False
    assert_array_equal(np.asarray(app.simulator.sim.pwm_us), 1500.0)


def _exits_seen(app) -> list[tuple[int | None, bool, bool]]:
    """Each ``app.exit`` call as (return code, simulator armed, thrusters neutral) at the call."""
    seen: list[tuple[int | None, bool, bool]] = []
    exit_ = app.exit

    def exit(result=None, return_code=0, message=None):
        pwm = np.asarray(app.simulator.sim.pwm_us)
        seen.append((return_code, bool(app.simulator.armed), bool(np.all(pwm == 1500.0))))
        exit_(result, return_code, message)

    app.exit = exit
    return seen


async def test_a_signal_mid_mission_disarms_before_the_app_exits_with_1(tuned_profile, make_app):
    """SIGHUP/SIGTERM: the vehicle's whole shutdown runs before the app is asked to exit, so
    nothing in Textual's teardown (which a hung-up terminal can block) stands before it."""
    app = make_app(tuned_profile)
    seen = _exits_seen(app)
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 2.0)
        assert app.simulator.armed is True
        app.leave_on_signal("SIGTERM")  # as the loop's signal handler calls it
        await until(pilot, lambda: bool(seen), "the app to be asked to exit")
    assert seen[0] == (1, False, True)
    assert app.mission.supervisor.latched_reason == "SIGTERM"


async def test_a_signal_during_a_quit_waits_for_its_disarm(tuned_profile, make_app):
    """The second shutdown (the signal's) waits for the first (the quit's) instead of returning
    at once and letting the app exit with the disarm still on its way. Both end together; which
    of the two exits Textual still runs once the other has begun the app's teardown is a race
    (a CI run saw one only), so every exit that is called is checked, and the signal's return."""
    app = make_app(tuned_profile)
    seen = _exits_seen(app)
    at_signal: list[tuple[bool, bool]] = []
    signal_returned: list[tuple[bool, bool]] = []  # (armed, neutral) as each shutdown but the quit's returned
    shutdown = app.shutdown_vehicle

    async def quit_then_signal(reason: str = "operator quit") -> None:
        if reason != "operator quit":
            await shutdown(reason)
            signal_returned.append((bool(app.simulator.armed), bool(np.all(np.asarray(app.simulator.sim.pwm_us)
                                                                            == 1500.0))))
            return
        first = asyncio.ensure_future(shutdown(reason))
        await asyncio.sleep(0)  # the quit's shutdown has begun
        at_signal.append((app.operator.closed, bool(app.simulator.armed)))
        app.leave_on_signal("SIGHUP")
        await first

    app.shutdown_vehicle = quit_then_signal
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 2.0)
        await press(app, "ctrl+q")
        await until(pilot, lambda: isinstance(app.screen, ConfirmQuit), "the quit dialog")
        await press(app, "y")
        await until(pilot, lambda: signal_returned and seen, "the signal's shutdown to return and an exit")
    assert at_signal == [(True, True)]  # the signal came while the quit was disarming
    # ...and its shutdown (and any later one, the app's own at teardown) returned only after that disarm
    assert signal_returned and all(r == (False, True) for r in signal_returned), signal_returned
    assert seen and {code for code, _, _ in seen} <= {0, 1}
    assert all(not armed and neutral for _, armed, neutral in seen), seen


async def test_a_hold_takes_a_new_target_typed_in_flight_and_refuses_one_outside_the_envelope(tmp_path, make_app):
    hold = load_profile(Path(__file__).resolve().parents[2] / "profiles/hold-smcft-50hz.yaml",
                        overrides={"logging.dir": str(tmp_path / "runs"), "sim.boot_elapsed_s": 30.0})
    app = make_app(hold)
    async with app.run_test(size=SIZE) as pilot:
        await fly_to(pilot, app, 3.0)
        m = app.mission
        h = m.history
        assert abs(float(h["eta_d"][0][2]) - float(h["eta"][0][2])) < 1e-9  # anchored where it was measured
        assert float(m.snapshot.eta_d[2]) == float(h["eta_d"][0][2])  # and held there
        # (looked for in the last 40 lines: the vehicle's in-flight yaw alignment says ~20
        # STATUSTEXTs from ~3.1 s after arming, which can push a line out of the last few)
        await submit(app, "t", "depth=5 tb=3")
        assert any("refused: depth target 5 m is outside the envelope" in x for x in list(app.messages)[-40:])
        await submit(app, "t", "depth=0.4 tb=3")
        assert any("target depth 0.40 m: from the next step, reached by t_b = 3 s" in x
                   for x in list(app.messages)[-40:])
        await until(pilot, lambda: m.t0_controller > 3.0, "the convergence to restart on it")
        t0 = m.t0_controller
        await until(pilot, lambda: m.snapshot.t_s >= t0 + 3.5, "t0 + t_b + 0.5 s")
        assert float(m.snapshot.eta_d[2]) == 0.4
        assert abs(float(m.snapshot.eta[2]) - 0.4) < 0.02
        await press(app, "e")  # a hold ends when the operator ends it
        await until(pilot, lambda: not app.mission_active(), "the mission to end")
    assert app.simulator.armed is False
