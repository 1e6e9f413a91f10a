"""A turn seen on a vehicle decides its next pre-dive check (issue 21 item 6), on the
embedded simulator given a yaw drag like ArduPilot SITL's submarine (4.5x Wu's N_r|r|):
fly once -> the run's turn is fitted and kept -> the check refuses the t_b the vehicle
cannot hold, offering the smallest one that holds -> flown at that t_b, it holds."""

from __future__ import annotations

import math

from gcs import measured
from gcs.control.predict import predict_tb
from gcs.runtime.build import build_controller, build_reference
from gcs.runtime.runner import dry_run
from gcs.study.verdict import judge_run

from .conftest import tuned

DRAG = {"sim.vehicle.quadratic_damping": [-18.18, -21.66, -36.99, -1.55, -1.55, -7.0], "sim.initial_yaw_deg": 174.0}
#: the simulator reports no hardware id: its measurements are kept by its sysid
SIM_KEY = measured.vehicle_key(None, 1)


def _draggy(**more):
    return tuned(**{k.replace(".", "__"): v for k, v in DRAG.items()}, **more)


def test_without_a_measured_turn_the_check_says_it_used_the_nominal_plant():
    from .conftest import check

    c = check(_draggy()).line("start heading")
    assert c.level == "ok" and "nominal plant: no turn measured on this vehicle yet" in c.seen, c.line()


def test_a_turn_measured_in_one_run_refuses_the_tb_it_cannot_hold_and_the_tb_offered_holds(tmp_path):
    from .conftest import check

    first = dry_run(_draggy(), tmp_path / "first")
    v = judge_run(first.run_dir)
    assert not v.yaw.in_band_by(1.1 * 5.0)  # the shipped t_b = 5 s does not hold on this plant
    line = measured.remember_run(SIM_KEY, first.run_dir)
    assert line.startswith("heading authority measured: ") and (first.run_dir / "authority.json").is_file()
    fit = measured.load(SIM_KEY)[0]["heading"].fit
    assert 6.0 < fit.model.quadratic_damping < 8.0  # the simulator's 7.0, from the app's own data

    # the prediction flies the run again: its error at and after t_b as the simulator flew it
    prof = _draggy()
    e = first.mission.history
    eta0 = e["eta"][0]
    ref = build_reference(prof, eta0)[5]
    e0 = math.remainder(float(eta0[5] - ref.sample(0.0)[0]), 2 * math.pi)
    p = predict_tb(build_controller(prof.controller), fit.model, e0, 5.0, rate_hz=50.0, delay_s=fit.delay_s,
                   reference=ref)
    assert abs(math.degrees(p.max_after - v.yaw.max_after)) < 1.5, (math.degrees(p.max_after),
                                                                     math.degrees(v.yaw.max_after))

    c = check(_draggy()).line("start heading")
    assert c.level == "fail" and "t_b = 5 s cannot hold on this vehicle's measured yaw" in c.seen, c.line()
    assert "kept under sysid 1" in c.seen  # said: no hardware id, so shared by sysid
    offered = float(c.action.split("choose t_b >= ")[1].split(" s")[0])
    assert 5.0 < offered < 15.0 and f"gcs vehicle forget {SIM_KEY}" in c.action

    ok = check(_draggy(controller__t_b_s=offered)).line("start heading")
    assert ok.level == "ok" and "holds on this vehicle's measured yaw" in ok.seen, ok.line()
    flown = judge_run(dry_run(_draggy(controller__t_b_s=offered), tmp_path / "offered").run_dir)
    assert flown.yaw.in_band_by(1.1 * offered) and math.degrees(flown.yaw.rmse) < 1.0, flown.yaw

    assert measured.forget(SIM_KEY)
    assert check(_draggy()).line("start heading").level == "ok"  # back to the nominal plant
