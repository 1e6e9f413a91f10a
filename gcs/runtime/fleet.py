"""Several vehicles from one process, started at one common t0 with one t_b.

The paper's motivation: vehicles that cannot talk to each other reach their trajectories
*at the same moment* because each SMC-FT converges at the t_b it was given, whatever its
initial error. ``gcs fleet`` starts N missions — one link, one vehicle sysid each (BlueOS
routes one endpoint per vehicle; the embedded simulator runs N vehicles on one clock) —
prepares them all, then starts every controller at the same t0.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcs.clock import Clock, WallClock
from gcs.dryrun import RealTimeSimClock, SimClock, SimTransport
from gcs.link import Link, parse_url
from gcs.profile import Profile
from gcs.runlog import new_run_dir
from gcs.runtime.mission import Mission, MissionError
from gcs.runtime.process import frozen_gc
from gcs.runtime.runner import RunResult, fly, make_simulator
from gcs.runtime.session import Session


@dataclass
class FleetResult:
    out_dir: Path | None
    runs: list[RunResult]
    t0: float | None
    summary: dict[str, Any]


class _StartBarrier:
    """Every mission waits here after preparing; all get the same t0 (a little after the last)."""

    def __init__(self, n: int, clock: Clock, margin_s: float = 0.2) -> None:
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


@contextlib.contextmanager
def _real_time(lock_step: bool) -> Iterator[None]:
    """Freeze the collector for a real-time fleet (once for all its missions); not in lock step."""
    if lock_step:
        yield
        return
    with frozen_gc():
        yield


def fleet_summary(runs: list[RunResult], names: list[str], tb_s: float | None) -> dict[str, Any]:
    """Each vehicle's convergence time (s after the common t0) and the spread between them."""
    vehicles = []
    for name, r in zip(names, runs, strict=True):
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
    out: dict[str, Any] = {"t_b_s": tb_s, "vehicles": vehicles}
    for axis in ("depth", "yaw"):
        ts = [v[f"{axis}_convergence_s"] for v in vehicles]
        ok = [t for t in ts if t is not None]
        out[f"{axis}_convergence_spread_s"] = (max(ok) - min(ok)) if len(ok) == len(ts) and ok else None
    return out


def _fleet_md(summary: dict[str, Any]) -> str:
    def f(v: float | None, fmt: str) -> str:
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
    clock: Clock
    rt_clock: RealTimeSimClock | None = None
    if all(sim):
        vehicles = [make_simulator(p, sysid=i + 1) for i, p in enumerate(profiles)]
        if realtime:
            clock = rt_clock = RealTimeSimClock(vehicles)
            attach = rt_clock.attach
        else:
            sim_clock = SimClock(vehicles)
            clock, attach = sim_clock, sim_clock.attach
        for i, (p, v) in enumerate(zip(profiles, vehicles, strict=True)):
            tr = attach(SimTransport(v))
            link = Link(tr, clock, p.connection.gcs_sysid, p.connection.gcs_compid, vehicle_sysid=i + 1)
            sessions.append(Session(link, clock, p.output.mode))
        if rt_clock is not None:
            rt_clock.start()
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
        with _real_time(all(sim) and not realtime):
            results = await asyncio.gather(*(one(p, s) for p, s in zip(profiles, sessions, strict=True)),
                                           return_exceptions=True)
    finally:
        if rt_clock is not None:
            await rt_clock.stop()
    runs = [r for r in results if isinstance(r, RunResult)]
    if len(runs) < len(results):
        raise MissionError("; ".join(f"{n}: {e}" for n, e in zip(names, results, strict=True)
                                     if isinstance(e, BaseException)))
    tb = tb_s if tb_s is not None else runs[0].mission.plan.tb_s
    summary = fleet_summary(runs, names, tb)
    summary["t0_s"] = barrier.t0
    if base is not None:
        (base / "fleet_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        (base / "fleet.md").write_text(_fleet_md(summary))
    return FleetResult(base, runs, barrier.t0, summary)
