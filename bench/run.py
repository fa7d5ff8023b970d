"""Run every benchmark: ``python bench/run.py [--json FILE] [--only NAME ...]``.

Prints a table; with ``--json`` writes ``{"results": [{name, unit, median, p99, peer,
peer_median, ratio}]}``. Peers are measured in the same run; ratio = ours / peer.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from harness import run_case  # noqa: E402

MODULES = [
    "bench_robot",
    "bench_control",
    "bench_dmp",
    "bench_gmm",
    "bench_ds",
    "bench_capability",
    "bench_sim",
    "bench_study",
    "bench_ticks",
    "bench_runtime",
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", type=Path, help="write the results to this file")
    ap.add_argument("--only", nargs="*", help="names of the cases to run")
    args = ap.parse_args(argv)
    results = []
    for mod_name in MODULES:
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as exc:
            if exc.name == mod_name:
                continue
            raise
        for case in mod.cases():
            if args.only and case.name not in args.only:
                continue
            row = run_case(case)
            results.append(row)
            _print_row(row)
    if args.json:
        args.json.write_text(json.dumps({"results": results}, indent=2))
    return 0


def _print_row(row: dict) -> None:
    line = f"{row['name']:<16} median {row['median']:10.2f} {row['unit']:<3} p99 {row['p99']:10.2f}"
    if "peer" in row:
        line += f"   peer {row['peer']:<28} {row['peer_median']:10.2f}   ratio {row['ratio']:.3f}"
    print(line, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
