"""A signed `gcs run` in real time over TCP against the standalone simulator (python -m sitl)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.standalone import standalone_sitl

from .conftest import KEY, ROOT, independently_verifies, tlog_frames


@pytest.mark.slow
def test_signed_run_over_tcp_with_setup_signing(tmp_path):
    with standalone_sitl() as url:
        kf = tmp_path / "key"
        kf.write_bytes(KEY)
        r = subprocess.run([sys.executable, "-m", "gcs", "run", "profiles/tuned-smcft-50hz.yaml",
                            "--connect", url, "--out", str(tmp_path / "runs"),
                            "--quiet", "--set", "mission.duration_s=3", "--set", "controller.t_b_s=2",
                            "--key-file", str(kf), "--setup-signing"],
                           cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr + r.stdout
        (run,) = list((tmp_path / "runs").iterdir())
        frames = tlog_frames(run / "mission.tlog")
        ours = [f for f in frames if f[5] == 255]
        theirs = [f for f in frames if f[5] == 1]
        signed_back = sum(independently_verifies(f, KEY) for f in theirs)
        print(f"signed over TCP: {len(ours)} frames sent, all signed; "
              f"{signed_back}/{len(theirs)} vehicle frames signed")
        assert ours and all(independently_verifies(f, KEY) for f in ours)
        assert signed_back > 0.9 * len(theirs)
        assert json.loads((run / "metrics.json").read_text())["link"]["bad_bytes"] == 0
