"""Shared helpers of the reliability figures."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"
TUNED = PROFILES / "tuned-smcft-50hz.yaml"


@pytest.fixture
def profile():
    """Load a shipped profile (default: the tuned 50 Hz one) with dotted overrides."""
    from gcs.profile import load_profile

    def load(name: str = "tuned-smcft-50hz.yaml", **overrides):
        return load_profile(PROFILES / name, overrides={k.replace("__", "."): v for k, v in overrides.items()} or None)

    return load


def frames_of(data: bytes):
    """Split raw bytes into (message, frame bytes) with an independent codec."""
    from gcs.link.codec import Codec

    c = Codec(0, 0)
    return [(m, bytes(m.get_msgbuf())) for m in c.decode(data)]


def is_neutral(mc) -> bool:
    """A MANUAL_CONTROL that commands no motion (ArduSub: z = 500 is zero throttle)."""
    return (mc.x, mc.y, mc.z, mc.r) == (0, 0, 500, 0) and (mc.s, mc.t) in ((0, 0),)
