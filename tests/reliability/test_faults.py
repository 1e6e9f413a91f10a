"""The fault injector itself (gcs.link.faults): spec parsing, and each fault against its
closed form (binomial counts, exact delays) on a fake clock and transport."""

import asyncio
import math

import numpy as np
import pytest

from gcs.link.codec import Codec, mavlink
from gcs.link.faults import FaultyTransport, parse_spec, wrap
from gcs.link.transport import Transport

from .conftest import frames_of


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t


class Sink(Transport):
    """An inner transport that records what it is asked to write; ``emit`` plays the peer."""

    description = "sink"

    def __init__(self, with_deliver=True):
        super().__init__()
        self.written = []
        self.on_data = None
        self.clock_driven = with_deliver  # a simulated clock calls deliver() (else: the pump releases)

    async def open(self, on_data):
        self.on_data = on_data
        self.connected = True

    def write(self, data):
        self.written.append(data)


def heartbeats(n, codec=None):
    c = codec or Codec(1, 1)
    return [c.encode(mavlink.MAVLink_heartbeat_message(12, 3, 0, i % 2**32, 4, 3)) for i in range(n)]


def opened(spec, seed=0, with_deliver=True):
    clock, inner = FakeClock(), Sink(with_deliver)
    got = []
    tr = wrap(inner, spec, clock, seed=seed)
    asyncio.run(tr.open(lambda d: got.append((clock.t, d))))
    return tr, inner, clock, got


# -- the spec ------------------------------------------------------------------------------
def test_parse_spec_full_example_both_directions():
    s = parse_spec("loss=0.3,latency_ms=200,jitter_ms=50,duplicate=0.05,reorder=0.05,corrupt=0.01,drop=20:5")
    for d in (s.rx, s.tx):
        assert (d.loss, d.duplicate, d.reorder, d.corrupt) == (0.3, 0.05, 0.05, 0.01)
        assert d.latency_s == pytest.approx(0.2) and d.jitter_s == pytest.approx(0.05)
        assert d.drops == ((20.0, 5.0),)


def test_parse_spec_direction_prefix_overrides_in_any_order():
    s = parse_spec("rx.loss=0.5,loss=0.1,tx.latency_ms=100,drop=3:1,rx.drop=10:2")
    assert s.rx.loss == 0.5 and s.tx.loss == 0.1
    assert s.tx.latency_s == pytest.approx(0.1) and s.rx.latency_s == 0.0
    assert s.rx.drops == ((3.0, 1.0), (10.0, 2.0)) and s.tx.drops == ((3.0, 1.0),)


@pytest.mark.parametrize("spec, word", [
    ("", "empty"), ("   ", "empty"), ("loss", "KEY=VALUE"), ("loss=", "KEY=VALUE"),
    ("loss=abc", "not a number"), ("loss=1.5", "0..1"), ("corrupt=-0.1", "0..1"),
    ("latency_ms=-5", ">= 0"), ("jitter_ms=nan", "finite"), ("lose=0.3", "unknown fault"),
    ("up.loss=0.3", "rx. or tx."), ("drop=20", "START_S:DURATION_S"), ("drop=20:0", "duration"),
    ("drop=-1:5", "start"), ("loss=0.1,loss=0.2", "twice"), ("loss=0.1,,latency_ms=3", "stray comma"),
])
def test_parse_spec_rejects_with_one_line(spec, word):
    with pytest.raises(ValueError) as ei:
        parse_spec(spec)
    msg = str(ei.value)
    assert word in msg and "\n" not in msg, msg


# -- each fault ----------------------------------------------------------------------------
def test_no_faults_passes_bytes_through_unchanged_both_ways():
    tr, inner, clock, got = opened("loss=0")
    frames = heartbeats(50)
    blob = b"".join(frames)
    for i in range(0, len(blob), 7):  # frames split across reads, as TCP does
        inner.on_data(blob[i:i + 7])
    tr.write(blob)
    assert b"".join(d for _, d in got) == blob
    assert b"".join(inner.written) == blob
    assert tr.rx.frames == tr.rx.passed == 50 and tr.tx.passed == 50


def test_loss_is_binomial_and_drops_whole_frames():
    n, p = 20000, 0.3
    tr, inner, clock, got = opened(f"rx.loss={p}", seed=4)
    for f in heartbeats(n):
        inner.on_data(f)
    c = Codec(0, 0)
    msgs = c.decode(b"".join(d for _, d in got))
    sigma = math.sqrt(n * p * (1 - p))
    print(f"loss {p}: dropped {tr.rx.dropped} of {n} (expected {n * p:.0f} +- {sigma:.0f})")
    assert abs(tr.rx.dropped - n * p) < 4 * sigma
    assert len(msgs) == n - tr.rx.dropped and c.bad_bytes == 0  # whole frames only
    assert tr.tx.frames == 0


def test_latency_delays_every_frame_exactly_and_jitter_keeps_order():
    tr, inner, clock, got = opened("tx.latency_ms=200")
    for k, f in enumerate(heartbeats(20)):
        clock.t = k * 0.01
        tr.write(f)
        tr.deliver()
    assert inner.written == []  # nothing before 200 ms
    clock.t = 0.2 - 1e-6
    tr.deliver()
    assert inner.written == []
    for k in range(20):
        clock.t = 0.2 + k * 0.01
        tr.deliver()
        assert len(inner.written) == k + 1  # each frame exactly 200 ms after it was written
    assert tr.tx.delayed == 20

    # jitter: delay in [latency - jitter, latency + jitter], FIFO order kept
    tr, inner, clock, got = opened("rx.latency_ms=100,rx.jitter_ms=50", seed=2)
    frames = heartbeats(300)
    sent_t = {}
    for k, f in enumerate(frames):
        clock.t = k * 0.002
        sent_t[f] = clock.t
        inner.on_data(f)
        tr.deliver()
    for step in range(500):
        clock.t = 0.6 + step * 0.001
        tr.deliver()
    out = [(t, raw) for t, d in got for _, raw in frames_of(d)]
    delays = np.array([t - sent_t[raw] for t, raw in out])
    order = [frames.index(raw) for _, raw in out]
    print(f"latency 100 +- 50 ms: delay min {delays.min() * 1e3:.1f} ms, max {delays.max() * 1e3:.1f} ms")
    assert order == sorted(order) and len(out) == 300
    # at least latency - jitter; above latency + jitter only by waiting behind an earlier frame
    # (FIFO) and by the 2 ms / 1 ms steps of this test
    assert delays.min() >= 0.05 - 1e-9 and delays.max() <= 0.15 + 0.002 + 1e-9
    # head-of-line blocking: on a busy link a frame waits for the slowest one before it, so
    # the delays crowd towards latency + jitter (a frame every 2 ms, 100 ms spread)
    assert 0.1 < np.median(delays) <= 0.152


def test_latency_released_on_time_by_deliver():
    tr, inner, clock, got = opened("rx.latency_ms=30")
    inner.on_data(heartbeats(1)[0])
    for step in range(60):
        clock.t = step * 0.001
        tr.deliver()
    (t, _), = got
    assert t == pytest.approx(0.030, abs=1.5e-3)


def test_duplicate_reorder_corrupt_counts_and_effects():
    n = 20000
    tr, inner, clock, got = opened("duplicate=0.1,reorder=0.1,corrupt=0.05", seed=9)
    frames = heartbeats(n)
    for f in frames:
        inner.on_data(f)
    tr.deliver()
    clock.t = 1.0
    tr.deliver()
    c = Codec(0, 0)
    # a flip in the message id can make an UNKNOWN_<id> frame (no CRC check possible);
    # the codec returns it as a message, which the Link then ignores as foreign
    msgs = [m for m in c.decode(b"".join(d for _, d in got)) if m.get_type() == "HEARTBEAT"]
    seqs = [m.custom_mode for m in msgs]
    inversions = sum(1 for a, b in zip(seqs, seqs[1:], strict=False) if b < a)
    r = tr.rx
    print("duplicate/reorder/corrupt counters:", r.as_dict(), f"decoded {len(msgs)}, inversions {inversions}")
    for name, p in (("duplicated", 0.1), ("corrupted", 0.05)):
        assert abs(getattr(r, name) - n * p) < 4 * math.sqrt(n * p * (1 - p)), name
    # a frame is only held when none is held already, so reordering is a little under p
    assert 0.07 * n < r.reordered < 0.1 * n + 4 * math.sqrt(n * 0.09)
    # a flipped bit is caught by the CRC (X.25 detects every 1-bit error); a flip in the
    # length byte can also swallow a neighbour, so the count is bounded, not exact
    assert n + r.duplicated - 3 * r.corrupted <= len(msgs) <= n + r.duplicated - r.corrupted
    assert c.bad_bytes > 0
    assert inversions >= 0.5 * r.reordered


def test_corrupted_frames_are_rejected_by_the_receivers_crc():
    tr, inner, clock, got = opened("corrupt=1.0", seed=1)
    for f in heartbeats(500):
        inner.on_data(f)
    c = Codec(0, 0)
    msgs = c.decode(b"".join(d for _, d in got))
    good = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    print(f"corrupt=1: {tr.rx.corrupted} flipped, receiver decoded {len(good)} heartbeats, "
          f"{len(msgs) - len(good)} UNKNOWN_<id> frames (flipped message id), bad bytes {c.bad_bytes}")
    assert tr.rx.corrupted == 500 and good == []
    assert all(m.get_type().startswith("UNKNOWN_") for m in msgs)


def test_garbage_passes_through_to_the_receiver():
    tr, inner, clock, got = opened("loss=1.0")
    noise = bytes(range(1, 250)) * 4  # no 0xFD / 0xFE here
    inner.on_data(noise)
    assert b"".join(d for _, d in got) == noise and tr.rx.garbage_bytes == len(noise)


def test_drop_window_is_relative_to_the_first_byte():
    tr, inner, clock, got = opened("drop=2:1")
    frames = heartbeats(600)
    clock.t = 5.0  # the wrapper was made at 0; the first byte comes at 5 s
    for k, f in enumerate(frames):
        clock.t = 5.0 + k * 0.01
        inner.on_data(f)
    assert tr.t0 == 5.0
    ts = np.array([t for t, _ in got]) - 5.0
    print(f"drop=2:1: {tr.rx.silenced} frames silenced, "
          f"gap in deliveries {ts[ts < 2].max():.2f} .. {ts[ts >= 2].min():.2f} s")
    assert tr.rx.silenced == 100 and not np.any((ts >= 2.0 - 1e-9) & (ts < 3.0 - 1e-9))


def test_frames_in_flight_when_the_window_opens_are_silenced():
    tr, inner, clock, got = opened("rx.latency_ms=500,rx.drop=1:1")
    inner.on_data(heartbeats(1)[0])  # t0 = 0
    clock.t = 0.8
    inner.on_data(heartbeats(1)[0])  # due at 1.3 s: inside the window
    for step in range(300):
        clock.t = 0.8 + step * 0.01
        tr.deliver()
    assert len(got) == 1 and tr.rx.silenced == 1


def test_seeded_runs_repeat_and_seeds_differ():
    def run(seed):
        tr, inner, clock, got = opened("loss=0.3,duplicate=0.1,corrupt=0.1", seed=seed)
        for f in heartbeats(2000):
            inner.on_data(f)
        return b"".join(d for _, d in got)

    assert run(1) == run(1) != run(2)


def test_network_transport_is_released_by_the_asyncio_pump():
    async def go():
        clock = FakeClock()
        inner = Sink(with_deliver=False)
        got = []
        tr = wrap(inner, "latency_ms=50", clock)
        await tr.open(got.append)
        tr.write(heartbeats(1)[0])
        clock.t = 0.049
        await asyncio.sleep(0.03)
        early = len(inner.written)
        clock.t = 0.051
        await asyncio.sleep(0.03)
        await tr.close()
        return early, len(inner.written)

    assert asyncio.run(go()) == (0, 1)


def test_wrapper_forwards_the_inner_transports_state():
    inner = Sink()
    inner.link_id = 3
    tr = FaultyTransport(inner, parse_spec("loss=0.1"), FakeClock())
    assert tr.link_id == 3 and "with faults (loss=0.1)" in tr.description
    tr.on_reconnect = f = lambda: None
    assert inner.on_reconnect is f
    inner.connected = True
    assert tr.connected


def test_cli_rejects_a_bad_fault_spec_with_one_line(capsys):
    from gcs.cli import main

    from .conftest import TUNED

    code = main(["dry-run", str(TUNED), "--faults", "loss=2", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--faults" in err[0] and "0..1" in err[0], err


def test_dry_run_through_the_runtime_counts_faults(profile):
    from gcs.runtime.runner import LinkOptions, dry_run

    res = dry_run(profile(mission__duration_s=6.0),
                  opts=LinkOptions(faults="duplicate=0.2,reorder=0.05,corrupt=0.01,rx.jitter_ms=5", fault_seed=3))
    tr = res.mission.session.link.transport
    c = tr.counters()
    print(f"\ndry run with duplicate/reorder/corrupt/jitter: {c}; link {res.metrics['link']}; {res.reason}")
    assert res.reason == "mission complete"
    assert c["rx"]["duplicated"] > 0 and c["tx"]["corrupted"] >= 0 and c["rx"]["reordered"] > 0
    assert res.metrics["link"]["bad_bytes"] > 0  # corrupted frames reached the app's codec and were rejected
