"""The standalone simulator server: TCP (several clients), UDP out, loopback guard, clean exit.

Assertions count messages by their ``time_boot_ms`` (simulated time), never by wall time.
"""

from __future__ import annotations

import asyncio
import io
import signal

import pytest

from gcs.link.codec import Codec, mavlink  # before mavutil: pins MAVLink 2
from sitl.server import build_parser, main, parse_endpoint, serve
from tests.standalone import start_sitl


def _start_subprocess(*extra):
    return start_sitl(*extra)


def test_pymavlink_client_end_to_end():
    from pymavlink import mavutil

    proc, port = _start_subprocess("--speedup", "5")
    try:
        conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}")
        hb = conn.wait_heartbeat(timeout=20)
        assert hb is not None
        assert hb.type == mavutil.mavlink.MAV_TYPE_SUBMARINE
        assert conn.flightmode == "MANUAL"
        # wait past the 1.5 s boot refusal (simulated time) before arming
        att = conn.recv_match(type="ATTITUDE", blocking=True, timeout=20)
        while att.time_boot_ms < 2000:
            att = conn.recv_match(type="ATTITUDE", blocking=True, timeout=20)
        conn.arducopter_arm()
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=20)
        assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED
        conn.motors_armed_wait()
        assert conn.motors_armed()
        att = conn.recv_match(type="ATTITUDE", blocking=True, timeout=20)
        assert att is not None and -3.1416 < att.yaw <= 3.1416
        conn.close()
        # Ctrl-C exits cleanly
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        assert "stopped" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_sigterm_exits_cleanly():
    proc, _port = _start_subprocess()
    try:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


async def _read_msgs(reader, codec, until, timeout=20.0):
    """Read and decode until ``until(msgs)`` is true (a safety timeout, not an assertion)."""
    msgs = []
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not until(msgs):
        remaining = deadline - loop.time()
        if remaining <= 0:
            raise AssertionError(f"gave up waiting; got {len(msgs)} messages")
        data = await asyncio.wait_for(reader.read(65536), remaining)
        if not data:
            break
        msgs.extend(codec.decode(data))
    return msgs


async def _start_in_process(*argv):
    args = build_parser().parse_args(list(argv))
    got: asyncio.Future = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(serve(args, ready=got.set_result, log=io.StringIO()))
    endpoints = await asyncio.wait_for(got, 20)
    return task, endpoints


async def test_two_tcp_clients_have_their_own_links():
    task, endpoints = await _start_in_process("--listen", "tcp:127.0.0.1:0", "--speedup", "10")
    try:
        port = int(endpoints[0].rsplit(":", 1)[1])
        r1, w1 = await asyncio.open_connection("127.0.0.1", port)
        r2, w2 = await asyncio.open_connection("127.0.0.1", port)
        c1, c2 = Codec(255, 190), Codec(255, 190)
        tx = Codec(255, 190)
        w1.write(tx.encode(mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mavlink.MAVLINK_MSG_ID_ATTITUDE,
            20000, 0, 0, 0, 0, 0)))
        await w1.drain()

        def window(msgs):
            return [m.time_boot_ms for m in msgs if m.get_type() == "ATTITUDE"]

        m1 = await _read_msgs(r1, c1, lambda ms: len(window(ms)) > 150)
        m2 = await _read_msgs(r2, c2, lambda ms: len(window(ms)) > 30)
        acks1 = [m for m in m1 if m.get_type() == "COMMAND_ACK"]
        assert acks1 and acks1[0].result == mavlink.MAV_RESULT_ACCEPTED
        assert not [m for m in m2 if m.get_type() == "COMMAND_ACK"]

        def rate(stamps):  # messages per simulated second over the last stretch
            stamps = stamps[-30:]
            return (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000.0)

        assert rate(window(m1)) == pytest.approx(50, rel=0.1)
        assert rate(window(m2)) == pytest.approx(10, rel=0.1)
        assert any(m.get_type() == "HEARTBEAT" for m in m2)
        w1.close()
        w2.close()
    finally:
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task


async def test_udp_out_sends_and_takes_replies_on_the_same_socket():
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue = asyncio.Queue()

    class Proto(asyncio.DatagramProtocol):
        def datagram_received(self, data, addr):
            queue.put_nowait((data, addr))

    transport, _ = await loop.create_datagram_endpoint(Proto, local_addr=("127.0.0.1", 0))
    port = transport.get_extra_info("sockname")[1]
    task, _eps = await _start_in_process("--udp-out", f"127.0.0.1:{port}", "--speedup", "10")
    try:
        rx, tx = Codec(255, 190), Codec(255, 190)
        hb, addr = None, None
        while hb is None:
            data, addr = await asyncio.wait_for(queue.get(), 20)
            hbs = [m for m in rx.decode(data) if m.get_type() == "HEARTBEAT"]
            hb = hbs[0] if hbs else None
        assert hb.type == mavlink.MAV_TYPE_SUBMARINE
        transport.sendto(tx.encode(mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 2, 0, 0, 0, 0, 0)), addr)
        ack = None
        while ack is None:
            data, _ = await asyncio.wait_for(queue.get(), 20)
            acks = [m for m in rx.decode(data) if m.get_type() == "COMMAND_ACK"]
            ack = acks[0] if acks else None
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    finally:
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        transport.close()


def test_refuses_non_loopback_without_bind_any(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--listen", "tcp:0.0.0.0:5760"])
    assert exc.value.code == 2
    assert "--bind-any" in capsys.readouterr().err


def test_bind_any_allows_all_addresses():
    from sitl.server import _check_args

    args = build_parser().parse_args(["--listen", "tcp:0.0.0.0:0", "--bind-any"])
    assert _check_args(args)[0] == ("0.0.0.0", 0)


def test_unknown_boot_parameter_is_an_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--listen", "tcp:127.0.0.1:0", "--param", "NOT_A_PARAM=1"])
    assert exc.value.code == 2
    assert "NOT_A_PARAM" in capsys.readouterr().err


@pytest.mark.parametrize("text, err", [("tcp:127.0.0.1", "HOST:PORT"), ("udp:1.2.3.4:5", "tcp:"),
                                       ("tcp:h:x", "number"), ("tcp:h:70000", "0..65535")])
def test_parse_endpoint_errors(text, err):
    with pytest.raises(ValueError, match=err):
        parse_endpoint(text, "tcp")


def test_parse_endpoint():
    assert parse_endpoint("tcp:127.0.0.1:5760", "tcp") == ("127.0.0.1", 5760)
    assert parse_endpoint("127.0.0.1:14550", "udp") == ("127.0.0.1", 14550)
