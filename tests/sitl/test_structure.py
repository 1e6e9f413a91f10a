"""The simulator's one endpoint parser and one angle wrap (module sizes and import cycles:
tests/test_layout.py)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sitl import json_physics, net, rigid_body, server
from sitl.angles import wrap_pi
from sitl.ardusub import control

SITL = Path(__file__).resolve().parents[2] / "sitl"


def test_one_endpoint_parser_and_one_wrap_pi():
    assert server.parse_endpoint is net.parse_endpoint
    assert rigid_body.wrap_pi is wrap_pi and control.wrap_pi is wrap_pi
    assert json_physics.parse_json_endpoint("udp:9003") == ("127.0.0.1", 9003)
    assert wrap_pi(3 * math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize("text", ["::1:9002", "tcp:127.0.0.1:9002", "a:b:9002"])
def test_json_endpoint_refuses_what_the_tcp_parser_refuses(text):
    """One grammar: no IPv6 literal (so no "::" past the loopback check), no foreign scheme."""
    with pytest.raises(ValueError):
        json_physics.parse_json_endpoint(text)
