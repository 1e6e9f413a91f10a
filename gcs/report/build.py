"""``report.md``, ``summary.json`` and the figures for a set of runs; the ``gcs report`` command.

Runs are grouped by every profile value that differs between them, the seed aside
(:mod:`gcs.report.grouping`); each group's numbers are the mean and sample standard
deviation over its runs (seeds). Every number is recomputed from the
runs' samples (:mod:`gcs.report.metrics`), from ``telemetry.csv`` or, when it is missing,
from ``mission.tlog``; the report says which.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterable, Sequence
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.report import paper
from gcs.report.grouping import Group, group_runs
from gcs.report.metrics import DEPTH_BAND_M, YAW_BAND_DEG, MeanStd, mean_std
from gcs.report.runs import RunData, find_run_dirs, load_run

if TYPE_CHECKING:
    from gcs.profile.plant import Plant

__all__ = ["Group", "group_runs", "build_report", "write_report", "headline_text", "report_from_dirs",
           "stamp_dir", "render_markdown", "summary_dict"]

_NAMES = {"pid": "PID", "asmc": "asymptotic SMC", "smcft": "SMC-FT"}


# -- formatting -----------------------------------------------------------------------------

def _ms(st: MeanStd, digits: int, scale: float = 1.0) -> str:
    """``mean ± std`` (std omitted for one value); a trailing note for missing values."""
    if st["mean"] is None:
        text = "—"
    elif st["std"] is None:
        text = f"{st['mean'] * scale:.{digits}f}"
    else:
        text = f"{st['mean'] * scale:.{digits}f} ± {st['std'] * scale:.{digits}f}"
    if st["missing"]:
        text += f" ({st['missing']} of {st['n'] + st['missing']} none)"
    return text


def _paper_cell(row: dict[str, float] | None, key: str, digits: int) -> str:
    return "—" if row is None else f"{row[key]:.{digits}f}"


def _conv_cell(st: MeanStd) -> str:
    total = st["n"] + st["missing"]
    if st["n"] == 0:
        return f"never (0 of {total} runs)"
    text = f"{st['mean']:.2f}" if st["std"] is None else f"{st['mean']:.2f} ± {st['std']:.2f}"
    if st["missing"]:
        text += f" ({st['n']} of {total} runs; the others never)"
    return text


def _fmt_vec(v: Iterable[float]) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "]"


def _conditions(groups: list[Group]) -> list[str]:
    """The conditions lines: rate, duration, depth source and noise, currents, seeds, gains."""
    def uniq(fn: Callable[[RunData], str]) -> list[str]:
        vals: list[str] = []
        for g in groups:
            for r in g.runs:
                v = fn(r)
                if v not in vals:
                    vals.append(v)
        return vals

    def one(vals: list[str], unit: str = "") -> str:
        return ", ".join(f"{v}{unit}" for v in vals)

    rates = uniq(lambda r: f"{r.rate_hz:g}")
    durs = uniq(lambda r: f"{r.profile.mission.duration_s:g}")
    srcs = uniq(lambda r: r.profile.mission.depth_source.upper())
    noise = uniq(lambda r: f"{r.profile.sim.depth_noise_m * 1000:g}")
    cur = uniq(lambda r: _fmt_vec(r.profile.sim.current_ned_mps))
    sig = uniq(lambda r: f"{r.profile.sim.current_sigma_mps:g}")
    bat = uniq(lambda r: f"{r.profile.sim.battery_v:g}")
    seeds = sorted({r.seed for g in groups for r in g.runs})
    where = uniq(lambda r: "in-process simulator (dry run)" if r.profile.connection.url == "sitl"
                 else f"vehicle at {r.profile.connection.url}")
    dry = any(r.profile.connection.url == "sitl" for g in groups for r in g.runs)
    sim = (f"simulated depth noise {one(noise, ' mm')} (1 sigma); water current {one(cur)} m/s NED with "
           f"{one(sig, ' m/s')} fluctuation (1 sigma); battery {one(bat, ' V')}; "
           f"seeds {', '.join(str(s) for s in seeds)}. The simulator is not adjusted per controller."
           if dry else "the profiles' sim settings do not apply (not dry runs).")
    lines = [
        f"**Conditions:** {one(rates, ' Hz')} control loop; {one(durs, ' s')} missions; {one(where)}; "
        f"depth from {one(srcs)}; {sim}",
        "",
        "Gains as read from the profiles (SI: N, m, s on z; N·m, rad, s on roll and yaw):",
        "",
    ]
    seen = set()
    for g in groups:
        if g.profile_name in seen:
            continue
        seen.add(g.profile_name)
        prof = g.runs[0].profile
        c = prof.controller
        lines.append(f"- `{g.profile_name}` ({_NAMES.get(c.type, c.type)}, {g.label}; {prof.loop.rate_hz:g} Hz, "
                     f"depth from {prof.mission.depth_source.upper()}, {prof.differentiator.type} differentiator): "
                     f"{paper.gains_text(c)}")
    return lines


def _against_paper(groups: list[Group]) -> list[str]:
    """One factual line per row that has the paper's figures: ours, theirs, the ratio."""
    out = []
    for g in groups:
        prow = paper.paper_row(g.controller, g.t_b_s, g.paper_gains)
        if prow is None:
            continue
        parts = []
        for key, name, unit, d in (("depth_rmse_cm", "depth RMSE", " cm", 2), ("yaw_rmse_deg", "yaw RMSE", " deg", 2),
                                   ("u_rms", "u_rms", "", 3)):
            m = g.stat(key)["mean"]
            if m is None:
                parts.append(f"{name}: none (the RMSE window never opened)")
            else:
                parts.append(f"{name} {m:.{d}f}{unit} vs the paper's {prow[key]:.{d}f}{unit} (x{m / prow[key]:.2f})")
        tb = "" if g.t_b_s is None else f", t_b = {g.t_b_s:g} s"
        out.append(f"- {_NAMES.get(g.controller, g.controller)} ({g.profile_name}{tb}, {g.rate_hz:g} Hz): "
                   + "; ".join(parts) + ".")
    return out


def render_markdown(groups: list[Group], figures: list[tuple[str, str]], figure_note: str | None,
                    title: str, command: str | None = None, failures: list[str] | None = None,
                    base: Path | None = None, plant: Plant | None = None) -> str:
    """The text of ``report.md`` (pure: everything it shows is passed in)."""
    n_runs = sum(len(g.runs) for g in groups)
    sources: dict[str, int] = {}
    for g in groups:
        for r in g.runs:
            sources[r.source] = sources.get(r.source, 0) + 1
    L: list[str] = [f"# {title}", ""]
    if command:
        L += [f"Made by `{command}`.", ""]
    if plant is not None:  # the file may change later: its hash says which one flew
        L += [f"Flown for plant: {plant.label}.", ""]
    L += [f"{n_runs} runs; numbers recomputed from their samples: "
          + ", ".join(f"{k} ({v} runs)" for k, v in sorted(sources.items()))
          + ". metrics.json is not read.", ""]
    L += _conditions(groups) + [""]

    L += ["## The paper's table", "",
          "Mean ± sample standard deviation over seeds; the paper's own figures (pool experiment, 10 Hz, "
          "NOTES.md) beside ours where the gains are the paper's. RMSE windows as in the paper: "
          "t > t_b for SMC-FT, from the first crossing of the desired trajectory for PID and the "
          "asymptotic SMC (NOTES 7); u_rms is eq. (40) over the six thrusters (NOTES 8).", "",
          "| controller | profile | gains | t_b (s) | runs | depth RMSE (cm) | paper | yaw RMSE (deg) | paper "
          "| u_rms | paper | energy (J) |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in groups:
        prow = paper.paper_row(g.controller, g.t_b_s, g.paper_gains)
        L.append(
            f"| {_NAMES.get(g.controller, g.controller)} | {g.profile_name} | {g.label} | "
            f"{'—' if g.t_b_s is None else f'{g.t_b_s:g}'} | {len(g.runs)} | "
            f"{_ms(g.stat('depth_rmse_cm'), 2)} | {_paper_cell(prow, 'depth_rmse_cm', 2)} | "
            f"{_ms(g.stat('yaw_rmse_deg'), 2)} | {_paper_cell(prow, 'yaw_rmse_deg', 2)} | "
            f"{_ms(g.stat('u_rms'), 3)} | {_paper_cell(prow, 'u_rms', 3)} | {_ms(g.stat('energy_j'), 0)} |")
    L.append("")
    against = _against_paper(groups)
    if against:
        L += ["Against the paper (ours / theirs; the paper's gains are run as they are, nothing in the "
              "simulator is adjusted):", ""] + against + [""]

    ft = [g for g in groups if g.controller == "smcft"]
    L += ["## Convergence time against t_b", ""]
    if ft:
        L += [f"Convergence time: from the controller's start until |error| stays within "
              f"{DEPTH_BAND_M * 100:g} cm (depth) / {YAW_BAND_DEG:g} deg (heading) to the end of the run; "
              "\"never\" when the run ends outside the band. The RMSE is over t > t_b.", "",
              "| profile | gains | t_b (s) | runs | depth converged at (s) | heading converged at (s) "
              "| depth RMSE after t_b (cm) | yaw RMSE after t_b (deg) | max depth error after t_b (cm) |",
              "|---|---|---|---|---|---|---|---|---|"]
        for g in ft:
            L.append(
                f"| {g.profile_name} | {g.label} | {g.t_b_s:g} | {len(g.runs)} | "
                f"{_conv_cell(g.stat('convergence_time_s', 'depth'))} | "
                f"{_conv_cell(g.stat('convergence_time_s', 'yaw'))} | "
                f"{_ms(g.stat('depth_rmse_cm'), 2)} | {_ms(g.stat('yaw_rmse_deg'), 2)} | "
                f"{_ms(g.stat('max_abs_error_after', 'depth'), 2, 100.0)} |")
    else:
        L.append("No finite-time (SMC-FT) runs: no t_b sweep.")
    L.append("")

    L += ["## Energy", "",
          "Electrical energy of the six thrusters over the run, from the T200 power model at the profile's "
          "battery voltage (CSV: the logged power_w per step, held for one period; tlog: the power of the "
          "SERVO_OUTPUT_RAW coefficients, held to the next message).", "",
          "| controller | profile | t_b (s) | energy (J) | mean power (W) | u_rms per thruster 1-6 (mean over runs) |",
          "|---|---|---|---|---|---|"]
    for g in groups:
        e = g.stat("energy_j")
        durs = [m["duration_s"] for m in g.metrics]
        powers = mean_std([m["energy_j"] / d if m["energy_j"] is not None and d > 0 else None
                           for m, d in zip(g.metrics, durs, strict=True)])
        per = []
        for i in range(6):
            st = mean_std([m["u_rms_per_thruster"][i] for m in g.metrics])
            per.append("—" if st["mean"] is None else f"{st['mean']:.3f}")
        L.append(f"| {_NAMES.get(g.controller, g.controller)} | {g.profile_name} | "
                 f"{'—' if g.t_b_s is None else f'{g.t_b_s:g}'} | {_ms(e, 0)} | {_ms(powers, 1)} | "
                 f"{', '.join(per)} |")
    L.append("")

    L += ["## Figures", ""]
    if figure_note:
        L += [figure_note, ""]
    for path, caption in figures:
        L += [f"**{caption}**", "", f"![{caption}]({path})", ""]

    L += ["## Runs", "",
          "| run | profile | controller | t_b (s) | seed | source | depth RMSE (cm) | yaw RMSE (deg) | u_rms "
          "| energy (J) |",
          "|---|---|---|---|---|---|---|---|---|---|"]

    def f(v: float | None, d: int) -> str:
        return "—" if v is None else f"{v:.{d}f}"

    for g in groups:
        for r, m in zip(g.runs, g.metrics, strict=True):
            name = r.run_dir.name
            if base is not None:
                try:
                    name = str(r.run_dir.resolve().relative_to(base.resolve()))
                except ValueError:
                    name = str(r.run_dir)
            L.append(f"| {name} | {g.profile_name} | {g.controller} | "
                     f"{'—' if g.t_b_s is None else f'{g.t_b_s:g}'} | {r.seed} | {r.source} | "
                     f"{f(m['depth_rmse_cm'], 2)} | {f(m['yaw_rmse_deg'], 2)} | {f(m['u_rms'], 3)} | "
                     f"{f(m['energy_j'], 0)} |")
    notes = sorted({f"{r.run_dir.name}: {n}" for g in groups for r in g.runs for n in r.notes})
    if notes:
        L += ["", "Reconstruction notes (tlog):", ""] + [f"- {n}" for n in notes]
    if failures:
        L += ["", "## Failed runs", ""] + [f"- {x}" for x in failures]
    return "\n".join(L) + "\n"


def summary_dict(groups: list[Group], failures: list[str] | None = None,
                 figures: list[tuple[str, str]] | None = None) -> dict[str, Any]:
    """The numbers of the tables as a JSON-able dict (``summary.json``)."""
    out_groups = []
    for g in groups:
        prow = paper.paper_row(g.controller, g.t_b_s, g.paper_gains)
        out_groups.append({
            "key": g.key,
            "profile": g.profile_name,
            "controller": g.controller,
            "t_b_s": g.t_b_s,
            "rate_hz": g.rate_hz,
            "label": g.label,
            "distinct": {k: json.loads(v) for k, v in g.distinct},
            "paper_gains": g.paper_gains,
            "n_runs": len(g.runs),
            "seeds": [r.seed for r in g.runs],
            "sources": sorted({r.source for r in g.runs}),
            "depth_rmse_cm": g.stat("depth_rmse_cm"),
            "yaw_rmse_deg": g.stat("yaw_rmse_deg"),
            "u_rms": g.stat("u_rms"),
            "energy_j": g.stat("energy_j"),
            "depth_convergence_time_s": g.stat("convergence_time_s", "depth"),
            "yaw_convergence_time_s": g.stat("convergence_time_s", "yaw"),
            "paper": prow,
            "runs": [str(r.run_dir) for r in g.runs],
        })
    runs = []
    for g in groups:
        for r, m in zip(g.runs, g.metrics, strict=True):
            runs.append({"run_dir": str(r.run_dir), "profile": g.profile_name, "seed": r.seed, **m})
    return {"groups": out_groups, "runs": runs, "failures": list(failures or []),
            "figures": [p for p, _ in (figures or [])]}


def json_safe(o: Any) -> Any:
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [json_safe(v) for v in o]
    return o


def build_report(runs: list[RunData], out_dir: str | Path, *, plots: bool = True, title: str | None = None,
                 command: str | None = None, failures: list[str] | None = None) -> Path:
    """Write ``report.md``, ``summary.json`` and ``figures/*.png`` for ``runs`` under ``out_dir``.

    Figures need matplotlib (the ``report`` extra); without it the report says so, and so
    does a line on stderr. Returns the path of ``report.md``.
    """
    return write_report(group_runs(runs), out_dir, plots=plots, title=title, command=command, failures=failures)


def write_report(groups: list[Group], out_dir: str | Path, *, plots: bool = True, title: str | None = None,
                 command: str | None = None, failures: list[str] | None = None, plant: Plant | None = None) -> Path:
    """:func:`build_report` for runs already grouped by :func:`group_runs`; ``plant``: the overlay they flew."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[tuple[str, str]] = []
    note = None
    if not plots:
        note = "Figures not drawn (--no-plots)."
    else:
        from gcs.report import figures as fig

        if not fig.available():
            note = ("Figures not drawn: matplotlib is not installed (install the optional extra: "
                    "pip install -e \".[report]\").")
            print("gcs: matplotlib is not installed: report written without figures "
                  "(pip install -e \".[report]\")", file=sys.stderr)
        else:
            figures = fig.draw_all(groups, out / "figures")
            figures = [(str(Path(p).relative_to(out)), cap) for p, cap in figures]
    md = render_markdown(groups, figures, note, title or "Comparison report", command, failures, base=out,
                         plant=plant)
    (out / "report.md").write_text(md, encoding="utf-8")
    summary = json_safe(summary_dict(groups, failures, figures))
    if plant is not None:
        summary["plant"] = plant.record()
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return out / "report.md"


def stamp_dir(base: Path, prefix: str) -> Path:
    """A new directory name ``base/<prefix>-<local time>[-n]`` that does not exist yet."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    for n in range(1000):
        d = base / (f"{prefix}-{stamp}" + (f"-{n}" if n else ""))
        if not d.exists():
            return d
    raise OSError(f"cannot pick a report directory under {base}")


def headline_text(groups: list[Group]) -> str:
    """A short plain-text table for the terminal."""
    lines = [f"{'configuration':<34} {'runs':>4} {'depth RMSE cm':>15} {'yaw RMSE deg':>14} {'u_rms':>13}"]
    for g in groups:
        d, y, u = g.stat("depth_rmse_cm"), g.stat("yaw_rmse_deg"), g.stat("u_rms")
        lines.append(f"{g.key:<34} {len(g.runs):>4} {_ms(d, 2):>15} {_ms(y, 2):>14} {_ms(u, 3):>13}")
    return "\n".join(lines)


def report_from_dirs(run_paths: Sequence[str | Path], out_dir: str | Path | None = None, *,
                     plots: bool = True) -> tuple[list[Group], Path]:
    """``gcs report``: the report of the runs under ``run_paths``, written to ``out_dir``
    (default ``reports/report-<time>``). Returns the groups and the path of ``report.md``.

    Raises
    ------
    gcs.errors.ReportError
        A path that is not a run directory, or a run that cannot be read (one line).
    """
    runs = [load_run(d) for d in find_run_dirs(run_paths)]
    out = Path(out_dir) if out_dir else stamp_dir(Path("reports"), "report")
    groups = group_runs(runs)
    md = write_report(groups, out, plots=plots, title="Report",
                      command="gcs report " + " ".join(str(r) for r in run_paths))
    return groups, md
