"""End to end on the in-process simulator: a signed mission, SETUP_SIGNING rules, wrong keys."""

from __future__ import annotations

import asyncio

import pytest

from gcs.link.codec import Codec, mavlink
from gcs.link.signing import Check, Verifier
from gcs.runtime.mission import MissionError
from gcs.runtime.runner import LinkOptions, dry_run, execute, sim_session
from gcs.vehicle import VehicleError

from .conftest import KEY, OTHER_KEY, independently_verifies, signed_codec, tlog_frames


def test_signed_dry_run_signs_every_frame_and_the_vehicle_signs_back(paper_profile, tmp_path):
    prof = paper_profile(mission={"duration_s": 6.0})
    res = dry_run(prof, out_dir=tmp_path, opts=LinkOptions(signing_key=KEY, setup_signing=True))
    assert res.reason == "mission complete"
    sim = res.simulator
    frames = tlog_frames(res.run_dir / "mission.tlog")
    ours = [f for f in frames if (f[5], f[6]) == (255, 190)]
    theirs = [f for f in frames if (f[5], f[6]) == (1, 1)]
    assert len(ours) > 60 and len(theirs) > 500
    assert all(independently_verifies(f, KEY) for f in ours), "a frame we sent is unsigned or badly signed"
    # the vehicle signs from SETUP_SIGNING on: every frame after its first signed one is signed
    first = next(i for i, f in enumerate(theirs) if f[2] & 1)
    assert all(independently_verifies(f, KEY) for f in theirs[first:])
    # and our stream passes the vehicle's replay check in order (timestamps strictly rise)
    v = Verifier(KEY)
    assert {v.check(f) for f in ours} == {Check.OK}
    assert not any(f[7] | f[8] << 8 | f[9] << 16 == mavlink.MAVLINK_MSG_ID_SETUP_SIGNING for f in frames)
    assert sim.signing_enabled
    assert sim.stats["signing_rejected_unsigned"] == sim.stats["signing_rejected_bad"] == 0
    st = res.mission.vehicle.link.stats
    assert st.bad_signature == 0 and st.unsigned_rejected == 0 and st.signed_ok > 500
    assert "signing set up on the vehicle" in res.mission.session.notes
    print(f"signed dry run: {len(ours)} frames sent, all signed; {len(theirs) - first} of {len(theirs)} "
          f"vehicle frames signed (before SETUP_SIGNING: {first})")


def test_a_key_without_setup_still_flies_a_vehicle_that_has_no_key(paper_profile, tmp_path):
    """A vehicle without a key ignores signatures (ArduPilot does): signed commands are obeyed."""
    prof = paper_profile(mission={"duration_s": 6.0})
    res = dry_run(prof, out_dir=tmp_path, opts=LinkOptions(signing_key=KEY))
    assert res.reason == "mission complete"
    assert not res.simulator.signing_enabled


def _session_on(prof, opts=None):
    session, sim = sim_session(prof, opts=opts)
    writes = []
    tr = session.link.transport
    orig = tr.write
    tr.write = lambda data: (writes.append(bytes(data)), orig(data))[1]
    return session, sim, writes


def _types(writes):
    return [m.get_type() for data in writes for m in Codec(0, 0).decode(data)]


def test_setup_signing_is_refused_locally_while_armed(paper_profile):
    prof = paper_profile()

    async def go():
        session, sim, writes = _session_on(prof)
        try:
            await session.connect()
            await session.arm()
            with pytest.raises(VehicleError, match="armed"):
                await session.vehicle.setup_signing(KEY)
            assert "SETUP_SIGNING" not in _types(writes)  # nothing was sent
            assert not sim.signing_enabled and not session.link.signing
        finally:
            await session.close()

    asyncio.run(go())


def test_setup_signing_while_disarmed_switches_the_link_to_the_key(paper_profile):
    prof = paper_profile()

    async def go():
        session, sim, writes = _session_on(prof)
        try:
            await session.connect()
            assert not session.link.signing
            await session.vehicle.setup_signing(KEY)
            assert sim.signing_enabled and session.link.signing and session.link.vehicle_signs
            assert session.link.signing_key_is(KEY)
            n = len(writes)
            await session.arm()  # signed commands are obeyed
            assert sim.armed and sim.stats["signing_rejected_unsigned"] == 0
            later = [bytes(m.get_msgbuf()) for data in writes[n:] for m in Codec(0, 0).decode(data)]
            assert later and all(independently_verifies(f, KEY) for f in later)
        finally:
            await session.close()

    asyncio.run(go())


def test_setup_signing_without_a_heartbeat_is_refused(paper_profile):
    prof = paper_profile()

    async def go():
        session, _sim, writes = _session_on(prof)
        await session.open()
        with pytest.raises(VehicleError, match="heartbeat"):
            await session.vehicle.setup_signing(KEY)
        with pytest.raises(ValueError, match="32 bytes"):
            await session.vehicle.setup_signing(KEY[:8])
        assert writes == []
        await session.link.close()

    asyncio.run(go())


def test_a_vehicle_signing_with_another_key_is_never_obeyed_nor_listened_to(paper_profile, tmp_path):
    prof = paper_profile(mission={"duration_s": 6.0})

    async def go():
        session, sim, _writes = _session_on(prof, LinkOptions(signing_key=KEY))
        # someone installed another key on the vehicle before we connected
        sim.receive(signed_codec(key=OTHER_KEY).encode(
            mavlink.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), 10**12)), 0)
        assert sim.signing_enabled
        with pytest.raises(MissionError, match="heartbeat.*wrong signature: is the signing key right"):
            await execute(prof, session, tmp_path)
        return session, sim

    session, sim = asyncio.run(go())
    st = session.link.stats
    print(f"wrong key: {st.bad_signature} vehicle frames dropped by us")
    assert st.bad_signature > 10 and st.rx == 0 and st.signed_ok == 0
    assert not sim.armed
