"""Figure 7: the vehicle reboots mid-mission (time_boot_ms restarts at 0, heartbeat sequence
restarts, mode MANUAL, disarmed) → detected, the mission stops safely and never re-arms it.

Simulated by swapping the ArduSubVehicle behind the SimTransport and the SimClock for a
fresh one (a new boot) at mission t = 6 s."""

import numpy as np

from gcs.runtime.runner import make_simulator

from .conftest import at_mission_time, fly_sim, is_neutral

REBOOT_AT_S = 6.0


def test_reboot_is_detected_and_the_mission_stops_neutral(profile, tmp_path):
    prof = profile(mission__duration_s=15.0)
    period = 1.0 / prof.loop.rate_hz
    swap = {}

    async def reboot(fl):
        await at_mission_time(fl, REBOOT_AT_S)
        tr = fl.transport
        inner = getattr(tr, "inner", tr)
        old = inner.vehicle
        new = make_simulator(prof)
        while len(new.links) <= inner.link_id:  # the same link number as the app's connection
            new.add_link()
        fl.spy_vehicle(new)
        inner.vehicle = new
        fl.clock.vehicle = new
        swap.update(i=len(fl.truth), t=fl.clock.now(), old_time_s=old.time_s, old_armed=old.armed, new=new)

    fl = fly_sim(prof, operator=reboot, out_dir=tmp_path)
    m = fl.mission
    t_swap = swap["t"]
    ev = [(t, s) for t, s in m.supervisor.events if "reboot" in s]
    t_det = ev[0][0]
    mcs = fl.manual_controls()
    after = [(t, mc) for t, mc in mcs if t >= t_det]
    moving_between = [(t, mc) for t, mc in mcs if t_swap <= t < t_det and not is_neutral(mc)]
    new = swap["new"]
    tv, depth, armed, fs, pwm = fl.truth_arrays()
    print(f"\nFIG 7 vehicle rebooted at mission t = {t_swap - m.t_start:.2f} s "
          f"(old boot time {swap['old_time_s']:.2f} s, "
          f"armed {swap['old_armed']}): detected at {t_det - m.t_start:.2f} s ({1e3 * (t_det - t_swap):.0f} ms later); "
          f"{len(moving_between)} non-neutral commands before detection (to a disarmed vehicle), "
          f"{len(after)} commands after it, all neutral: {all(is_neutral(mc) for _, mc in after)}; "
          f"end {fl.res.reason!r}; new vehicle armed {new.armed}, mode {new.mode}, reboots counted {m.vehicle.reboots}")
    assert swap["old_armed"]
    assert "reboot" in fl.res.reason
    assert 0 < t_det - t_swap <= 2 * period + 0.011  # first new-boot sample, then the next step
    assert after and all(is_neutral(mc) for _, mc in after)
    assert not new.armed, "the app re-armed a vehicle that had rebooted"
    assert len(pwm[swap['i']:]) > 0 and np.all(pwm[swap['i']:] == 1500)  # the new boot never moved
    assert m.vehicle.reboots == 1
