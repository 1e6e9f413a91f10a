"""Several vehicles from one process, started at one common t0 with one t_b.

The paper's motivation: vehicles that cannot talk to each other reach their trajectories
*at the same moment* because each SMC-FT converges at the t_b it was given, whatever its
initial error. ``gcs fleet`` starts N missions — one link, one vehicle sysid each (BlueOS
routes one endpoint per vehicle; the embedded simulator runs N vehicles on one clock) —
prepares them all, then starts every controller at the same t0.
"""

from __future__ import annotations

import asyncio
import json
import math
from dataclasses import dataclass
from pathlib import Path

from gcs.clock import WallClock
from gcs.dryrun import RealTimeSimClock, SimClock, SimTransport
from gcs.link import Link, parse_url
from gcs.profile import Profile
from gcs.runlog import new_run_dir
from gcs.runtime.mission import Mission, MissionError
from gcs.runtime.runner import RunResult, fly, make_simulator
from gcs.runtime.session import Session


@dataclass
class FleetResult:
    out_dir: Path | None
    runs: list[RunResult]
    t0: float | None
    summary: dict


class _StartBarrier:
    """Every mission waits here after preparing; all get the same t0 (a little after the last)."""

    def __init__(self, n: int, clock, margin_s: float = 0.2) -> None:  # noqa: ANN001
        self._barrier = asyncio.Barrier(n)
        self.clock = clock
        self.margin_s = margin_s
        self.t0: float | None = None

    async def __call__(self, mission: Mission) -> float:
        await self._barrier.wait()
        if self.t0 is None:
            self.t0 = self.clock.now() + self.margin_s
        return self.t0

    async def abort(self) -> None:
        await self._barrier.abort()


def fleet_summary(runs: list[RunResult], names: list[str], tb_s: float | None) -> dict:
    """Each vehicle's convergence time (s after the common t0) and the spread between them."""
    vehicles = []
    for name, r in zip(names, runs):
        axes = r.metrics.get("axes", {})
        vehicles.append({
            "name": name,
            "reason": r.reason,
            "depth_convergence_s": axes.get("depth", {}).get("convergence_time_s"),
            "yaw_convergence_s": axes.get("yaw", {}).get("convergence_time_s"),
            "depth_rmse_m": axes.get("depth", {}).get("rmse_m"),
            "yaw_rmse_deg": axes.get("yaw", {}).get("rmse_deg"),
            "run_dir": str(r.run_dir) if r.run_dir else None,
        })
    out: dict = {"t_b_s": tb_s, "vehicles": vehicles}
    for axis in ("depth", "yaw"):
        ts = [v[f"{axis}_convergence_s"] for v in vehicles]
        ok = [t for t in ts if t is not None]
        out[f"{axis}_convergence_spread_s"] = (max(ok) - min(ok)) if len(ok) == len(ts) and ok else None
    return out


def _fleet_md(summary: dict) -> str:
    def f(v, fmt):  # noqa: ANN001, ANN202
        return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)

    lines = [f"# Fleet run (t_b = {summary['t_b_s']} s, one common t0)", "",
             "| vehicle | depth converged (s) | heading converged (s) | depth RMSE (cm) | heading RMSE (deg) | end |",
             "|---|---|---|---|---|---|"]
    for v in summary["vehicles"]:
        rmse_cm = None if v["depth_rmse_m"] is None else v["depth_rmse_m"] * 100
        lines.append(f"| {v['name']} | {f(v['depth_convergence_s'], '.2f')} | {f(v['yaw_convergence_s'], '.2f')} | "
                     f"{f(rmse_cm, '.2f')} | {f(v['yaw_rmse_deg'], '.2f')} | {v['reason']} |")
    lines += ["", f"Spread of convergence times: depth {f(summary['depth_convergence_spread_s'], '.2f')} s, "
              f"heading {f(summary['yaw_convergence_spread_s'], '.2f')} s.", ""]
    return "\n".join(lines)


async def run_fleet(profiles: list[Profile], out_dir: str | Path | None = None, *, tb_s: float | None = None,
                    realtime: bool = False) -> FleetResult:
    """Fly ``profiles`` (one vehicle each) together. All ``url: sitl`` → the embedded simulator
    with N vehicles (sysid 1..N) on one clock (lock step, or real time with ``realtime``);
    otherwise every profile names its own vehicle link and vehicle sysid."""
    if not profiles:
        raise ValueError("a fleet needs at least one profile")
    sim = [p.connection.url == "sitl" for p in profiles]
    if any(sim) and not all(sim):
        raise ValueError("a fleet is either all embedded simulator (url: sitl) or all real links")
    sessions: list[Session] = []
    if all(sim):
        vehicles = [make_simulator(p, sysid=i + 1) for i, p in enumerate(profiles)]
        clock = RealTimeSimClock(vehicles) if realtime else SimClock(vehicles)
        for i, (p, v) in enumerate(zip(profiles, vehicles)):
            tr = clock.attach(SimTransport(v))
            link = Link(tr, clock, p.connection.gcs_sysid, p.connection.gcs_compid, vehicle_sysid=i + 1)
            sessions.append(Session(link, clock, p.output.mode))
        if realtime:
            clock.start()
    else:
        clock = WallClock()
        for p in profiles:
            link = Link(parse_url(p.connection.url), clock, p.connection.gcs_sysid, p.connection.gcs_compid,
                        p.connection.vehicle_sysid)
            sessions.append(Session(link, clock, p.output.mode))
    base = None
    if out_dir is not None:
        base = new_run_dir(out_dir, "fleet")
    barrier = _StartBarrier(len(profiles), clock)
    names = [f"{p.name}#{i + 1}" for i, p in enumerate(profiles)]

    def arm_barrier(m: Mission) -> None:
        m.start_barrier = barrier

    async def one(p: Profile, s: Session) -> RunResult:
        try:
            return await fly(p, s, base, tb_s=tb_s, on_mission=arm_barrier)
        except MissionError:
            await barrier.abort()
            raise
        finally:
            await s.close(disarm=p.mission.disarm_at_end)

    try:
        results = await asyncio.gather(*(one(p, s) for p, s in zip(profiles, sessions)), return_exceptions=True)
    finally:
        if realtime:
            await clock.stop()
    errors = [r for r in results if isinstance(r, BaseException)]
    if errors:
        raise MissionError("; ".join(f"{n}: {e}" for n, e in zip(names, results) if isinstance(e, BaseException)))
    runs = list(results)
    tb = tb_s if tb_s is not None else runs[0].mission.plan.tb_s
    summary = fleet_summary(runs, names, tb)
    summary["t0_s"] = barrier.t0
    if base is not None:
        (base / "fleet_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        (base / "fleet.md").write_text(_fleet_md(summary))
    return FleetResult(base, runs, barrier.t0, summary)
