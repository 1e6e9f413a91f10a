"""Dry-run speed: mission seconds per wall second, and where the wall time goes.

Run: ``python benchmarks/dryrun_speed.py [--repeat 3] [PROFILE ...]`` (default: the shipped
50 Hz and 10 Hz tuned profiles). Prints figures; asserts nothing (timings on a shared
machine are noisy). Target (issue 14): the 60 s, 50 Hz dry run at >= 100x real time.

For each profile, in the same process and one after the other:

* ``clean``: ``gcs.runtime.runner.dry_run`` as ``gcs dry-run`` runs it (files written to a
  temporary directory), best of ``--repeat``. ``x real time`` is the mission's 60 s over the
  wall time of the whole dry run, the vehicle's boot (the app waits ~6 s of simulated time
  for its EKF) included, as ``gcs dry-run`` prints it.
* ``breakdown``: one more run with timers on the boundaries of the parts, each part's time
  exclusive of the parts it calls (a stack of timers):

  - ``sim``: the simulated vehicle (its 100 Hz loop, physics, sensors, streams, command
    handling), :class:`sitl.ardusub.ArduSubVehicle` ``advance`` and ``receive``;
  - ``codec``: pymavlink encode and decode, both sides (:class:`gcs.link.codec.Codec`);
  - ``app link``: the app's link and vehicle facade on each received frame (``Link.feed``);
  - ``app step``: the loop's stages (:meth:`gcs.runtime.mission.Mission.step` without its
    observers);
  - ``logging``: the observers (CSV row, snapshot, loop statistics) and the tlog;
  - ``event loop``: everything else (asyncio, the lock-step clock, the mission's waits).

  On a shared machine the wall figure moves with the load; the CPU figure (this process's
  CPU time) much less, so compare builds by it when other work is running.

  The timers cost a little (about 0.3 us per timed call), so the breakdown's total is a bit
  above the clean run's; the parts are shown as ms per mission second and as shares.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from gcs.link.codec import Codec, use_mavlink2

PROFILES = ("profiles/tuned-smcft-50hz.yaml", "profiles/tuned-smcft-10hz.yaml")
PARTS = ("sim", "codec", "app link", "app step", "logging", "event loop")


class _Ledger:
    """Exclusive wall time per part: entering a part stops the clock of the one it interrupts."""

    def __init__(self) -> None:
        self.s: dict[str, float] = dict.fromkeys(PARTS, 0.0)
        self.calls: dict[str, int] = dict.fromkeys(PARTS, 0)
        self._stack: list[str] = ["event loop"]
        self._t = time.perf_counter()

    def wrap(self, part: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        stack, s, calls = self._stack, self.s, self.calls

        def timed(*args: Any, **kwargs: Any) -> Any:
            now = time.perf_counter()
            s[stack[-1]] += now - self._t
            self._t = now
            stack.append(part)
            calls[part] += 1
            try:
                return fn(*args, **kwargs)
            finally:
                now = time.perf_counter()
                s[stack.pop()] += now - self._t
                self._t = now

        return timed

    def close(self) -> None:
        now = time.perf_counter()
        self.s[self._stack[-1]] += now - self._t
        self._t = now


def _targets() -> list[tuple[Any, str, str]]:
    from gcs.link import TlogWriter
    from gcs.link.link import Link
    from gcs.runtime.record import LoopStatsObserver, RunLogObserver, SnapshotObserver
    from sitl.ardusub import ArduSubVehicle

    return [
        (ArduSubVehicle, "advance", "sim"), (ArduSubVehicle, "receive", "sim"),
        (Codec, "encode", "codec"), (Codec, "decode", "codec"),
        (Link, "feed", "app link"),
        (RunLogObserver, "__call__", "logging"), (SnapshotObserver, "__call__", "logging"),
        (LoopStatsObserver, "__call__", "logging"), (TlogWriter, "write", "logging"),
    ]


@contextmanager
def _timed(ledger: _Ledger) -> Iterator[None]:
    from gcs.runtime.mission import Mission

    saved = []
    for cls, name, part in _targets():
        fn = cls.__dict__[name]
        saved.append((cls, name, fn))
        setattr(cls, name, ledger.wrap(part, fn))
    step = Mission.__dict__["step"]
    saved.append((Mission, "step", step))
    Mission.step = ledger.wrap("app step", step)
    try:
        yield
    finally:
        for cls, name, fn in saved:
            setattr(cls, name, fn)
        ledger.close()


def _one(profile: Any) -> tuple[float, float, float]:
    """(wall s, CPU s of this process, mission s) of one dry run of ``profile``."""
    from gcs.runtime.runner import dry_run

    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        res = dry_run(profile, out_dir=tmp)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, float(res.metrics["duration_s"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("profiles", nargs="*", default=list(PROFILES))
    ap.add_argument("--repeat", type=int, default=3, help="clean runs per profile, best kept (default 3)")
    args = ap.parse_args(argv)
    use_mavlink2()
    from gcs.profile import load_profile

    for path in args.profiles:
        profile = load_profile(path)
        _one(profile)  # warm-up: imports, caches
        runs = [_one(profile) for _ in range(max(1, args.repeat))]
        wall, mission_s = min(r[0] for r in runs), runs[0][2]
        cpu = min(r[1] for r in runs)
        ledger = _Ledger()
        with _timed(ledger):
            t_wall, _, _ = _one(profile)
        print(f"{path}: {mission_s:g} s mission in {wall:.3f} s wall: {mission_s / wall:.1f}x real time; "
              f"{cpu:.3f} s CPU: {mission_s / cpu:.1f}x per CPU second (best of {args.repeat}); "
              f"timed run {t_wall:.3f} s wall")
        total = sum(ledger.s.values())
        for part in PARTS:
            s = ledger.s[part]
            print(f"  {part:<11} {s * 1e3 / mission_s:7.2f} ms per mission s  {100 * s / total:5.1f} %"
                  f"  ({ledger.calls[part]} timed calls)" if part != "event loop"
                  else f"  {part:<11} {s * 1e3 / mission_s:7.2f} ms per mission s  {100 * s / total:5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
