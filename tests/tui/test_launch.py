"""``gcs tui`` launch paths: bad profiles exit 2 with one line; a real terminal (tmux)."""

import re
from pathlib import Path

import pytest

from gcs.tui.app import default_profile, run_tui
from gcs.tui.capture import capture_tui, tmux_available

from .conftest import TUNED


def test_bad_profile_prints_one_line_and_returns_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {type: smcft, t_b_s: -3}\n")
    assert run_tui(sitl=True, profile_path=str(bad)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.yaml" in err and "controller" in err
    assert run_tui(sitl=True, profile_path=str(tmp_path / "missing.yaml")) == 2
    assert "cannot read the file" in capsys.readouterr().err


def test_needs_sitl_or_connect(capsys):
    assert run_tui() == 2
    assert "--sitl or --connect" in capsys.readouterr().err


def test_default_profile_is_the_shipped_tuned_yaml_wherever_we_run(tmp_path, monkeypatch):
    from gcs.profile import load_profile, profile_to_dict

    shipped = load_profile(TUNED)
    monkeypatch.chdir(tmp_path)  # package data: not found relative to the working directory
    p = default_profile()
    assert p.name == "tuned-smcft-50hz" and profile_to_dict(p) == profile_to_dict(shipped)
    assert p.controller.type == "smcft" and p.controller.t_b_s == 5.0 and p.loop.rate_hz == 50.0
    assert TUNED.is_symlink() and TUNED.resolve() == Path(p.source).resolve()  # one copy of the content
    assert default_profile(TUNED.parent / "paper-pid.yaml").name == "paper-pid"  # a given path still wins


@pytest.mark.skipif(not tmux_available(), reason="tmux is not installed")
def test_gcs_tui_sitl_runs_in_a_100x30_terminal(tmp_path):
    """The real app, real terminal, real-time simulator: arm, start, look, quit (answering y)."""
    import yaml

    # An already booted vehicle (sim.boot_elapsed_s: 30): this test is about the running mission on a
    # real terminal, not the boot. A fresh boot (the profile's default) has no valid EKF until ~5.4 s
    # after power-on, so the mission would still be "waiting for EKF" when the 3 s settle ends;
    # `gcs tui` has no --set, hence a copy of the shipped profile with that one key changed.
    booted = yaml.safe_load(TUNED.read_text())
    booted["sim"]["boot_elapsed_s"] = 30
    profile = tmp_path / "tuned-booted.yaml"
    profile.write_text(yaml.safe_dump(booted, sort_keys=False))
    screen, exited = capture_tui(("--sitl", "--profile", str(profile)), keys=("a", "s"), settle_s=3.0, cwd=tmp_path)
    (tmp_path / "tui.txt").write_text(screen)
    print(screen)
    assert "Traceback" not in screen and "Error" not in screen, screen
    lines = screen.splitlines()
    assert len(lines) <= 30 and max(len(line) for line in lines) <= 100
    for text in ("SAFETY ok", "Link & vehicle", "Telemetry vs reference", "Controller", "Loop",
                 "connected", "ARMED", "phase running", "SMC-FT", "esc ABORT"):
        assert text in screen, text
    assert re.search(r"rate \d+\.\d Hz \(target 50\)", screen)
    assert exited, "the app did not exit on q, y"
    assert any((tmp_path / "runs").iterdir())  # the run's logs went under the profile's logging.dir
