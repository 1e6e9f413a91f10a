"""Keys never appear in logs: run directory, captured output (with --debug), reprs."""

from __future__ import annotations

import base64
import os
import subprocess
import sys

import pytest

from gcs.link.signing import load_key
from gcs.runtime.runner import LinkOptions

from .conftest import KEY, PROFILES, ROOT

PASSPHRASE = "correct horse battery staple 7"


def _forms(key: bytes) -> list[bytes]:
    """Ways a key could leak: raw, hex, base64, a Python bytes/list repr."""
    return [key, key.hex().encode(), key.hex().upper().encode(), base64.b64encode(key),
            repr(key).encode(), ", ".join(str(b) for b in key).encode()]


def _scan(run_root, output: bytes, secrets: list[bytes]) -> list[str]:
    leaks = []
    files = [p for p in run_root.rglob("*") if p.is_file()]
    assert any(p.name == "mission.tlog" for p in files) and any(p.name == "events.log" for p in files)
    for p in files:
        data = p.read_bytes()
        leaks += [f"{p.name}: {s[:12]!r}..." for s in secrets if s in data]
    leaks += [f"output: {s[:12]!r}..." for s in secrets if s in output]
    return leaks


@pytest.mark.parametrize("source", ["key-file", "passphrase"])
def test_signed_cli_run_never_writes_or_prints_the_key(tmp_path, source):
    env = dict(os.environ)
    args = [sys.executable, "-m", "gcs", "--debug", "dry-run", str(PROFILES / "paper-smcft-tb5.yaml"),
            "--set", "mission.duration_s=6", "--out", str(tmp_path / "runs"), "--setup-signing"]
    if source == "key-file":
        kf = tmp_path / "key.hex"
        kf.write_text(KEY.hex() + "\n")
        args += ["--key-file", str(kf)]
        key = KEY
        secrets = _forms(key)
    else:
        env["GCS_TEST_PASSPHRASE"] = PASSPHRASE
        args += ["--passphrase-env", "GCS_TEST_PASSPHRASE"]
        key = load_key(passphrase=PASSPHRASE)
        secrets = _forms(key) + [PASSPHRASE.encode()]
    proc = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out.decode(errors="replace")[-2000:]
    assert b"DEBUG" in out  # the debug logs were on, and still no key
    leaks = _scan(tmp_path / "runs", out, secrets)
    assert leaks == []


def test_bad_key_file_error_does_not_echo_it(tmp_path):
    kf = tmp_path / "key"
    kf.write_bytes(KEY.hex().encode()[:40])
    proc = subprocess.run([sys.executable, "-m", "gcs", "dry-run", str(PROFILES / "paper-smcft-tb5.yaml"),
                           "--key-file", str(kf)], cwd=ROOT, capture_output=True, timeout=60)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.strip().splitlines()) == 1, err
    assert "got 40 bytes" in err and KEY.hex()[:20] not in err


def test_reprs_hide_the_key():
    opts = LinkOptions(signing_key=KEY, setup_signing=True)
    for form in _forms(KEY):
        assert form.decode(errors="ignore") not in repr(opts)
