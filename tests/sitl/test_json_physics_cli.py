"""``python -m sitl --json-physics [HOST:]PORT``: the command line and one real process."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys

import pytest

from sitl.json_physics import check_args, parse_json_endpoint
from sitl.server import build_parser, main


def _args(*argv):
    return build_parser().parse_args(list(argv))


@pytest.mark.parametrize("text, want", [
    ("9002", ("127.0.0.1", 9002)),
    ("127.0.0.1:9003", ("127.0.0.1", 9003)),
    ("udp:127.0.0.1:0", ("127.0.0.1", 0)),
    ("localhost:9002", ("localhost", 9002)),
])
def test_endpoint_forms(text, want):
    assert parse_json_endpoint(text) == want


@pytest.mark.parametrize("text, why", [
    ("abc", "port must be a number"),
    ("127.0.0.1:70000", "0..65535"),
    (":9002", "expected"),
])
def test_bad_endpoints(text, why):
    with pytest.raises(ValueError, match=why):
        parse_json_endpoint(text)


def test_flag_alone_means_the_sitl_default_port():
    args = _args("--json-physics")
    assert check_args(args) == ("127.0.0.1", 9002)
    assert _args().json_physics is None  # the ordinary simulator is unchanged


def test_non_loopback_needs_bind_any():
    with pytest.raises(ValueError, match="loopback"):
        check_args(_args("--json-physics", "0.0.0.0:9002"))
    assert check_args(_args("--json-physics", "0.0.0.0:9002", "--bind-any")) == ("0.0.0.0", 9002)


@pytest.mark.parametrize("extra, why", [
    (["--listen", "tcp:127.0.0.1:5760"], "MAVLink comes from the ArduSub firmware"),
    (["--udp-out", "127.0.0.1:14550"], "MAVLink comes from the ArduSub firmware"),
    (["--param", "FS_PILOT_INPUT=1"], "set ArduSub parameters in the firmware"),
    (["--speedup", "2"], "the firmware sets the pace"),
])
def test_embedded_ardusub_options_are_refused(extra, why, capsys):
    with pytest.raises(ValueError, match=why):
        check_args(_args("--json-physics", *extra))
    with pytest.raises(SystemExit) as exc:  # main reports it as a usage error
        main(["--json-physics", *extra])
    assert exc.value.code == 2
    assert why in capsys.readouterr().err


def test_process_serves_a_frame_and_stops_cleanly():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--json-physics", "127.0.0.1:0",
                             "--initial-depth", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        banner = proc.stderr.readline()
        m = re.search(r"udp:127\.0\.0\.1:(\d+)", banner)
        assert m, banner
        assert "--model JSON" in banner
        sock.settimeout(20.0)  # a safety net, not an assertion
        sock.sendto(struct.pack("<HHI16H", 18458, 400, 0, *[1500] * 16), ("127.0.0.1", int(m.group(1))))
        data, _addr = sock.recvfrom(65536)
        state = json.loads(data)
        assert state["timestamp"] == pytest.approx(1 / 400, abs=1e-12)
        assert state["position"][2] == pytest.approx(2.0, abs=1e-3)  # --initial-depth applies
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        err = proc.stderr.read()
        assert "1 frames" in err and "stopped" in err
    finally:
        sock.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
