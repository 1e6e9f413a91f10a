"""The whole :class:`Profile`: its sections, and the checks that span them (a model validator reading the
sections it compares, so nothing depends on the order fields are validated in)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Self

from pydantic import BeforeValidator, Field, ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from gcs.profile.control import ControllerConfig, DifferentiatorConfig, EstimatorConfig
from gcs.profile.legs import legs_flyable
from gcs.profile.per_axis import resolve
from gcs.profile.pilot import PilotConfig
from gcs.profile.run import ConnectionConfig, LoggingConfig, LoopConfig, MissionConfig, OutputConfig, SafetyConfig
from gcs.profile.sim import SimConfig
from gcs.profile.trajectory import ConstantRef, MoveRef, SinusoidRef, TrajectoryConfig, WaypointsRef, check_axes
from gcs.profile.types import CONFIG, Section, Text, expect, fail, from_yaml, show

MAX_FLEET = 32  # vehicles in one fleet section


def _fleet(value: Any) -> tuple[dict[str, Any], ...] | None:
    """The members' overrides, shape only (:func:`gcs.profile.parse_profile` validates each as a profile)."""
    if value is None:
        return value
    if not isinstance(value, (list, tuple)) or not value:
        fail(f"expected a non-empty list of per-vehicle overrides, got {show(value)}")
    if len(value) > MAX_FLEET:
        fail(f"at most {MAX_FLEET} vehicles, got {len(value)}")
    for i, member in enumerate(value):
        if not isinstance(member, dict):
            fail(f"expected a mapping of profile keys to override, got {show(member)}", i)
        if "fleet" in member:
            fail("a fleet member cannot have a fleet of its own", i, "fleet")
    return tuple(value)


@dataclass(frozen=True, kw_only=True, config=CONFIG)
class Profile(Section):
    """A whole validated mission profile: ``fleet`` holds per-vehicle overrides (:func:`gcs.profile.fleet_members`);
    ``source`` is where it was read from (not compared, not written out)."""
    # A name: some non-space character, no slash, no control character.
    name: Annotated[Text, Field(pattern=r"^[^/\\\x00-\x1f]*[^/\\\s\x00-\x1f][^/\\\x00-\x1f]*$"),
                    expect("a non-empty name without slashes or control characters")]
    description: Text = ""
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
    pilot: PilotConfig = PilotConfig()
    sim: SimConfig = SimConfig()
    fleet: Annotated[tuple[dict[str, Any], ...] | None, BeforeValidator(_fleet)] = None
    source: str = dataclasses.field(default="<profile>", compare=False)

    @model_validator(mode="before")
    @classmethod
    def _implicit(cls, data: Any, info: ValidationInfo) -> Any:
        """YAML mode: the name defaults to the file's stem; absent sections other checks need are validated from {}."""
        if not from_yaml(info) or not isinstance(data, dict):
            return data
        source = info.context.get("source", "") if isinstance(info.context, dict) else ""
        # validated from {} as YAML, so that their per-axis defaults are checked against controller.axes
        absent = dict.fromkeys(("differentiator", "trajectory"))
        return {"name": Path(source).stem.strip("<>") or "profile", **absent, **data}

    @model_validator(mode="after")
    def _across_sections(self, info: ValidationInfo) -> Self:
        """The checks that compare sections: t_b against the mission and the loop, the per-axis values and the
        references against ``controller.axes``, the depths against the envelope."""
        c = self.controller
        if not from_yaml(info):  # Python values are taken as given
            return self._envelope()
        if c.t_b_s is not None and c.type == "smcft":
            if c.t_b_s > self.mission.duration_s:
                fail(f"{c.t_b_s:g} s is longer than mission.duration_s ({self.mission.duration_s:g} s)",
                     "controller", "t_b_s")
            if c.t_b_s < 2.0 * self.loop.period_s:
                fail(f"{c.t_b_s:g} s is shorter than two loop periods at loop.rate_hz = {self.loop.rate_hz:g} "
                     "(the time-base generator would not be sampled)", "controller", "t_b_s")
        levant = self.differentiator.type == "levant"
        resolve(self.differentiator, c.axes, ("differentiator",), needs={"lipschitz": levant})
        check_axes(self.trajectory, c.axes, self.mission.duration_s)
        return self._envelope()

    def _envelope(self) -> Self:
        """Depth references inside [min_depth_m, max_depth_m]; for a dry run, the start too."""
        lo, hi = self.safety.min_depth_m, self.safety.max_depth_m
        env = f"outside the safety envelope [{lo:g}, {hi:g}] m (safety.min_depth_m, safety.max_depth_m)"
        z = self.trajectory.z
        if isinstance(z, SinusoidRef):
            for extreme in (z.offset - z.amplitude, z.offset + z.amplitude):
                if not lo <= extreme <= hi:
                    fail(f"the sinusoid (offset {z.offset:g} m ± amplitude {z.amplitude:g} m) reaches "
                         f"{extreme:g} m, {env}", "trajectory", "z")
        if isinstance(z, ConstantRef) and not lo <= z.value <= hi:
            fail(f"depth {z.value:g} m is {env}", "trajectory", "z", "value")
        if isinstance(z, MoveRef) and not lo <= z.target <= hi:
            fail(f"depth {z.target:g} m is {env}", "trajectory", "z", "target")
        for i, (_, v) in enumerate(z.points if isinstance(z, WaypointsRef) else ()):
            if not lo <= v <= hi:
                fail(f"depth {v:g} m is {env}", "trajectory", "z", "points", i, 1)
        legs_flyable(self.mission.legs, lo, hi, env, self.controller.axes)
        # The sim section only matters for dry runs; there, starting outside would stop the run at once.
        if self.connection.url == "sitl" and not lo <= self.sim.initial_depth_m <= hi:
            fail(f"{self.sim.initial_depth_m:g} m is {env} (dry run)", "sim", "initial_depth_m")
        return self

