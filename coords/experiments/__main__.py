"""python -m experiments [NAME ...] [--quick] [--out DIR] [--list] [--table] [--whys] [--explain] [options]

Without ``--out`` a full run writes into ``paper_figs/`` (the committed results) and a reduced
run (``--quick``, or an experiment's own option away from its committed value: the module's
``SETUP_OPTIONS``) into ``paper_figs/quick/``, which git ignores; run from an installed wheel
(``coords-experiments``), those are folders of the current directory (:data:`DEFAULT_OUT`).
While an experiment runs, a progress line follows at least every 30 s.

``--table`` prints the claims of the results and how many failing claims fall in each category
(``_common.CATEGORIES``), ``--whys`` every failing claim with its category and why; ``--explain`` attaches an experiment module's ``WHY`` (category and why
of its failing claims) to its results without running it again.

An experiment module may define ``add_arguments(parser)``: the options it adds (with
``parser.add_argument``) are listed by ``--help`` under the experiment's name, and the ones given
are passed to its ``run`` as keyword arguments (their ``dest``).  ``run`` reports a bad value of
such an option as ``ValueError("DEST: ...")``, printed as the error line ``--DEST: ...``.
"""

from __future__ import annotations

import argparse
import inspect
import os
import sys
import time
from pathlib import Path

from coords._progress import heartbeat

from . import EXPERIMENTS, STUDIES, load


def checkout_root() -> Path | None:
    """The checkout this package runs from (the folder with ``pyproject.toml`` and
    ``paper_figs/`` above ``coords/``), or None when it is installed (a wheel in site-packages),
    where writing next to the package would be wrong."""
    root = Path(__file__).resolve().parents[2]
    return root if (root / "pyproject.toml").is_file() and (root / "paper_figs").is_dir() else None


#: where a full run writes without ``--out``: the checkout's committed ``paper_figs/``; when
#: installed, ``paper_figs/`` in the current folder
DEFAULT_OUT = (checkout_root() or Path()) / "paper_figs"
#: where ``--quick`` writes without ``--out`` (git-ignored: reduced results must not replace the
#: committed ones)
QUICK_OUT = DEFAULT_OUT / "quick"


def output_folder(out, quick: bool) -> Path:
    """``out`` if given, else :data:`QUICK_OUT` for a reduced run and :data:`DEFAULT_OUT` for a full one."""
    if out is not None:
        return Path(out)
    return QUICK_OUT if quick else DEFAULT_OUT


def unwritable_reason(out: Path) -> str | None:
    """Why results cannot be written into folder ``out`` (created if missing), or None.

    ``out`` must be a writable folder, or not exist below a writable folder (every missing
    level is created).  Besides the permission bits, a file (or a folder, where ``out`` is
    missing) is created there and removed again: permissions do not stop root, a read-only or
    virtual file system (``/proc``) does.  Nothing is left behind.
    """
    import shutil
    import tempfile

    if out.exists():
        if not out.is_dir():
            return f"{out} exists and is not a folder"
        if not os.access(out, os.W_OK | os.X_OK):
            return f"folder {out} is not writable"
        try:
            with tempfile.TemporaryFile(dir=out):
                pass
        except OSError as exc:
            return f"folder {out} is not writable ({exc.strerror})"
        return None
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"cannot create folder {out}: {parent} is not a folder"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot create folder {out}: {parent} is not writable"
    try:
        shutil.rmtree(tempfile.mkdtemp(dir=parent))
    except OSError as exc:
        return f"cannot create folder {out}: {parent} is not writable ({exc.strerror})"
    return None


def claims_table(out: Path, names) -> str:
    """Markdown table of every claim in ``out/NAME.json``, then (after a blank line) a table of
    how many of the failing claims fall in each category (``_common.CATEGORIES``; a failing
    claim without one counts as ``unexplained``)."""
    from ._common import category_counts

    rows = ["| experiment | claim | metric | value | threshold | holds |", "|---|---|---|---|---|---|"]
    every = []
    for name, claims in committed_claims(out, names):
        every += claims
        for c in claims:
            # a pipe in a claim or metric (|e|, |α_j|) would split the cell
            text, metric = (c[key].replace("|", "\\|") for key in ("claim", "metric"))
            rows.append(f"| {name} | {text} | {metric} | {c['value']:.3g} | "
                        f"{c['threshold']:.3g} | {'yes' if c['holds'] else '**no**'} |")
    counts = category_counts(every)
    held = sum(c["holds"] for c in every)
    rows += ["", f"| why a claim fails ({len(every) - held} of {len(every)} fail) | claims |", "|---|---|"]
    rows += [f"| {category} | {count} |" for category, count in counts.items()]
    return "\n".join(rows)


def claims_whys(out: Path, names) -> str:
    """Markdown of every failing claim in ``out/NAME.json`` with its category and why, one
    section per experiment (for the docs' results page)."""
    lines = []
    for name, claims in committed_claims(out, names):
        failing = [c for c in claims if not c["holds"]]
        if not failing:
            continue
        lines += [f"### {name}", ""]
        for c in failing:
            lines.append(f"- **{c['claim']}** ({c.get('category') or 'unexplained'}): "
                         f"{c.get('why') or 'no explanation recorded'}")
        lines.append("")
    return "\n".join(lines).rstrip()


def explain_committed(out: Path, name: str) -> int:
    """Attach experiment ``name``'s ``WHY`` (its failing claims' category and why) to the
    results in ``out/NAME.json`` without running it again; returns how many claims it names.
    Only the ``category`` and ``why`` fields of the claims change."""
    import json

    from ._common import _jsonable, explain, module_whys

    path = out / f"{name}.json"
    result = json.loads(path.read_text())
    whys = module_whys(name)
    explain(result.get("claims", []), whys)
    path.write_text(json.dumps(_jsonable(result), indent=2) + "\n")
    return len(whys)


def results_read(parser, option: str, out: Path, named: list, every_one: bool = False):
    """The experiments whose ``out/NAME.json`` ``option`` reads: those ``named``, or all; and
    those of them without results.  A named one without results (with ``every_one``, any one)
    is refused with ``parser.error`` (one error line, exit 2)."""
    names = named or sorted(EXPERIMENTS)
    missing = [n for n in names if not (out / f"{n}.json").is_file()]
    if missing and (named or every_one):
        parser.error(f"{option}: no results of {', '.join(missing)} in {out} (no NAME.json)")
    return names, missing


def committed_claims(out: Path, names):
    """(name, claims) of every ``out/NAME.json`` among ``names`` that exists, in that order."""
    import json

    for name in names:
        path = out / f"{name}.json"
        if path.exists():
            yield name, json.loads(path.read_text()).get("claims", [])


PROG = "experiments"


class _Parser(argparse.ArgumentParser):
    """Every command-line mistake is one line ``experiments: error: ...`` and exit status 2."""

    def error(self, message):
        message = " ".join(str(message).split())
        self.exit(2, f"{PROG}: error: {message}\n")


class _Recorder:
    """What an experiment's ``add_arguments`` sees as its parser: an argument group of the
    command line that records the options added, all defaulting to "not given"."""

    def __init__(self, group):
        self.group, self.dests = group, []

    def add_argument(self, *args, **kwargs):
        kwargs["default"] = argparse.SUPPRESS  # absent unless given: run() keeps its own defaults
        action = self.group.add_argument(*args, **kwargs)
        self.dests.append(action.dest)
        return action


def experiment_options(parser) -> dict:
    """Add every experiment's own options (``add_arguments``) to ``parser``, one group per
    experiment; returns experiment name -> the ``dest`` of each of its options."""
    owned = {}
    for name in sorted(EXPERIMENTS):
        try:
            add = getattr(load(name), "add_arguments", None)
        except ImportError:  # reported when that experiment is asked for
            continue
        if add is not None:
            recorder = _Recorder(parser.add_argument_group(
                f"options of {name}", f"only with {name} among the experiments run"))
            add(recorder)
            owned[name] = recorder.dests
    return owned


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status.  Command-line mistakes (an unknown
    experiment, scheme or cage, a scheme without β where β is drawn, an output folder that
    cannot be written, ...) print one line ``experiments: error: ...`` on stderr and raise
    ``SystemExit(2)`` before any experiment runs."""
    parser = _Parser(prog="python -m experiments", description="Regenerate the figures.")
    parser.add_argument("names", nargs="*", help="experiments to run (default: all)")
    parser.add_argument("--quick", action="store_true",
                        help="reduced sizes, for tests; writes to paper_figs/quick/ (git-ignored) unless --out")
    parser.add_argument("--out", help="output folder (default: paper_figs/, or paper_figs/quick/ with --quick)")
    parser.add_argument("--cage", metavar="NAME_OR_FILE",
                        help="run on this cage instead of the paper's (built-in name or SVG/DXF/JSON/CSV "
                             "file; experiments with a fixed paper set-up refuse it); needs --out")
    parser.add_argument("--scheme", metavar="NAME",
                        help="run with this scheme only (where the experiment allows it); needs --out")
    parser.add_argument("--list", action="store_true", help="list experiments, studies and schemes, then exit")
    parser.add_argument("--table", action="store_true",
                        help="print the claims of the results in --out as a Markdown table, and how "
                             "many failing claims fall in each category, then exit")
    parser.add_argument("--whys", action="store_true",
                        help="print every failing claim of the results in --out with its category "
                             "and why (Markdown), then exit")
    parser.add_argument("--explain", action="store_true",
                        help="attach the experiments' explanations (WHY: category and why of their "
                             "failing claims) to their results in --out without running them, then exit")
    owned = experiment_options(parser)
    args = parser.parse_args(argv)
    out = output_folder(args.out, args.quick)
    unknown = [n for n in args.names if n not in EXPERIMENTS]
    if unknown:
        parser.error(f"unknown experiment(s) {', '.join(unknown)}; available: {', '.join(sorted(EXPERIMENTS))}")
    if args.table:
        if not out.is_dir():
            parser.error(f"--table: no results folder {out}")
        names, missing = results_read(parser, "--table", out, args.names)
        if len(missing) == len(names):
            parser.error(f"--table: no results in {out} (no NAME.json of any experiment)")
        print(claims_table(out, names))
        return 0
    if args.whys:
        names, _ = results_read(parser, "--whys", out, args.names)
        print(claims_whys(out, names))
        return 0
    if args.explain:
        names, _ = results_read(parser, "--explain", out, args.names, every_one=True)
        for name in names:
            try:
                count = explain_committed(out, name)
            except ValueError as exc:  # a WHY that names no claim of these results
                parser.error(f"--explain: {name}: {exc}")
            print(f"{name}: {count} claims explained in {out / (name + '.json')}")
        return 0
    if args.list:
        import coords

        print("experiments:", ", ".join(sorted(EXPERIMENTS)))
        print("studies:    ", ", ".join(sorted(STUDIES)), "(python -m experiments.NAME --help)")
        print("schemes:    ", ", ".join(coords.available()))
        return 0
    names = args.names or list(EXPERIMENTS)
    options = {name: {d: getattr(args, d) for d in dests if hasattr(args, d)} for name, dests in owned.items()}
    # an own option away from the committed run's value (SETUP_OPTIONS) makes this a reduced or
    # different run: like --quick, it must not replace the committed results
    off_setup = [f"--{d.replace('_', '-')} {value}" for name in names for d, value in options.get(name, {}).items()
                 if d in getattr(load(name), "SETUP_OPTIONS", {}) and value != load(name).SETUP_OPTIONS[d]]
    if off_setup and args.out is None:
        out = QUICK_OUT
    reason = unwritable_reason(out)
    if reason is not None:
        parser.error(f"--out: {reason}")
    for name, given in options.items():
        if given and name not in names:
            flags = ", ".join(f"--{d.replace('_', '-')}" for d in given)
            parser.error(f"{flags}: an option of experiment {name}, which is not among those run "
                         f"({', '.join(names)})")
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
    if custom and args.out is None:
        parser.error("--cage/--scheme runs are not the paper's set-up: pass --out DIR so that the "
                     "committed results in paper_figs/ are not overwritten")
    for name in names:
        accepted = inspect.signature(load(name).run).parameters
        refused = [f"--{key}" for key in custom if key not in accepted]
        if refused:
            supported = [n for n in EXPERIMENTS if all(k in inspect.signature(load(n).run).parameters for k in custom)]
            parser.error(f"experiment {name} uses the paper's fixed set-up and does not take "
                         f"{', '.join(refused)}; experiments that do: {', '.join(supported) or 'none'}")
    if args.quick and args.out is None:
        print(f"--quick without --out: writing to {out} (git-ignored), not to the committed {DEFAULT_OUT}",
              flush=True)
    elif off_setup and args.out is None:
        print(f"{', '.join(off_setup)} without --out: not the committed set-up, writing to {out} "
              f"(git-ignored), not to the committed {DEFAULT_OUT}", flush=True)
    failed = []
    for i, name in enumerate(names, 1):
        start = time.perf_counter()
        print(f"[{i}/{len(names)}] {name} ...", flush=True)
        own = options.get(name, {})
        try:
            with heartbeat(f"[{i}/{len(names)}] {name}", stream=sys.stdout):  # a line every 30 s
                result = load(name).run(out, quick=args.quick, **custom, **own)
        except ValueError as exc:
            if not any(str(exc).startswith(f"{dest}:") for dest in own):
                raise
            dest, rest = str(exc).split(":", 1)
            parser.error(f"--{dest.replace('_', '-')}:{rest}")
        claims = result.get("claims", [])
        held = sum(c["holds"] for c in claims)
        print(f"[{i}/{len(names)}] {name}: {held}/{len(claims)} claims hold, "
              f"{time.perf_counter() - start:.1f} s -> {out}", flush=True)
        failed += [f"{name}: {c['claim']}" for c in claims if not c["holds"]]
    if failed:
        print("claims that do not hold (reported, not an error):")
        for line in failed:
            print("  -", line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
