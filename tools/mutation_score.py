"""Print the mutation score of each pure core from mutmut's results (docs/testing.md).

Run after `mutmut run` from the repository root: `python -m tools.mutation_score`. Reads the
per-file results mutmut keeps under mutants/ and prints, per module group, how many mutants were
killed (a test failed, timed out, or the type check caught them), how many survived (including
those no test reaches), and the survivors' names for `mutmut show NAME`.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from mutmut.stats import status_by_exit_code

GROUPS = {
    "allocation": "trisar_gcs/allocation/",
    "control": "trisar_gcs/control/",
    "energy": "trisar_fleet/contract/energy.py",
    "metrics": "trisar_gcs/episode/metrics.py",
    "stats": "trisar_gcs/experiments/stats.py",
}
KILLED = {"killed", "timeout", "caught by type check", "segfault"}
SURVIVED = {"survived", "no tests"}


def _group(source: str) -> str | None:
    return next((name for name, prefix in GROUPS.items() if source.startswith(prefix)), None)


def scores(mutants_dir: Path) -> dict[str, tuple[Counter[str], list[str]]]:
    """Return, per group, the count of each status and the surviving mutants' names."""
    out: dict[str, tuple[Counter[str], list[str]]] = {}
    for meta in sorted(mutants_dir.rglob("*.py.meta")):
        source = meta.relative_to(mutants_dir).as_posix().removesuffix(".meta")
        group = _group(source)
        if group is None:
            continue
        counts, survivors = out.setdefault(group, (Counter(), []))
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            status = status_by_exit_code[code]
            counts[status] += 1
            if status in SURVIVED:
                survivors.append(name)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print one line per group and, with --survivors, every surviving mutant."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=Path, default=Path("mutants"), help="%(default)s")
    parser.add_argument("--survivors", action="store_true", help="list surviving mutants")
    args = parser.parse_args(argv)
    print(f"{'module':<12} {'mutants':>8} {'killed':>7} {'survived':>9} {'unrun':>6} {'score':>7}")
    for group, (counts, survivors) in scores(args.mutants).items():
        killed = sum(counts[s] for s in KILLED)
        survived = sum(counts[s] for s in SURVIVED)
        unrun = sum(counts.values()) - killed - survived
        score = f"{100 * killed / (killed + survived):.1f}%" if killed + survived else "-"
        print(
            f"{group:<12} {sum(counts.values()):>8} {killed:>7} {survived:>9} {unrun:>6} {score:>7}"
        )
        if args.survivors:
            for name in survivors:
                print(f"    {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
