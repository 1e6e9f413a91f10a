from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "profiles"


@pytest.fixture
def paper_profile():
    """Load a shipped profile with overrides (deep-merged)."""
    from gcs.profile import load_profile

    def load(name="paper-smcft-tb5.yaml", **overrides):
        return load_profile(PROFILES / name, overrides=overrides or None)

    return load


def frames_of(data: bytes):
    """Split raw bytes into (message, frame bytes) with an independent codec."""
    from gcs.link.codec import Codec

    c = Codec(0, 0)
    return [(m, bytes(m.get_msgbuf())) for m in c.decode(data)]




class Sink:
    """A transport that keeps what is written (for Link/output tests)."""

    description = "sink"

    def __init__(self):
        self.frames = []

    def write(self, data):
        self.frames.append(data)
