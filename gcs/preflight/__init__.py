"""The pre-dive check: is this vehicle, on this link, ready for this profile?

``gcs preflight --connect URL [--profile P] [--json]``, the TUI's checklist and ``gcs run``
(before arming) all run :func:`preflight`: :func:`gcs.preflight.observe.observe` connects
and watches the vehicle for a few seconds without changing anything on it (rate probes are
read first and restored), then :func:`run_checks` turns the :class:`Observation` into one
:class:`Check` per line — ok, warn or fail, what was seen, what to do. The checks are pure
functions of the observation and the profile (:mod:`.checks`, :mod:`.signals`,
:mod:`.depth`, :mod:`.settings`), so a front end can re-run them for another profile without reconnecting.
"""

from __future__ import annotations

from collections.abc import Sequence

from gcs import measured
from gcs.errors import MissionError
from gcs.preflight.checks import (
    LEVELS,
    Check,
    Level,
    Observation,
    Probe,
    boot,
    ekf,
    gcs_sysid,
    identity,
    one_pilot,
    signing,
    stations,
)
from gcs.preflight.depth import depth_sensor
from gcs.preflight.observe import observe
from gcs.preflight.settings import (
    battery,
    envelope,
    gcs_failsafe,
    legs,
    override_time,
    pilot_failsafe,
    pilot_gain,
    start_depth,
    start_heading,
)
from gcs.preflight.signals import positioning, signal_checks
from gcs.profile import Profile
from gcs.runtime.session import Session

__all__ = ["Check", "Level", "Observation", "Probe", "LEVELS", "run_checks", "preflight", "failures", "refusal",
           "summary", "as_json", "probes_restored", "observe", "require", "notes"]


def probes_restored(obs: Observation) -> Check:
    """Every interval the check changed is back to what it was."""
    left = [f"{p.name} ({p.restored_us} us, was {p.before_us} us)" for p in obs.probes.values() if not p.restored]
    if left:
        return Check("rates restored", "warn", "not confirmed for " + ", ".join(left),
                     "the vehicle may stream those at other rates than before the check; reboot it to reset them")
    n = sum(1 for p in obs.probes.values() if p.before_us is not None)
    return Check("rates restored", "ok", f"{n} message intervals probed and put back as they were")


def run_checks(obs: Observation, profile: Profile) -> list[Check]:
    """Every check, in checklist order (identity, readiness, signals, link, settings, profile)."""
    if obs.error is not None or not obs.heard_vehicle:
        head = identity(obs)
        if obs.error:
            head = Check(head.name, "fail", obs.error, head.action)
        return [head]
    checks = [identity(obs), gcs_sysid(obs), signing(obs), ekf(obs), boot(obs)]
    checks += signal_checks(obs, profile) + [depth_sensor(obs, profile)]
    checks += [positioning(obs, profile), stations(obs), one_pilot(obs), probes_restored(obs)]
    checks += [pilot_failsafe(obs), gcs_failsafe(obs), pilot_gain(obs, profile), override_time(obs)]
    checks += [battery(obs, profile), start_depth(obs, profile), start_heading(obs, profile), envelope(obs, profile),
               legs(obs, profile)]
    return checks


async def preflight(session: Session, profile: Profile) -> tuple[Observation, list[Check]]:
    """Observe the vehicle on ``session`` (opened if needed) and check it against ``profile``."""
    obs = await observe(session, profile)
    if obs.heard_vehicle:  # what earlier runs measured of it (gcs.measured: a file, read here at the edge)
        obs.measured, obs.measured_problem = measured.load(measured.key_of(obs))
    return obs, run_checks(obs, profile)


async def require(session: Session, profile: Profile) -> tuple[Observation, list[Check]]:
    """The checks before a mission arms (``gcs run``): the observation and the checks, or
    MissionError with the first failing one's line (the link is closed then: nothing was
    commanded)."""
    obs, checks = await preflight(session, profile)
    reason = refusal(checks)
    if reason is not None:
        await session.link.close()
        raise MissionError(f"{reason} (gcs run --skip-preflight flies anyway)")
    return obs, checks


def notes(checks: Sequence[Check] | None) -> list[str]:
    """The lines a mission logs (events.log) about the preflight before it: the warnings, or
    that it was skipped."""
    if checks is None:
        return ["preflight skipped (--skip-preflight)"]
    return [f"preflight: {summary(checks)}"] + [f"preflight: {c.line()}" for c in checks if c.level == "warn"]


def failures(checks: Sequence[Check]) -> list[Check]:
    return [c for c in checks if c.level == "fail"]


def refusal(checks: Sequence[Check]) -> str | None:
    """The one-line reason to refuse a start (the first failing check), or None."""
    bad = failures(checks)
    if not bad:
        return None
    more = f" (and {len(bad) - 1} more failing check{'s' if len(bad) > 2 else ''})" if len(bad) > 1 else ""
    c = bad[0]
    return f"preflight: {c.name}: {c.seen}" + (f" -> {c.action}" if c.action else "") + more


def summary(checks: Sequence[Check]) -> str:
    """``14 ok, 2 warn, 0 fail``."""
    return ", ".join(f"{sum(1 for c in checks if c.level == lvl)} {lvl}" for lvl in LEVELS)


def as_json(obs: Observation, checks: Sequence[Check], wall_s: float | None = None) -> dict[str, object]:
    """The checklist for scripts: checks, counts, whether it passed, the measured rates."""
    return {
        "ok": not failures(checks),
        "counts": {lvl: sum(1 for c in checks if c.level == lvl) for lvl in LEVELS},
        "checks": [c.as_dict() for c in checks],
        "rates_hz": {p.name: {"asked": p.asked_hz, "seen": round(p.rate_hz, 2)} for p in obs.probes.values()},
        "link": obs.link,
        "duration_s": round(obs.duration_s, 3) if wall_s is None else round(wall_s, 3),
    }
