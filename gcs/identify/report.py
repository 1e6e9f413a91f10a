"""What ``gcs identify`` writes: the plant overlay (``plant.yaml``: the profile's ``sim.vehicle``
/ ``sim.thrusters`` keys, which ``gcs check`` validates and ``--plant`` flies) and
``identify.md`` (the fit, its intervals, the held-out figure, what the data could not pin)."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import yaml

from gcs.identify.fit import G_MPS2, MIN_R2_HELDOUT, Identified
from sitl.params import VehicleParams, effective_vehicle

__all__ = ["plant_overlay", "write_outputs", "robust_varies", "summary_lines"]


def plant_overlay(res: Identified, base: VehicleParams | None = None) -> dict[str, Any]:
    """The ``sim:`` overlay: ``base`` (the profile's vehicle, nominal by default; its
    plant-variation knobs folded in and reset) with the identified heave and yaw entries."""
    vp = effective_vehicle(base or VehicleParams())
    am, dl, dq = list(vp.added_mass), list(vp.linear_damping), list(vp.quadratic_damping)
    for i, names in ((2, ("Z_wdot", "Z_w", "Z_w|w|")), (5, ("N_rdot", "N_r", "N_r|r|"))):
        got = [res.param(n) for n in names]
        for vec, p in zip((am, dl, dq), got, strict=True):
            if p is not None:
                vec[i] = round(min(0.0, p.value), 5)  # Fossen: these derivatives are <= 0
    weight = round(res.mass_kg * G_MPS2, 4)
    buoy = res.param("net buoyancy")
    inertia = [float(x) for x in vp.inertia_kg_m2]
    inertia[2] = res.izz_kg_m2
    veh: dict[str, Any] = {
        "mass": res.mass_kg, "weight_n": weight,
        "buoyancy_n": round(weight + (buoy.value if buoy is not None else vp.buoyancy_n - vp.weight_n), 4),
        "buoyancy_ref_density_kg_m3": vp.buoyancy_ref_density_kg_m3, "inertia_kg_m2": inertia,
        "added_mass": [float(x) for x in am], "linear_damping": [float(x) for x in dl],
        "quadratic_damping": [float(x) for x in dq],
        "inertia_scale": 1.0, "added_mass_scale": 1.0, "drag_scale": 1.0, "buoyancy_offset_n": 0.0}
    return {"sim": {"vehicle": veh, "thrusters": {"thrust_scale": res.thrust_scale}}}


def summary_lines(res: Identified) -> list[str]:
    """The fit for an operator: per axis its numbers and held-out R² (or why it was not
    identified), then the other problems (``gcs identify``'s output, the TUI's lines)."""
    lines = []
    for axis, r in res.axes.items():
        if r.fit is None:
            lines.append(r.problem or f"{axis}: not identified")
        else:
            held = "" if r.r2_heldout is None else f"; held-out R² {r.r2_heldout:.3f}"
            lines.append(f"{axis}: {r.fit.describe()}{held}")
    return lines + [p for p in res.problems if not p.startswith("cannot identify")]


def robust_varies(res: Identified) -> list[str]:
    """``--vary`` options for ``gcs tune`` across the fit's 95 % intervals: the identified
    added mass and damping scaled to the ends of their widest relative interval, and the
    net buoyancy moved to the ends of its own (the knobs scale the overlay's values)."""
    def rel(*names: str) -> float:
        r = 0.0
        for n in names:
            q = res.param(n)
            if q is not None and abs(q.value) > 1e-9:
                r = max(r, abs(q.ci95 / q.value))
        return r

    out = []
    ka = max(rel("Z_wdot", "N_rdot"), 0.05)
    kd = max(rel("Z_w|w|", "N_r|r|"), 0.05)  # the quadratic terms carry the drag at speed
    out.append(f"sim.vehicle.added_mass_scale={1 - ka:.3g},{1 + ka:.3g}")
    out.append(f"sim.vehicle.drag_scale={1 - kd:.3g},{1 + kd:.3g}")
    b = res.param("net buoyancy")
    if b is not None:
        db = max(b.ci95, 0.2)
        out.append(f"sim.vehicle.buoyancy_offset_n={-db:.3g},{db:.3g}")
    return out


def _md(res: Identified, plant: Path, varies: list[str]) -> str:
    lines = [f"# Identified: {res.source}", "",
             f"gcs identify, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC. Dry mass {res.mass_kg:g} kg (given); thrust scale "
             f"{res.thrust_scale:.3g} ({'given' if res.thrust_scale_given else 'assumed (see the parameters)'}); "
             f"I_z {res.izz_kg_m2:g} kg m^2 ({'given' if res.izz_given else 'the model’s'}). Heave rate: "
             f"{res.rate_source}. Fitted on {res.train_s[0]:.1f}-{res.train_s[1]:.1f} s.", "",
             "## Per unit of thrust (what the data determine)", "",
             "| axis | inertia | linear drag | quadratic drag | hold force | dead time | R² (fit) | windows | "
             "held-out R² |", "|---|---|---|---|---|---|---|---|---|"]
    for axis, r in res.axes.items():
        if r.fit is None:
            lines.append(f"| {axis} | {r.problem} | | | | | | | |")
            continue
        m, se = r.fit.model, r.fit.stderr
        held = "—" if r.r2_heldout is None else f"{r.r2_heldout:.3f} ({r.heldout_s:.0f} s)"
        lines.append(f"| {axis} | {m.inertia:.4g} ± {1.96 * se[0]:.2g} | {m.linear_damping:.4g} ± {1.96 * se[1]:.2g} | "
                     f"{m.quadratic_damping:.4g} ± {1.96 * se[2]:.2g} | {m.hold:.4g} ± {1.96 * se[3]:.2g} | "
                     f"{r.fit.delay_s * 1000:.0f} ms | {r.fit.r2:.3f} | {r.fit.windows} | {held} |")
    lines += ["", "Units: heave kg, N s/m, N s^2/m^2, N; yaw kg m^2, N m s/rad, N m s^2/rad^2, N m. "
              "Intervals are 95 % (1.96 standard errors of the least squares).", "",
              "## Physical parameters (Fossen's signs)", "", "| parameter | value | 95 % | unit | rests on |",
              "|---|---|---|---|---|"]
    for p in res.params:
        lines.append(f"| {p.name} | {p.value:.4g} | ± {p.ci95:.2g} | {p.unit} | {p.note or 'the data'} |")
    lines += ["", "## What the data could not pin down", ""]
    notes = [
        "The thrust scale and the added mass (and with them the damping and the net buoyancy in N) are one "
        "ratio: the equation of motion is homogeneous in them. The per-thrust numbers above are what the "
        "dive measured; the physical ones are at the thrust scale stated. The simulator flies the same "
        "heave and yaw either way, so a tune on this plant does not depend on it.",
        "I_z and N_rdot appear only as their sum (the yaw inertia per thrust times the thrust scale).",
        "Roll, pitch, surge and sway: not identified (the overlay keeps the profile's values).",
    ]
    notes += [f"{x}" for x in res.problems]
    for r in res.axes.values():
        if r.fit is not None and abs(r.fit.model.linear_damping) <= 1.96 * r.fit.stderr[1]:
            notes.append(f"{r.axis}: the linear drag is within its own interval of zero (the moves were fast: "
                         "the quadratic term carries the drag)")
    lines += [f"- {n}" for n in notes]
    lines += ["", "## Next", "", f"The overlay: `{plant}`. Tune for it across the intervals:", "", "```sh",
              f"gcs tune PROFILE --plant {plant} " + " ".join(f"--vary {v}" for v in varies), "```", "",
              f"(a held-out R² under {MIN_R2_HELDOUT} is reported as a problem above)", ""]
    return "\n".join(lines)


def write_outputs(res: Identified, out_dir: str | Path, base: VehicleParams | None = None) -> tuple[Path, Path]:
    """``plant.yaml`` and ``identify.md`` in ``out_dir`` (created)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plant = out / "plant.yaml"
    head = (f"# identified by gcs identify from {res.source} ({datetime.now(UTC):%Y-%m-%d %H:%M} UTC)\n"
            f"# heave and yaw from the dive; thrust scale {res.thrust_scale:g} "
            f"({'given' if res.thrust_scale_given else 'assumed'}); the rest is the profile's model\n")
    body = yaml.safe_dump(plant_overlay(res, base), sort_keys=False, default_flow_style=None)
    plant.write_text(head + body, encoding="utf-8")
    md = out / "identify.md"
    md.write_text(_md(res, plant, robust_varies(res)), encoding="utf-8")
    return plant, md
