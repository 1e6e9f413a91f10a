"""The `gcs` command: exit codes, one-line errors, and a mission over the network."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.standalone import standalone_sitl

ROOT = Path(__file__).resolve().parents[2]


def gcs(*args, timeout=120, cwd=None):
    return subprocess.run([sys.executable, "-m", "gcs", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd or ROOT)


@pytest.mark.parametrize(
    "text, key",
    [
        ("controller: {type: smcft, t_b_s: -3}\n", "controller.t_b_s"),
        ("controller: [1, 2\n", "line"),
        ("bogus_key: 1\ncontroller: {type: pid}\n", "bogus_key"),
        ("", "empty"),
    ],
)
def test_bad_profile_exits_2_with_one_line(tmp_path, text, key):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    for cmd in ("check", "dry-run"):
        r = gcs(cmd, str(f))
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1, r.stderr
        assert "bad.yaml" in lines[0] and key in lines[0].lower(), lines[0]
        assert "Traceback" not in r.stderr


def test_missing_file_and_bad_args_exit_2(tmp_path):
    r = gcs("dry-run", str(tmp_path / "nope.yaml"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    r = gcs("run", str(ROOT / "profiles/paper-pid.yaml"))  # url: sitl needs --connect
    assert r.returncode == 2 and "dry-run" in r.stderr


def test_check_accepts_the_shipped_profiles():
    r = gcs("check", *sorted(str(p) for p in (ROOT / "profiles").glob("*.yaml")))
    assert r.returncode == 0, r.stderr
    assert r.stdout.count(": ok") == len(list((ROOT / "profiles").glob("*.yaml")))


def test_dry_run_cli_writes_a_run_dir(tmp_path):
    r = gcs("dry-run", "profiles/tuned-smcft-50hz.yaml", "--out", str(tmp_path), "--quiet",
            "--seed", "3")
    assert r.returncode == 0, r.stderr
    (run,) = list(tmp_path.iterdir())
    m = json.loads((run / "metrics.json").read_text())
    assert m["duration_s"] == pytest.approx(60.0, abs=0.05)
    assert m["axes"]["depth"]["rmse_m"] < 0.01
    assert "logs in" in r.stdout


@pytest.mark.slow
def test_gcs_run_against_standalone_sitl_over_tcp(tmp_path):
    with standalone_sitl() as url:
        r = gcs("run", "profiles/tuned-smcft-50hz.yaml", "--connect", url, "--out", str(tmp_path),
                "--quiet", "--set", "mission.duration_s=4", "--set", "controller.t_b_s=2", timeout=60)
    assert r.returncode == 0, r.stderr + r.stdout
    (run,) = list(tmp_path.iterdir())
    m = json.loads((run / "metrics.json").read_text())
    # real time at 50 Hz: about 200 steps, most of them on time on a shared machine
    assert 150 <= m["loop"]["steps"] <= 202
    assert m["link"]["rx"] > 100 and m["link"]["bad_bytes"] == 0
    # the run's turn (240 -> 270 deg) is fitted for the vehicle's next pre-dive check, or it says why not
    auth = json.loads((run / "authority.json").read_text())
    assert auth["vehicle"] == "sysid-1" and "heading authority" in r.stdout
    assert (auth["fit"] is None) == ("not measured" in r.stdout)
    print(f"over TCP: {m['loop']['steps']} steps, latency p50 {m['loop']['latency_ms_p50']:.1f} ms, "
          f"{m['loop']['deadline_misses']} deadline misses")


def test_gcs_sitl_passes_its_options_to_the_simulator():
    r = gcs("sitl", "--help")
    assert r.returncode == 0 and "--listen" in r.stdout and "--json-physics" in r.stdout
    r = gcs("sitl", "--listen", "tcp:0.0.0.0:5760")  # every interface needs --bind-any
    assert r.returncode == 2 and "bind-any" in r.stderr


def test_bad_connect_url_exits_2_with_the_profiles_message(tmp_path):
    from gcs.link.endpoint import parse_endpoint

    with pytest.raises(ValueError) as want:
        parse_endpoint("udp:127.0.0.1:14550")
    for cmd in (["run", "profiles/paper-pid.yaml", "--out", str(tmp_path)], ["tui"]):
        r = gcs(*cmd, "--connect", "udp:127.0.0.1:14550")
        assert r.returncode == 2, r.stderr
        (line,) = r.stderr.strip().splitlines()
        assert line == f"gcs: error: --connect: {want.value}"
    assert not list(tmp_path.iterdir())  # refused before anything started
