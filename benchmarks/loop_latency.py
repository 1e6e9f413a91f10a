"""Loop latency: newest ATTITUDE in -> command out, the app against a bare pymavlink echo.

Run: ``python benchmarks/loop_latency.py [--seconds 10] [--rounds 3] [--rate 50] [--no-hold]``. Prints
p50/p99 (ms) for each client and the app/echo ratios, per round and over all rounds; asserts
nothing (timings on a shared machine are noisy).

One peer process speaks real MAVLink over TCP on localhost: it runs the embedded ArduSub
simulator (:func:`gcs.runtime.runner.make_simulator`, advanced in real time in 1 ms ticks),
sends each ATTITUDE frame on its own and stamps it (``time.time``) just before the write,
and stamps every MANUAL_CONTROL with the kernel's receive time of its bytes (``SO_TIMESTAMPNS``,
the same clock): when the command reached the peer's socket, not when the peer, busy with
its own simulation tick, got round to reading it. The latency of one attitude is the time
from its write to the first MANUAL_CONTROL after it, so both clients are timed by the same
clock, over the same two TCP hops, in the same run. While a command is due (up to
:data:`HOLD_S` after an ATTITUDE) the peer does not advance its simulation: on one machine
its physics would compete for the CPU with the client being timed (on the tether they are
two computers); ``--no-hold`` keeps the 1 ms ticks regardless, as the benchmark did before.
Clients, one after the other in each round, each on a fresh vehicle:

* ``echo``: pymavlink's ``mavutil`` connection: receive ATTITUDE, send MANUAL_CONTROL;
* ``app sample``: ``gcs`` flying ``profiles/tuned-smcft-50hz.yaml`` with ``loop.trigger: sample``;
* ``app fixed``: the same with the fixed schedule (the app's behaviour before the sample loop).

The first :data:`TRIM_START_S` and last :data:`TRIM_END_S` s of each client's samples are left
out (arming and stopping). Target (issue 12): the app's p50 and p99 within 2x the echo's,
and its p99 under 2 ms.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import select
import socket
import struct
import tempfile
import time

import numpy as np

TICK_S = 0.001  #: the peer advances the simulator this often (s)
HOLD_S = 0.005  #: at most this long (s) after an ATTITUDE the peer waits for the command before its next tick
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  #: (Linux's value; the module lacks it on some builds)


def _kernel_rx_time(ancillary: list[tuple[int, int, bytes]]) -> float:
    """The receive time (``time.time`` s) the kernel stamped on the bytes just read, or now."""
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(data) >= 16:
            sec, nsec = struct.unpack("qq", data[:16])
            return sec + nsec * 1e-9
    return time.time()


def _peer(port_q: mp.Queue, out_q: mp.Queue, clients: int, profile_path: str, hold: bool = True) -> None:
    from gcs.link.codec import Codec
    from gcs.profile import load_profile
    from gcs.runtime.runner import make_simulator

    profile = load_profile(profile_path)
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port_q.put(srv.getsockname()[1])
    for _ in range(clients):
        conn, _ = srv.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        vehicle = make_simulator(profile)
        link = vehicle.add_link()
        rx, tx = Codec(0, 0), Codec(0, 0)
        sent_att: float | None = None  # time.time s of the ATTITUDE awaiting its command
        att_perf = 0.0  # (the same instant on perf_counter, for the hold)
        lat: list[tuple[float, float]] = []  # (ATTITUDE written, latency), time.time s
        t_last = time.perf_counter()
        next_tick = t_last
        while True:
            pnow = time.perf_counter()
            waiting = hold and sent_att is not None and pnow < att_perf + HOLD_S
            r, _, _ = select.select([conn], [], [], max(0.0, (att_perf + HOLD_S if waiting else next_tick) - pnow))
            if r:
                try:
                    data, anc, _, _ = conn.recvmsg(65536, socket.CMSG_SPACE(16))
                except ConnectionResetError:  # a client closing with our telemetry unread resets
                    data, anc = b"", []
                if not data:
                    break
                t = _kernel_rx_time(anc)
                for m in rx.decode(data):
                    if m.get_type() == "MANUAL_CONTROL" and sent_att is not None:
                        lat.append((sent_att, t - sent_att))
                        sent_att = None
                vehicle.receive(data, link)
            now = time.perf_counter()
            if now >= next_tick and not (hold and sent_att is not None and now < att_perf + HOLD_S):
                vehicle.advance(now - t_last)
                t_last, next_tick = now, now + TICK_S
                out = vehicle.read_outgoing(link)
                if out:
                    try:
                        rest = b""
                        for m in tx.decode(out):
                            frame = bytes(m.get_msgbuf())
                            if m.get_type() == "ATTITUDE":
                                if rest:
                                    conn.sendall(rest)
                                    rest = b""
                                sent_att, att_perf = time.time(), time.perf_counter()
                                conn.sendall(frame)
                            else:
                                rest += frame
                        if rest:
                            conn.sendall(rest)
                    except (BrokenPipeError, ConnectionResetError):  # the client has gone
                        break
        conn.close()
        out_q.put(lat)
    srv.close()


def _echo(port: int, seconds: float, rate_hz: float) -> None:
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
    conn.wait_heartbeat(timeout=5)
    conn.mav.command_long_send(conn.target_system, conn.target_component,
                               mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                               mavutil.mavlink.MAVLINK_MSG_ID_ATTITUDE, 1e6 / rate_hz, 0, 0, 0, 0, 0)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg = conn.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)
        if msg is not None:
            conn.mav.manual_control_send(conn.target_system, 0, 0, 500, 0, 0)
    conn.close()


def _app(port: int, seconds: float, rate_hz: float, trigger: str, profile_path: str) -> str:
    from gcs.profile import load_profile
    from gcs.runtime.runner import run_live

    prof = load_profile(profile_path, {"loop.rate_hz": rate_hz, "loop.trigger": trigger,
                                       "mission.duration_s": seconds, "controller.t_b_s": min(5.0, seconds),
                                       "logging.tlog": False})
    with tempfile.TemporaryDirectory() as tmp:
        res = run_live(prof, f"tcp:127.0.0.1:{port}", out_dir=tmp)
    return res.reason


#: samples in the first / last this many s of a client's stream are not the loop's: the
#: app's neutral commands while it arms and when it stops follow an attitude by chance
TRIM_START_S, TRIM_END_S = 1.0, 0.5


def _trimmed(lat: list[tuple[float, float]]) -> list[float]:
    """The latencies (ms) of one client's stream without its first and last seconds."""
    t0, t1 = lat[0][0] + TRIM_START_S, lat[-1][0] - TRIM_END_S
    return [v * 1e3 for t, v in lat if t0 <= t <= t1]


def _pct(lat_ms: list[float]) -> tuple[float, float, int]:
    a = np.asarray(lat_ms)
    return float(np.percentile(a, 50)), float(np.percentile(a, 99)), a.size


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="per client and round (default 10)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of all clients, interleaved (default 3)")
    ap.add_argument("--rate", type=float, default=50.0, help="ATTITUDE and loop rate, Hz (default 50)")
    ap.add_argument("--profile", default="profiles/tuned-smcft-50hz.yaml")
    ap.add_argument("--no-hold", action="store_true", help="the peer ticks every 1 ms even while a command is due")
    args = ap.parse_args(argv)
    ctx = mp.get_context("spawn")
    port_q: mp.Queue = ctx.Queue()
    out_q: mp.Queue = ctx.Queue()
    clients = ("echo", "app sample", "app fixed")
    peer = ctx.Process(target=_peer, args=(port_q, out_q, len(clients) * args.rounds, args.profile, not args.no_hold),
                       daemon=True)
    peer.start()
    port = port_q.get(timeout=30)
    # Interleaved rounds: the machine's state drifts over a minute (the echo's own p50 moved
    # 0.17-0.40 ms between runs on one machine), so each ratio is taken within one round.
    kept: dict[str, list[float]] = {name: [] for name in clients}
    rounds: list[dict[str, tuple[float, float, int]]] = []
    for _ in range(args.rounds):
        row: dict[str, tuple[float, float, int]] = {}
        for name in clients:
            if name == "echo":
                _echo(port, args.seconds, args.rate)
            else:
                reason = _app(port, args.seconds, args.rate, name.split()[1], args.profile)
                if reason != "mission complete":
                    print(f"{name}: mission ended: {reason}")
            lat = _trimmed(out_q.get(timeout=30))
            kept[name] += lat
            row[name] = _pct(lat)
        rounds.append(row)
    peer.join(timeout=10)
    print(f"newest ATTITUDE in -> MANUAL_CONTROL out, TCP on localhost, {args.rate:g} Hz, "
          f"{args.rounds} rounds of {args.seconds:g} s per client"
          + ("" if args.no_hold else f"; the peer holds its ticks up to {HOLD_S * 1e3:g} ms for a due command"))
    print(f"{'round':<6} {'client':<12} {'p50 ms':>8} {'p99 ms':>8} {'samples':>8} {'p50/echo':>9} {'p99/echo':>9}")
    for i, row in enumerate([*rounds, {name: _pct(v) for name, v in kept.items()}]):
        e50, e99, _ = row["echo"]
        label = str(i + 1) if i < len(rounds) else "all"
        for name, (p50, p99, n) in row.items():
            ratio = "" if name == "echo" else f"{p50 / e50:9.2f} {p99 / e99:9.2f}"
            print(f"{label:<6} {name:<12} {p50:8.3f} {p99:8.3f} {n:8d} {ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
