"""The whole profile: its sections in validation order, and the checks across them."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Self

from pydantic import BeforeValidator, ConfigDict, ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.estimator import EstimatorConfig
from gcs.profile.fields import FrozenDict, Section, ctx, fail, fmt, freeze, show, string, text, yaml_mode
from gcs.profile.models import (
    ConnectionConfig,
    ControllerConfig,
    DifferentiatorConfig,
    LoggingConfig,
    LoopConfig,
    MissionConfig,
    OutputConfig,
    SafetyConfig,
    SimConfig,
)
from gcs.profile.trajectory import ConstantRef, MoveRef, SinusoidRef, TrajectoryConfig, WaypointsRef

#: At most this many vehicles in one fleet section.
MAX_FLEET = 32


def _name(value: Any) -> str:
    name = text(value, nonempty=True)
    if any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
        fail(f"expected a name without slashes or control characters, got {show(name)}")
    return name


def _fleet(value: Any) -> tuple[FrozenDict, ...] | None:
    """The members' overrides, shape only (each member is validated as a whole profile by
    :func:`gcs.profile.yaml_io.parse_profile`)."""
    if value is None or (isinstance(value, tuple) and all(isinstance(m, FrozenDict) for m in value)):
        return value
    if not isinstance(value, list) or not value:
        fail(f"expected a non-empty list of per-vehicle overrides, got {show(value)}")
    if len(value) > MAX_FLEET:
        fail(f"at most {MAX_FLEET} vehicles, got {len(value)}")
    for i, member in enumerate(value):
        if not isinstance(member, dict):
            fail(f"expected a mapping of profile keys to override, got {show(member)}", i)
        if "fleet" in member:
            fail("a fleet member cannot have a fleet of its own", i, "fleet")
    return tuple(freeze(m) for m in value)


@dataclass(frozen=True, kw_only=True, config=ConfigDict(extra="forbid", arbitrary_types_allowed=True))
class Profile(Section):
    """A whole validated mission profile.

    ``name`` defaults to the file's stem; ``fleet`` holds per-vehicle override mappings (see
    :func:`gcs.profile.fleet_members`); ``source`` is where it was read from (not part of
    equality, not written out).
    """

    # Field order is validation order: loop and mission before the controller (t_b_s needs
    # them), the controller before the sections that depend on its axes.
    name: Annotated[str, BeforeValidator(_name)]
    description: Annotated[str, string(nonempty=False)] = ""
    connection: ConnectionConfig = ConnectionConfig()
    output: OutputConfig = OutputConfig()
    loop: LoopConfig = LoopConfig()
    mission: MissionConfig = MissionConfig()
    controller: ControllerConfig
    differentiator: DifferentiatorConfig = DifferentiatorConfig()
    estimator: EstimatorConfig = EstimatorConfig()
    trajectory: TrajectoryConfig
    safety: SafetyConfig = SafetyConfig()
    logging: LoggingConfig = LoggingConfig()
    sim: SimConfig = SimConfig()
    fleet: Annotated[tuple[FrozenDict, ...] | None, BeforeValidator(_fleet)] = None
    source: str = dataclasses.field(default="<profile>", compare=False)

    @model_validator(mode="before")
    @classmethod
    def _implicit(cls, data: Any, info: ValidationInfo) -> Any:
        """YAML mode: the name defaults to the file's stem; the sections whose values other
        checks use are validated from {} when absent (an absent trajectory then reports every
        driven axis as lacking its reference)."""
        if not yaml_mode(info) or not isinstance(data, dict):
            return data
        stem = Path(ctx(info).get("source", "")).stem.strip("<>")
        absent = dict.fromkeys(("loop", "mission", "differentiator", "trajectory"))  # validated from {}
        return {"name": stem or "profile", **absent, **data}

    @model_validator(mode="after")
    def _envelope(self) -> Self:
        """Depth references inside [min_depth_m, max_depth_m]; for a dry run, the start too."""
        lo, hi = self.safety.min_depth_m, self.safety.max_depth_m
        env = f"outside the safety envelope [{fmt(lo)}, {fmt(hi)}] m (safety.min_depth_m, safety.max_depth_m)"
        z = self.trajectory.z
        if isinstance(z, ConstantRef) and not lo <= z.value <= hi:
            fail(f"depth {fmt(z.value)} m is {env}", "trajectory", "z", "value")
        if isinstance(z, SinusoidRef):
            for extreme in (z.offset - z.amplitude, z.offset + z.amplitude):
                if not lo <= extreme <= hi:
                    fail(f"the sinusoid (offset {fmt(z.offset)} m ± amplitude {fmt(z.amplitude)} m) reaches "
                         f"{fmt(extreme)} m, {env}", "trajectory", "z")
        if isinstance(z, MoveRef) and not lo <= z.target <= hi:
            fail(f"depth {fmt(z.target)} m is {env}", "trajectory", "z", "target")
        if isinstance(z, WaypointsRef):
            for i, (_, v) in enumerate(z.points):
                if not lo <= v <= hi:
                    fail(f"depth {fmt(v)} m is {env}", "trajectory", "z", "points", i, 1)
        # The sim section only matters for dry runs; there, starting outside the envelope
        # would stop the run at once.
        if self.connection.url == "sitl" and not lo <= self.sim.initial_depth_m <= hi:
            fail(f"{fmt(self.sim.initial_depth_m)} m is {env} (dry run)", "sim", "initial_depth_m")
        return self
