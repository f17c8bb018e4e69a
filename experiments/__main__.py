"""python -m experiments [NAME ...] [--quick] [--out DIR] [--list]"""

from __future__ import annotations

import argparse
import inspect
import sys
import time
from pathlib import Path

from . import EXPERIMENTS, load

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "paper_figs"


def claims_table(out: Path, names) -> str:
    """Markdown table of every claim in ``out/NAME.json``."""
    import json

    rows = ["| experiment | claim | metric | value | threshold | holds |", "|---|---|---|---|---|---|"]
    for name in names:
        path = out / f"{name}.json"
        if not path.exists():
            continue
        for c in json.loads(path.read_text()).get("claims", []):
            text = c["claim"].replace("|", "\\|")  # a pipe in a claim (|e|) would split the cell
            rows.append(f"| {name} | {text} | {c['metric']} | {c['value']:.3g} | "
                        f"{c['threshold']:.3g} | {'yes' if c['holds'] else '**no**'} |")
    return "\n".join(rows)


PROG = "experiments"


class _Parser(argparse.ArgumentParser):
    """Every command-line mistake is one line ``experiments: error: ...`` and exit status 2."""

    def error(self, message):
        message = " ".join(str(message).split())
        self.exit(2, f"{PROG}: error: {message}\n")


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status.  Command-line mistakes (an unknown
    experiment, scheme or cage, a scheme without β where β is drawn, ...) print one line
    ``experiments: error: ...`` on stderr and raise ``SystemExit(2)``."""
    parser = _Parser(prog="python -m experiments", description="Regenerate the figures.")
    parser.add_argument("names", nargs="*", help="experiments to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="reduced sizes, for tests")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default: paper_figs/)")
    parser.add_argument("--cage", metavar="NAME_OR_FILE",
                        help="run on this cage instead of the paper's (built-in name or SVG/DXF/JSON/CSV "
                             "file; experiments with a fixed paper set-up refuse it); needs --out")
    parser.add_argument("--scheme", metavar="NAME",
                        help="run with this scheme only (where the experiment allows it); needs --out")
    parser.add_argument("--list", action="store_true", help="list experiments and schemes, then exit")
    parser.add_argument("--table", action="store_true",
                        help="print the claims of the results in --out as a Markdown table, then exit")
    args = parser.parse_args(argv)
    if args.table:
        print(claims_table(Path(args.out), args.names or sorted(EXPERIMENTS)))
        return 0
    if args.list:
        import coords

        print("experiments:", ", ".join(sorted(EXPERIMENTS)))
        print("schemes:    ", ", ".join(coords.available()))
        return 0
    names = args.names or list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        parser.error(f"unknown experiment(s) {', '.join(unknown)}; available: {', '.join(sorted(EXPERIMENTS))}")
    custom = {}
    if args.cage is not None:
        from coords.io import cage_from_argument

        try:
            custom["cage"] = (args.cage, cage_from_argument(args.cage))
        except (ValueError, TypeError, OSError) as exc:  # unknown name, missing or unreadable file
            parser.error(f"--cage: {exc}")
    if args.scheme is not None:
        import coords

        try:
            hermite = coords.scheme_class(args.scheme).hermite  # unknown names list the available ones
        except (ValueError, ImportError) as exc:  # ImportError: its backend is not installed
            parser.error(f"--scheme: {exc}")
        needs_beta = [n for n in names if getattr(load(n), "NEEDS_BETA", False)]
        if needs_beta and not hermite:
            with_beta = [n for n in coords.available() if coords.scheme_class(n).hermite]
            parser.error(f"--scheme {args.scheme}: {', '.join(needs_beta)} draws β, but scheme "
                         f"{args.scheme!r} has none; schemes with β: {', '.join(with_beta)}")
        custom["scheme"] = args.scheme
    if custom and args.out == str(DEFAULT_OUT):
        parser.error("--cage/--scheme runs are not the paper's set-up: pass --out DIR so that the "
                     "committed results in paper_figs/ are not overwritten")
    for name in names:
        accepted = inspect.signature(load(name).run).parameters
        refused = [f"--{key}" for key in custom if key not in accepted]
        if refused:
            supported = [n for n in EXPERIMENTS if all(k in inspect.signature(load(n).run).parameters for k in custom)]
            parser.error(f"experiment {name} uses the paper's fixed set-up and does not take "
                         f"{', '.join(refused)}; experiments that do: {', '.join(supported) or 'none'}")
    failed = []
    for i, name in enumerate(names, 1):
        start = time.perf_counter()
        print(f"[{i}/{len(names)}] {name} ...", flush=True)
        result = load(name).run(args.out, quick=args.quick, **custom)
        claims = result.get("claims", [])
        held = sum(c["holds"] for c in claims)
        print(f"[{i}/{len(names)}] {name}: {held}/{len(claims)} claims hold, "
              f"{time.perf_counter() - start:.1f} s -> {args.out}", flush=True)
        failed += [f"{name}: {c['claim']}" for c in claims if not c["holds"]]
    if failed:
        print("claims that do not hold (reported, not an error):")
        for line in failed:
            print("  -", line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
