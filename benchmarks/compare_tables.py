"""Tables of a ``gcs compare`` report, printed: for the docs' generated blocks (benchmarks/report.py).

Run: ``python benchmarks/compare_tables.py [--table TITLE ...] -- COMPARE ARGS`` — runs
``gcs compare COMPARE ARGS --no-plots`` into a temporary directory and prints, for each
``--table`` (default: "The paper's table"), that section's markdown table from the report's
``report.md`` as written, under the command it ran. A missing section is said, not skipped.
Asserts nothing; exit 1 if the comparison fails.
"""

from __future__ import annotations

import argparse
import itertools
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TABLE = "The paper's table"


def table(report: Path, title: str) -> list[str]:
    """The rows of the first markdown table under ``## title`` in ``report``."""
    lines = report.read_text(encoding="utf-8").splitlines()
    head = f"## {title}"
    if head not in lines:
        return [f"(no section {title!r} in report.md)"]
    rows = itertools.dropwhile(lambda ln: not ln.startswith("|"), lines[lines.index(head) + 1:])
    return list(itertools.takewhile(lambda ln: ln.startswith("|"), rows)) or [f"(no table under {title!r})"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="append", help=f"a report section to print (default: {DEFAULT_TABLE!r})")
    ap.add_argument("compare", nargs=argparse.REMAINDER, help="-- then the arguments of gcs compare")
    args = ap.parse_args(argv)
    compare = args.compare[1:] if args.compare[:1] == ["--"] else args.compare
    if not compare:
        ap.error("give gcs compare's arguments after --")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "gcs", "compare", *compare, "--no-plots", "--out", tmp]
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"gcs compare failed (exit {r.returncode}): {r.stderr.strip()[-400:]}", file=sys.stderr)
            return 1
        report = next(Path(tmp).glob("compare-*/report.md"))
        print(f"gcs compare {shlex.join(compare)}")
        for title in args.table or [DEFAULT_TABLE]:
            print()
            print(f"{title}:")
            print("\n".join(table(report, title)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
