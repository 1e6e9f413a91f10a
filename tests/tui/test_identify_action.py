"""``i`` in the TUI (a real Textual app driven by its Pilot, on the lock-step simulator): the
identification manoeuvre flies from where the vehicle is, then the fit is said and its
plant.yaml written; refused while a mission runs."""

from __future__ import annotations

import pytest
import yaml

import gcs.tui.identifying as identifying

from .conftest import checked, press, until

SIZE = (110, 34)


def said(app, text: str) -> bool:
    return any(text in m for m in list(app.messages)[-20:])


@pytest.mark.slow
async def test_i_flies_the_manoeuvre_and_says_the_fit(tuned_profile, make_app, monkeypatch):
    from dataclasses import replace

    monkeypatch.setattr(identifying, "STEPS", 3)  # three of the fifteen steps: enough to fit, 25 s
    profile = replace(tuned_profile, sim=replace(tuned_profile.sim, boot_elapsed_s=30.0, initial_depth_m=0.5))
    app = make_app(profile)
    async with app.run_test(size=SIZE) as pilot:
        await checked(pilot, app)
        await press(app, "i")
        await until(pilot, lambda: said(app, "identify: the manoeuvre from"), "the start")
        await until(pilot, lambda: app.operator.mission is not None and app.operator.mission.plan.profile.name
                    == "identify", "the manoeuvre's mission")
        await press(app, "i")
        await until(pilot, lambda: said(app, "identify refused: a mission is running"), "the refusal")
        await until(pilot, lambda: said(app, "plant.yaml"), "the fit", 150.0)
        assert said(app, "identify heave: M") and said(app, "identify yaw: M")
        run = app.operator.result.run_dir
        plant = yaml.safe_load((run / "plant.yaml").read_text())
        assert plant["sim"]["vehicle"]["quadratic_damping"][2] < 0
        assert app.simulator.armed is False
