"""Run a mission end to end: against the in-process simulator (dry run) or a live link.

Both paths build the same :class:`~gcs.runtime.mission.Mission` on a
:class:`~gcs.link.Link`; only the transport and the clock differ. The real-time entry
points (:func:`run_live`, :func:`run_live_async`) freeze the garbage collector once for the
process (:func:`gcs.runtime.process.frozen_gc`).
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gcs import measured
from gcs.clock import Clock, WallClock
from gcs.control import YAW, Z, metrics
from gcs.dryrun import RealTimeSimClock, SimClock, SimTransport, sim_params
from gcs.errors import UsageError
from gcs.link import Link, TlogWriter, parse_url
from gcs.link.transport import Transport
from gcs.pilot import PilotSource
from gcs.pilot.replay import PilotRecorder
from gcs.preflight import Observation, notes, require
from gcs.profile import Profile, dump_profile
from gcs.runlog import RunLog, new_run_dir
from gcs.runtime.build import build_plan
from gcs.runtime.mission import Mission, MissionError
from gcs.runtime.process import frozen_gc
from gcs.runtime.record import StepRecord
from gcs.runtime.session import Session

if TYPE_CHECKING:
    from sitl.ardusub import ArduSubVehicle

#: ``progress(mission)`` is called every 0.5 s of a run; ``on_mission(mission)`` once it exists.
MissionCallback = Callable[[Mission], None]


@dataclass
class RunResult:
    run_dir: Path | None
    reason: str
    metrics: dict[str, Any]
    mission: Mission
    simulator: ArduSubVehicle | None = None  #: the in-process vehicle of a dry run
    notes: list[str] = field(default_factory=list)  #: lines for the operator after the run


def run_summary(res: RunResult, detail: bool = False) -> str:
    """One line on a finished mission: its end reason, depth RMSE (cm), yaw RMSE (deg), logs;
    with ``detail`` (the CLI's) also each axis' convergence time, u_rms and the real-time factor."""
    m = res.metrics
    parts = [res.reason]
    for name, unit, scale, shown in (("depth", "m", 100.0, "cm"), ("yaw", "deg", 1.0, "deg")):
        a = m.get("axes", {}).get(name)
        if a and a.get(f"rmse_{unit}") is not None:
            parts.append(f"{name} RMSE {a[f'rmse_{unit}'] * scale:.2f} {shown}")
        if detail and a and a.get("convergence_time_s") is not None:
            parts.append(f"{name} converged at {a['convergence_time_s']:.2f} s")
    if detail and m.get("u_rms") is not None:
        parts.append(f"u_rms {m['u_rms']:.3f}")
    if detail and m.get("realtime_factor"):
        parts.append(f"{m['realtime_factor']:.0f}x real time")
    if res.run_dir is not None:
        parts.append(f"logs in {res.run_dir}")
    return "; ".join(parts)



def make_simulator(profile: Profile, seed: int | None = None, sysid: int = 1) -> ArduSubVehicle:
    """The in-process ArduSub vehicle (MAVLink system ``sysid``) for a profile's ``sim`` section."""
    from sitl.ardusub import ArduSubVehicle
    from sitl.model import BlueROV2Sim

    s = profile.sim
    sd = seed if seed is not None else s.seed
    vparams, thrusters, env, sensors = sim_params(s)
    sim = BlueROV2Sim(
        vparams, thrusters, env, sensors, seed=sd,
        initial_depth_m=s.initial_depth_m, initial_yaw_rad=s.initial_yaw_rad,
    )
    return ArduSubVehicle(sim, sysid=sysid, seed=sd, params={"SYSID_MYGCS": profile.connection.gcs_sysid},
                          positioning=s.positioning, boot_elapsed_s=s.boot_elapsed_s, boot_depth_m=s.boot_depth_m)


def compute_metrics(mission: Mission, wall_s: float) -> dict:
    """metrics.json for one run (RMSE windows as in the paper, NOTES 7)."""
    h = mission.history
    plan = mission.plan
    out: dict[str, Any] = {
        "controller": plan.controller_type,
        "t_b_s": plan.tb_s,
        "rate_hz": plan.rate_hz,
        "duration_s": float(h["t"][-1]) if h["t"] else 0.0,
        "axes": {},
    }
    if len(h["t"]) >= 2:
        t = np.asarray(h["t"])
        eta = np.asarray(h["eta"])
        eta_d = np.asarray(h["eta_d"])
        coef = np.asarray(h["coef"])
        tb_abs = None if plan.tb_s is None else mission.t0_controller + plan.tb_s
        band = {"depth": 0.02, "yaw": math.radians(2.0)}
        for name, i, unit, scale in (("depth", Z, "m", 1.0), ("yaw", YAW, "deg", math.degrees(1.0))):
            if not plan.axis_mask[i]:
                continue
            err = eta[:, i] - eta_d[:, i]
            if i == YAW:
                err = (err + math.pi) % (2 * math.pi) - math.pi
            # window relative to t[0] = 0 (mission start); the error is wrapped for yaw
            t_from = metrics.rmse_window_start(t - t[0], err, np.zeros_like(err), plan.controller_type, tb_abs)
            t_from = None if t_from is None else t_from + t[0]
            conv = metrics.convergence_time(t, err, band[name])
            try:
                rmse = metrics.rmse(t, err, t_from) if t_from is not None else None
                mx = metrics.max_abs_error_after(t, err, t_from) if t_from is not None else None
            except ValueError:  # the window is empty (mission shorter than t_b)
                rmse = mx = None
            out["axes"][name] = {
                f"rmse_{unit}": None if rmse is None or not math.isfinite(rmse) else rmse * scale,
                "rmse_from_s": t_from,
                "convergence_time_s": None if conv is None else conv - mission.t0_controller,
                f"max_abs_error_after_{unit}": None if mx is None or not math.isfinite(mx) else mx * scale,
            }
        out["u_rms"] = float(metrics.u_rms(coef))
        out["u_rms_per_thruster"] = [float(v) for v in metrics.u_rms_per_thruster(coef)]
    else:
        out["u_rms"] = None
        out["u_rms_per_thruster"] = [None] * 6
    out["energy_j"] = mission.energy_j
    out["battery_model_v"] = mission.stages.voltage.summary()  # the voltage the thrust model used (V)
    lat = np.asarray([v for v in mission.stats.latency_ms if math.isfinite(v)])
    out["loop"] = {
        "steps": mission.stats.steps,
        "latency_ms_p50": float(np.percentile(lat, 50)) if lat.size else None,
        "latency_ms_p99": float(np.percentile(lat, 99)) if lat.size else None,
        "compute_ms_p50": float(np.percentile(mission.stats.compute_ms, 50)) if mission.stats.compute_ms else None,
        "deadline_misses": mission.stats.deadline_misses,
    }
    st = mission.vehicle.link.stats
    out["link"] = {"rx": st.rx, "tx": st.tx, "bad_bytes": st.bad_bytes, "foreign": st.foreign,
                   "other_gcs": sorted(st.other_gcs),
                   # requested vs seen (mean and lowest of the 2-s rate over the flight), Hz
                   "rates_hz": mission.stages.telemetry.rates_summary(),
                   "rate_resends": mission.session.defence.guard.resends,
                   "stations": [s.describe() for s in mission.vehicle.link.stations.all()]}
    t_start = mission.t_start or 0.0
    out["safety_events"] = [{"t_s": round(t - t_start, 3), "state": s} for t, s in mission.supervisor.events]
    out["wall_s"] = wall_s
    out["realtime_factor"] = (out["duration_s"] / wall_s) if wall_s > 0 else None
    return out


@dataclass(frozen=True)
class LinkOptions:
    """How the link is set up beyond the profile (command-line options).

    faults : str or None
        A fault-injection spec (``loss=0.3,latency_ms=200,...``, see :mod:`gcs.link.faults`).
    fault_seed : int
        Seed of the fault injector's random stream.
    signing_key : bytes or None
        32-byte MAVLink 2 signing key: sign everything we send (:mod:`gcs.link.signing`).
    setup_signing : bool
        Send SETUP_SIGNING with that key to the vehicle at connect (only while disarmed).
    """

    faults: str | None = None
    fault_seed: int = 0
    signing_key: bytes | None = field(default=None, repr=False)  # never in logs
    setup_signing: bool = False


def _wrap_transport(transport: Transport, clock: Clock, opts: LinkOptions) -> Transport:
    if opts.faults:
        from gcs.link.faults import wrap

        return wrap(transport, opts.faults, clock, seed=opts.fault_seed)
    return transport


def _session(link: Link, clock: Clock, profile: Profile, opts: LinkOptions) -> Session:
    if opts.signing_key is not None:
        link.enable_signing(opts.signing_key)
    session = Session(link, clock, profile.output.mode)
    session.setup_signing_key = opts.signing_key if opts.setup_signing else None
    return session


def sim_session(profile: Profile, *, realtime: bool = False, speedup: float = 1.0, seed: int | None = None,
                opts: LinkOptions | None = None) -> tuple[Session, ArduSubVehicle]:
    """A session on the embedded simulator: lock-step (tests, dry runs) or real time (TUI).

    Returns ``(session, simulator)``; with ``realtime`` call ``session.clock.start()`` inside
    the running loop.
    """
    opts = opts or LinkOptions()
    vehicle = make_simulator(profile, seed)
    clock = RealTimeSimClock(vehicle, speedup) if realtime else SimClock(vehicle)
    transport = clock.attach(_wrap_transport(SimTransport(vehicle), clock, opts))  # the clock delivers through it
    c = profile.connection
    link = Link(transport, clock, c.gcs_sysid, c.gcs_compid, c.vehicle_sysid)
    return _session(link, clock, profile, opts), vehicle


def live_session(profile: Profile, url: str, opts: LinkOptions | None = None) -> Session:
    """A session on a real vehicle or SITL at ``url`` (real time)."""
    opts = opts or LinkOptions()
    clock = WallClock()
    c = profile.connection
    link = Link(_wrap_transport(parse_url(url), clock, opts), clock, c.gcs_sysid, c.gcs_compid, c.vehicle_sysid)
    return _session(link, clock, profile, opts)


def record_pilot(recorder: PilotRecorder) -> Callable[[StepRecord], None]:
    """The observer writing each step's pilot input to ``pilot.csv``."""
    def observe(rec: StepRecord) -> None:
        if rec.pilot is not None:
            recorder.write(rec.t_s, rec.pilot.raw, rec.pilot.actions)
    return observe


async def fly(
    profile: Profile,
    session: Session,
    out_dir: str | Path | None,
    *,
    tb_s: float | None = None,
    progress: MissionCallback | None = None,
    on_mission: MissionCallback | None = None,
    pilot: PilotSource | None = None,
) -> RunResult:
    """Fly one mission on an open session; the session stays open (the vehicle left neutral).
    With a ``pilot`` source the run directory gets its ``pilot.csv`` (:mod:`gcs.pilot.replay`);
    the source stays open (its owner closes it: the TUI keeps its pad across missions)."""
    wall0 = time.perf_counter()
    run_dir = None
    runlog = None
    link, clock = session.link, session.clock
    if out_dir is not None:
        run_dir = new_run_dir(out_dir, profile.name)
        runlog = RunLog(run_dir, tlog=profile.logging.tlog)
        runlog.write_text("profile.yaml", dump_profile(profile))
        if runlog.tlog_fh is not None:
            link.tlog = TlogWriter(runlog.tlog_fh, clock)
    plan = build_plan(profile, tb_s=tb_s)
    mission = Mission(plan, session, runlog, pilot)
    if pilot is not None and runlog is not None:
        mission.observers.append(record_pilot(PilotRecorder(runlog.open_text("pilot.csv"))))
    if on_mission:
        on_mission(mission)
    await session.open()

    def _reassert() -> None:  # a reconnected link: ask for the streams again
        asyncio.get_running_loop().create_task(mission.assert_streams())

    link.transport.on_reconnect = _reassert
    prog_task = None
    if progress is not None:
        async def _progress() -> None:
            while True:
                progress(mission)
                await asyncio.sleep(0.5)
        prog_task = asyncio.get_running_loop().create_task(_progress())
    try:
        reason = await mission.run()
    finally:
        if prog_task:
            prog_task.cancel()
        m = compute_metrics(mission, time.perf_counter() - wall0)
        if runlog is not None:
            link.tlog = None
            runlog.write_json("metrics.json", m)
            runlog.close()
    return RunResult(run_dir, reason, m, mission)


async def execute(profile: Profile, session: Session, out_dir: str | Path | None = None,
                  progress: MissionCallback | None = None, on_mission: MissionCallback | None = None,
                  tb_s: float | None = None, pilot: PilotSource | None = None) -> RunResult:
    """One mission on a fresh session, closing it (neutral, release, disarm) afterwards."""
    try:
        return await fly(profile, session, out_dir, tb_s=tb_s, progress=progress, on_mission=on_mission,
                         pilot=pilot)
    finally:
        await session.close(disarm=profile.mission.disarm_at_end)


async def dry_run_async(profile: Profile, out_dir: str | Path | None = None, seed: int | None = None,
                        progress: MissionCallback | None = None, on_mission: MissionCallback | None = None,
                        opts: LinkOptions | None = None, pilot: PilotSource | None = None) -> RunResult:
    if math.isinf(profile.mission.duration_s):  # lock step has no operator to end it
        raise UsageError(f"{profile.name}: mission.duration_s is .inf (held until the operator stops it): "
                         "a dry run needs an end, e.g. --set mission.duration_s=60")
    session, vehicle = sim_session(profile, seed=seed, opts=opts)
    res = await execute(profile, session, out_dir, progress, on_mission, pilot=pilot)
    res.simulator = vehicle
    return res


def dry_run(profile: Profile, out_dir: str | Path | None = None, seed: int | None = None,
            progress: MissionCallback | None = None, opts: LinkOptions | None = None,
            pilot: PilotSource | None = None) -> RunResult:
    """The mission against the in-process simulator, in lock step (faster than real time);
    ``pilot``: the sticks (e.g. a :class:`gcs.pilot.replay.Replay`)."""
    return asyncio.run(dry_run_async(profile, out_dir, seed, progress, opts=opts, pilot=pilot))


async def run_live_async(profile: Profile, url: str, out_dir: str | Path | None = None,
                         progress: MissionCallback | None = None, opts: LinkOptions | None = None, *,
                         preflight: bool = True, pilot: PilotSource | None = None) -> RunResult:
    if url != profile.connection.url:  # the profile as run names the link actually flown
        profile = dataclasses.replace(profile, connection=dataclasses.replace(profile.connection, url=url))
    session = live_session(profile, url, opts)
    task = asyncio.current_task()
    mission_ref: list[Mission] = []

    def _abort(*_: object) -> None:
        if mission_ref and math.isinf(profile.mission.duration_s):
            mission_ref[0].request_stop("stopped by operator")  # a hold ends so: neutral, release, disarm
        elif mission_ref:
            mission_ref[0].abort("signal received")
        elif task:
            task.cancel()

    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):  # not on this platform
            loop.add_signal_handler(sig, _abort)
    with frozen_gc():
        # the preflight's fail-level checks refuse before arming (gcs.preflight); its warnings,
        # or that it was skipped, go to the mission's events.log
        obs, checks = await require(session, profile) if preflight else (None, None)

        def on_mission(m: Mission) -> None:
            mission_ref.append(m)
            for line in notes(checks):
                m.note(line)
            measured_feedforward(m, obs)

        res = await execute(profile, session, out_dir, progress, on_mission, pilot=pilot)
    if (line := measured.after_run(obs, res.run_dir)) is not None:  # the heading it showed, for its next check
        res.notes.append(line)
    return res


def measured_feedforward(m: Mission, obs: Observation | None) -> None:
    """The pilot's and the targets' heading feed-forward on the vehicle's measured yaw, if the
    pre-dive check's observation ``obs`` found one stored (:mod:`gcs.measured`); said in the run's log."""
    fed = [s.models for s in (m.stages.pilot, m.stages.controller) if s is not None and YAW in s.models]
    if not fed or obs is None:
        return
    heading = measured.load(measured.key_of(obs))[0].get("heading")
    if heading is not None:
        for models in fed:
            models[YAW] = heading.fit.model
        m.note(f"heading feed-forward on this vehicle's measured yaw ({heading.source()})")


def run_live(profile: Profile, url: str, out_dir: str | Path | None = None,
             progress: MissionCallback | None = None, opts: LinkOptions | None = None, *,
             preflight: bool = True, pilot: PilotSource | None = None) -> RunResult:
    """The mission against a real vehicle or SITL at ``url``, in real time (after the
    preflight's fail-level checks unless ``preflight`` is False), with the ``pilot``'s sticks."""
    return asyncio.run(run_live_async(profile, url, out_dir, progress, opts, preflight=preflight, pilot=pilot))


__all__ = ["RunResult", "run_summary", "LinkOptions", "dry_run", "dry_run_async", "run_live", "run_live_async",
           "execute", "fly", "sim_session", "live_session", "make_simulator", "compute_metrics", "MissionError"]
