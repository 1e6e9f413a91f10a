"""The sample-synchronous loop steps in the handler of the attitude: the command is written
before the transport's callback returns, before the frames after the ATTITUDE in the same
bytes are handled."""

import asyncio

from gcs.runtime.runner import dry_run_async

from .conftest import frames_of


def _fly(prof, tmp_path):
    """Fly ``prof`` in lock step; per step: (trigger, clock s, inside a delivery carrying an
    ATTITUDE, the MANUAL_CONTROLs written so far inside such deliveries). ``state["at_write"]``
    gets, per command written inside such a delivery, (messages of the delivery the link had
    handled then, the ATTITUDE's place in the delivery)."""
    seen = []
    state = {"in_attitude_delivery": False, "written_inside": 0, "at_write": [], "rx0": 0, "att_at": -1}

    def on_mission(m):
        tr = m.session.link.transport
        vehicle = tr.vehicle
        read, write = vehicle.read_outgoing, tr.write

        def read_outgoing(link_id=0):  # what deliver() hands on: note whether it carries an ATTITUDE
            data = read(link_id)
            types = [msg.get_type() for msg, _ in frames_of(data)]
            state["in_attitude_delivery"] = "ATTITUDE" in types
            state["att_at"] = types.index("ATTITUDE") if "ATTITUDE" in types else -1
            state["rx0"] = m.session.link.stats.rx
            return data

        def traced_write(data):
            if state["in_attitude_delivery"] and any(msg.get_type() == "MANUAL_CONTROL" for msg, _ in frames_of(data)):
                state["written_inside"] += 1
                state["at_write"].append((m.session.link.stats.rx - state["rx0"], state["att_at"]))
            write(data)

        def deliver():
            orig_deliver()
            state["in_attitude_delivery"] = False

        orig_deliver = tr.deliver
        vehicle.read_outgoing = read_outgoing
        tr.write = traced_write
        tr.deliver = deliver
        m.observers.append(lambda rec: seen.append(
            (rec.trigger, rec.clock_s, state["in_attitude_delivery"], state["written_inside"])))

    res = asyncio.run(dry_run_async(prof, out_dir=tmp_path, on_mission=on_mission))
    assert res.reason == "mission complete"
    return seen, state


def test_each_sample_step_writes_its_command_inside_the_attitudes_delivery(paper_profile, tmp_path):
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 2.0}, controller={"t_b_s": 1.0},
                         loop={"trigger": "sample"})
    seen, _ = _fly(prof, tmp_path)
    samples = [s for s in seen if s[0] == "sample"]
    assert len(samples) >= 90  # ~50 Hz for 2 s
    # the first step runs at the start, on the attitude already in; every later one runs while
    # the clock delivers the ATTITUDE, and its MANUAL_CONTROL has been written by then
    later = samples[1:]
    assert all(inside for _, _, inside, _ in later)
    assert [n for *_, n in later] == list(range(1, len(later) + 1))


def test_the_fixed_schedule_steps_outside_any_delivery(paper_profile, tmp_path):
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 1.0}, controller={"t_b_s": 1.0},
                         loop={"trigger": "fixed"})
    seen, _ = _fly(prof, tmp_path)
    assert seen and {s[0] for s in seen} == {"fixed"}
    assert not any(inside for _, _, inside, _ in seen)  # the loop task's own wake-ups


def test_the_command_goes_out_before_the_frames_after_the_attitude_are_handled(paper_profile, tmp_path):
    """ArduSub sends a tick's ATTITUDE before its depth and IMU messages: the step answers the
    attitude at once (those go to the next step), it does not wait for the rest of the bytes."""
    prof = paper_profile("tuned-smcft-50hz.yaml", mission={"duration_s": 2.0}, controller={"t_b_s": 1.0},
                         loop={"trigger": "sample"})
    _, state = _fly(prof, tmp_path)
    at_write = state["at_write"]
    assert len(at_write) >= 90
    # handled by then: the frames up to and including the ATTITUDE, none after it
    assert all(handled == att_at + 1 for handled, att_at in at_write), at_write[:5]
    assert any(att_at >= 0 for _, att_at in at_write)
