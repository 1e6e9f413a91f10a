"""Network listeners bind loopback unless the user names another address."""

from __future__ import annotations

import pytest

from sitl.server import _check_args, build_parser


def _listen(*argv):
    return _check_args(build_parser().parse_args(list(argv)))


def test_simulator_listens_on_loopback_by_default():
    tcp, udp = _listen()
    assert tcp == ("127.0.0.1", 5760) and udp is None


@pytest.mark.parametrize("host", ["127.0.0.1", "127.0.0.2", "localhost"])
def test_loopback_addresses_are_allowed(host):
    assert _listen("--listen", f"tcp:{host}:0")[0][0] == host


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.2.1", "10.0.0.5", "example.com"])
def test_other_addresses_need_bind_any(host):
    with pytest.raises(ValueError, match="--bind-any"):
        _listen("--listen", f"tcp:{host}:5760")
    assert _listen("--listen", f"tcp:{host}:5760", "--bind-any")[0][0] == host


def test_ipv6_literals_are_refused_outright():
    """The endpoint syntax has no IPv6 form, so "::" (all interfaces) cannot slip through."""
    with pytest.raises(ValueError):
        _listen("--listen", "tcp:::5760", "--bind-any")
