#!/usr/bin/env python3
"""Old against new, side by side: the benchmarks of two commits in alternating rounds.

Issue #20's rule ("no slower than before on any other benchmark, side by side with a build
of the commit before"), done the way BENCHMARKS.md's "Before and after the restructure"
did it by hand: a `git worktree` per commit, every bench binary built once per tree
(`cargo bench -p PKG --no-run --offline --message-format=json`, each tree with its own
target dir), then the binaries run directly in rounds, old and new back to back for each
bench, which tree goes first alternating by round, `uptime`'s load noted before each run.
Criterion benches get `--warm-up-time 1 --measurement-time 3`.

Figures are read from what each bench prints: criterion's `time: [low mid high]` (the mid,
per benchmark id); markdown table rows (a figure per time cell: the row's label and number
keys, then the column's header); and prose lines like `sparse RK4 step: 28.0 µs` (the text
before each time). Labels of constants that are not timings (step sizes, t_end, the
thesis's MATLAB time) are left out, see NOT_TIMINGS.

Prints a markdown table per bench (ratio new/old per round, best old, best new, best new /
best old; rows where new is slower by more than 5 % in every round are flagged), and writes
figures.jsonl (every raw figure), runs.jsonl (every run: load, wall time, exit code),
report.md and the benches' own output (logs/) into the results dir.

Only benches and figures present in both trees are compared; the rest are listed.

    python3 runtime/benches/side_by_side.py OLD [NEW] [--rounds 3] [--bench NAME ...]

NEW is a commit (default HEAD) or `.` for the working tree as it is. See --help.
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

# The manifests whose [[bench]]s are compared, relative to a tree's root.
MANIFESTS = ["runtime/Cargo.toml", "compiler/Cargo.toml"]
# Not run unless named with --bench: what they need is not part of a tree's build.
DEFAULT_SKIP = {
    "python_overhead": "needs the Python package built into a venv per tree (CELLARRAY_PYTHON)"
}
# Unset for every run: the SciPy (rk4_step) and OpenSim (arm26) baselines are not cellarray.
UNSET_ENV = ["CELLARRAY_PYTHON", "CELLARRAY_OPENSIM_ARM26"]
CRITERION_ARGS = "--warm-up-time 1 --measurement-time 3"
# Labels of printed values with a time unit that are not timings.
NOT_TIMINGS = re.compile(r"\bdt\b|\bt_end\b|MATLAB|^Arm26|real-time factor")
# flagged: the ratio new / old, rounded to 2 digits as shown, above this in every round
SLOWER = 1.05

UNITS = {"ns": 1e-9, "µs": 1e-6, "μs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
TIME = re.compile(
    r"(?<![\w.])(\d+(?:\.\d+)?(?:[eE][-+]?\d+)?) ?(ns|µs|μs|us|ms|s)(?:/\w+)?(?![\w²])"
)
CRITERION_TIME = re.compile(r"^(\S.*?)?\s*time:\s+\[(\S+ \S+) (\S+ \S+) (\S+ \S+)\]")
# criterion's progress and analysis lines (on stdout when it is not a terminal)
CRITERION_NOISE = re.compile(
    r"^(Benchmarking |Warning: |Found \d+ outliers|Gnuplot|Performance has|No change|Change within"
    r"|\s+(change|thrpt):|\s+\d+ \((\d|\.)+%\) (low|high) (mild|severe))"
)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def git(repo, *args):
    return subprocess.run(
        ["git", "-C", str(repo), *args], check=True, capture_output=True, text=True
    ).stdout.strip()


# ---------------------------------------------------------------- trees and builds


class Tree:
    """One side: a checkout (a git worktree at a commit, or the working tree), its target
    dir, and its bench binaries once built."""

    def __init__(self, side, rev, root, target):
        self.side, self.rev, self.root, self.target = side, rev, Path(root), Path(target)
        self.benches = {}  # name -> {"package", "dir", "source", "criterion", "exe"}

    def read_benches(self):
        for manifest in MANIFESTS:
            path = self.root / manifest
            if not path.exists():
                continue
            toml = tomllib.loads(path.read_text())
            pkg_dir = path.parent
            for b in toml.get("bench", []):
                source = pkg_dir / b.get("path", f"benches/{b['name']}.rs")
                text = source.read_text() if source.exists() else ""
                self.benches[b["name"]] = {
                    "package": toml["package"]["name"],
                    "dir": pkg_dir,
                    "source": source,
                    "criterion": "criterion::" in text or "use criterion" in text,
                    "tools": sorted(set(re.findall(r'Command::new\("([^"]+)"\)', text))),
                }

    def build(self, names):
        """cargo bench --no-run for each package of `names`; records each binary's path."""
        env = dict(os.environ, CARGO_TARGET_DIR=str(self.target))
        for pkg in sorted({self.benches[n]["package"] for n in names}):
            log(f"== build {self.side} ({self.rev}): cargo bench -p {pkg} --no-run in {self.root}")
            out = subprocess.run(
                ["cargo", "bench", "-p", pkg, "--no-run", "--offline", "--message-format=json"],
                cwd=self.root,
                env=env,
                stdout=subprocess.PIPE,
                text=True,
            )
            if out.returncode != 0:
                sys.exit(f"build failed in {self.root} (cargo bench -p {pkg} --no-run)")
            for line in out.stdout.splitlines():
                msg = json.loads(line) if line.startswith("{") else {}
                if msg.get("reason") == "compiler-artifact" and "bench" in msg["target"]["kind"]:
                    name = msg["target"]["name"]
                    if name in self.benches and msg.get("executable"):
                        self.benches[name]["exe"] = msg["executable"]


def checkout(repo, rev, trees_dir, side):
    """The tree for `rev`: `.` is the working tree itself, else a worktree at the commit
    under trees_dir (made once, reused)."""
    if rev == ".":
        return Tree(
            side, "the working tree", repo, os.environ.get("CARGO_TARGET_DIR", repo / "target")
        )
    sha = git(repo, "rev-parse", "--verify", f"{rev}^{{commit}}")
    path = trees_dir / sha[:10]
    if path.exists():
        have = git(path, "rev-parse", "HEAD")
        if have != sha:
            sys.exit(f"{path} is at {have[:10]}, not {sha[:10]}: remove it (git worktree remove)")
    else:
        trees_dir.mkdir(parents=True, exist_ok=True)
        log(f"== git worktree add {path} {sha[:10]}")
        git(repo, "worktree", "add", "--detach", str(path), sha)
    return Tree(
        side, sha[:10] if sha.startswith(rev) else f"{rev} ({sha[:10]})", path, path / "target"
    )


def select(old, new, wanted):
    """The benches to run (in both trees), and (name, why) for those left out."""
    names = wanted or list(new.benches) + [n for n in old.benches if n not in new.benches]
    run, skipped = [], []
    for n in names:
        missing = [t.side for t in (old, new) if n not in t.benches]
        if missing:
            skipped.append((n, f"not a bench in {' and '.join(missing)}"))
        elif not wanted and n in DEFAULT_SKIP:
            skipped.append((n, DEFAULT_SKIP[n]))
        elif absent := [x for x in new.benches[n]["tools"] if shutil.which(x) is None]:
            skipped.append((n, f"needs {', '.join(absent)}"))
        else:
            run.append(n)
    return run, skipped


# ---------------------------------------------------------------- parsing


def seconds(value, unit):
    return float(f"{float(value) * UNITS[unit]:.6g}")


def clean(label):
    label = label.replace("**", "").strip()
    return label.strip(" (,:=;").strip()


def prose_figures(line):
    """`label: 1.2 ms; other label 3 ms` -> [(label, s), (label / other label, s)]."""
    found, first, prev_end = [], None, 0
    matches = list(TIME.finditer(line))
    for i, m in enumerate(matches):
        label = clean(line[prev_end : m.start()].split(";")[-1])
        if not label:  # `1.2 ms, 34 ns per item`: the text after the value names it
            after_end = matches[i + 1].start() if i + 1 < len(matches) else len(line)
            label = clean(re.split(r"[,;(]", line[m.end() : after_end])[0]) or f"#{i + 1}"
        if first is None:
            first = label
        elif label != first:
            label = f"{first} / {label}"
        found.append((label, seconds(m.group(1), m.group(2))))
        prev_end = m.end()
    return found


def table_figures(header, cells):
    """A markdown row: one figure per time value, named `row label | column`."""
    keys, found = [], []
    for j, cell in enumerate(cells):
        head = clean(header[j]) if j < len(header) else f"column {j + 1}"
        times = list(TIME.finditer(cell))
        if j == 0 and not re.fullmatch(r"[\d,]+", cell):
            keys.append(clean(cell))
        elif not times and re.fullmatch(r"[\d,]+", cell) and not found:
            keys.append(f"{head} = {cell}")
        elif times and j > 0:
            parts = [clean(p) for p in head.split(" / ")]  # `emit C / Rust`: emit C, emit Rust
            lead = parts[0].split()[:-1]
            parts = parts[:1] + [
                " ".join(lead + [p]) if len(p.split()) < len(parts[0].split()) else p
                for p in parts[1:]
            ]
            for k, m in enumerate(times):
                col = (
                    parts[k]
                    if len(parts) == len(times)
                    else (head if len(times) == 1 else f"{head} #{k + 1}")
                )
                found.append((col, seconds(m.group(1), m.group(2))))
    row = ", ".join(k for k in keys if k)
    return [(f"{row} | {col}", s) for col, s in found]


def parse(text):
    """Every figure a bench printed: [(name, seconds)], names made unique in order."""
    figures, header, last_id = [], None, None
    for line in text.splitlines():
        stripped = line.strip()
        crit = CRITERION_TIME.match(line)
        if crit:
            name = (crit.group(1) or "").strip() or last_id or "?"
            figures.append((name, seconds(*crit.group(3).split())))
            continue
        if not stripped or CRITERION_NOISE.match(line):
            continue
        if stripped.startswith("|") and stripped.endswith("|"):
            cells = [c.strip() for c in stripped[1:-1].split("|")]
            if header is None:
                header = cells
            elif not all(re.fullmatch(r":?-+:?", c) for c in cells):
                figures += table_figures(header, cells)
            continue
        header = None
        if not line[0].isspace():
            last_id = stripped  # a long criterion id is printed on a line of its own
        figures += prose_figures(line)
    seen, unique = {}, []
    for name, s in figures:
        if NOT_TIMINGS.search(name):
            continue
        seen[name] = seen.get(name, 0) + 1
        unique.append((name if seen[name] == 1 else f"{name} #{seen[name]}", s))
    return unique


# ---------------------------------------------------------------- runs


def load():
    up = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    m = re.search(r"load averages?:\s*([\d.]+),?\s+([\d.]+),?\s+([\d.]+)", up)
    return up, [float(x) for x in m.groups()] if m else None


def run_bench(tree, name, round_no, args, out):
    b = tree.benches[name]
    cmd = [b["exe"], "--bench"] + (args.criterion_args.split() if b["criterion"] else [])
    env = dict(os.environ, CARGO_TARGET_DIR=str(tree.target), CARGO_NET_OFFLINE="true")
    for k in UNSET_ENV:
        env.pop(k, None)
    up, avg = load()
    started = datetime.datetime.now(datetime.timezone.utc)
    log(f"-- round {round_no} {tree.side:3} {name:12} load {avg and avg[0]}  {' '.join(cmd[1:])}")
    t = time.monotonic()
    p = subprocess.run(cmd, cwd=b["dir"], env=env, capture_output=True, text=True)
    wall = time.monotonic() - t
    stem = out / "logs" / f"r{round_no}-{tree.side}-{name}"
    stem.with_suffix(".out").write_text(p.stdout)
    stem.with_suffix(".err").write_text(p.stderr)
    figures = parse(p.stdout) if p.returncode == 0 else []
    log(f"   {wall:.1f} s, exit {p.returncode}, {len(figures)} figures")
    run = {
        "round": round_no,
        "side": tree.side,
        "rev": tree.rev,
        "bench": name,
        "started": started.isoformat(timespec="seconds"),
        "uptime": up,
        "load": avg,
        "wall_s": round(wall, 3),
        "exit": p.returncode,
        "cmd": cmd,
        "cwd": str(b["dir"]),
    }
    with open(out / "runs.jsonl", "a") as f:
        f.write(json.dumps(run, ensure_ascii=False) + "\n")
    with open(out / "figures.jsonl", "a") as f:
        for fig, s in figures:
            keep = {k: run[k] for k in ("round", "side", "rev", "bench", "started", "load")}
            f.write(json.dumps(dict(keep, figure=fig, seconds=s), ensure_ascii=False) + "\n")
    return run, dict(figures)


# ---------------------------------------------------------------- report


def fmt(s):
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if s >= scale or unit == "ns":
            v = s / scale
            return f"{v:.3g} {unit}" if v < 1000 else f"{v:.0f} {unit}"


def plural(n, word):
    return f"{n} {word}{'s' * (n != 1)}"


def report(name, rounds, results, runs):
    """The markdown table of one bench: results[(round, side)] = {figure: seconds}."""
    old_names = [f for r in rounds for f in results.get((r, "old"), {})]
    new_names = [f for r in rounds for f in results.get((r, "new"), {})]
    both = [f for f in dict.fromkeys(new_names) if f in set(old_names)]
    loads = ", ".join(
        "/".join(
            f"{runs[(r, s)]['load'][0]:.2f}" if runs.get((r, s), {}).get("load") else "?"
            for s in ("old", "new")
        )
        for r in rounds
    )
    lines = [
        f"#### `{name}` ({plural(len(rounds), 'round')}; load old/new before each run: {loads})",
        "",
    ]
    failed = [f"round {r} {s}" for (r, s), run in sorted(runs.items()) if run["exit"] != 0]
    if failed:
        lines += [f"Failed (exit code not 0, see logs/): {', '.join(failed)}", ""]
    if not both:
        return lines + ["No figure found in both trees.", ""]
    cols = [f"round {r}" for r in rounds] + [
        "best old",
        "best new",
        "best new / old",
        f"> {SLOWER - 1:.0%} slower",
    ]
    lines += ["| figure | " + " | ".join(cols) + " |", "|---|" + "---:|" * (len(cols) - 1) + "---|"]
    flagged = 0
    for fig in both:
        ratios, olds, news = [], [], []
        for r in rounds:
            o, n = results.get((r, "old"), {}).get(fig), results.get((r, "new"), {}).get(fig)
            olds += [o] if o is not None else []
            news += [n] if n is not None else []
            ratios.append(round(n / o, 2) if o and n is not None else None)
        have = [x for x in ratios if x is not None]
        slower = bool(have) and all(x > SLOWER for x in have)
        flagged += slower
        best = f"**{min(news) / min(olds):.2f}**" if olds and news and min(olds) > 0 else "–"
        cells = [f"{x:.2f}" if x is not None else "–" for x in ratios]
        cells += [fmt(min(olds)) if olds else "–", fmt(min(news)) if news else "–", best]
        cells.append(f"**in {plural(len(have), 'round')}**" if slower else "")
        lines.append(f"| {fig} | " + " | ".join(cells) + " |")
    lines.append("")
    only_old = [f for f in dict.fromkeys(old_names) if f not in set(new_names)]
    only_new = [f for f in dict.fromkeys(new_names) if f not in set(old_names)]
    if only_old:
        lines += [f"Only in old, not compared: {'; '.join(only_old)}", ""]
    if only_new:
        lines += [f"Only in new, not compared: {'; '.join(only_new)}", ""]
    if flagged:
        lines += [
            f"{plural(flagged, 'figure')} slower by more than {SLOWER - 1:.0%} in every round.",
            "",
        ]
    return lines


# ---------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("old", help="the commit before (e.g. b348fbf)")
    ap.add_argument(
        "new",
        nargs="?",
        default="HEAD",
        help="the commit after (default HEAD), or . for the working tree",
    )
    ap.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    ap.add_argument(
        "--bench",
        nargs="+",
        default=[],
        metavar="NAME",
        help="benches to run (default: every [[bench]] of runtime/ and compiler/, but "
        + ", ".join(DEFAULT_SKIP)
        + " and those needing tools that are absent)",
    )
    ap.add_argument(
        "--trees",
        type=Path,
        help="where the worktrees are made or found (default REPO/target/side-by-side)",
    )
    ap.add_argument("--out", type=Path, help="results dir (default TREES/results-DATE-TIME)")
    ap.add_argument(
        "--criterion-args",
        default=os.environ.get("SIDE_BY_SIDE_CRITERION_ARGS", CRITERION_ARGS),
        help=f"passed to criterion benches, written --criterion-args='...' "
        f"(default {CRITERION_ARGS!r}, or $SIDE_BY_SIDE_CRITERION_ARGS)",
    )
    ap.add_argument(
        "--build-only",
        action="store_true",
        help="make and build the trees, list the binaries, stop",
    )
    ap.add_argument(
        "--parse",
        type=Path,
        metavar="LOG",
        help="print the figures read from a bench's saved stdout, stop",
    )
    args = ap.parse_args()

    if args.parse:
        for name, s in parse(args.parse.read_text()):
            print(f"{fmt(s):>10}  {name}")
        return

    repo = Path(git(Path.cwd(), "rev-parse", "--show-toplevel"))
    trees_dir = (args.trees or repo / "target/side-by-side").resolve()
    old = checkout(repo, args.old, trees_dir, "old")
    new = checkout(repo, args.new, trees_dir, "new")
    for t in (old, new):
        t.read_benches()
    names, skipped = select(old, new, args.bench)
    for t in (old, new):
        t.build(names)
        for n in names:
            if "exe" not in t.benches[n]:
                sys.exit(f"no binary for bench {n} in {t.root}")
    for n in names:
        log(f"   {n}: old {old.benches[n]['exe']}\n   {' ' * len(n)}  new {new.benches[n]['exe']}")
    for n, why in skipped:
        log(f"   skipped {n}: {why}")
    if args.build_only:
        return

    out = (
        args.out or trees_dir / datetime.datetime.now().strftime("results-%Y%m%d-%H%M%S")
    ).resolve()
    (out / "logs").mkdir(parents=True, exist_ok=True)
    rounds = list(range(1, args.rounds + 1))
    results, runs = {}, {}  # [bench][(round, side)]
    t0 = time.monotonic()
    try:
        for r in rounds:
            order = (old, new) if r % 2 == 1 else (new, old)
            for n in names:
                for tree in order:
                    run, figs = run_bench(tree, n, r, args, out)
                    runs.setdefault(n, {})[(r, tree.side)] = run
                    results.setdefault(n, {})[(r, tree.side)] = figs
            log(f"== round {r} of {len(rounds)} done, {(time.monotonic() - t0) / 60:.1f} min")
    except KeyboardInterrupt:  # report what has run
        log("== interrupted")
        rounds = sorted({r for n in runs for (r, _) in runs[n]})

    now = datetime.datetime.now(datetime.timezone.utc)
    text = [
        f"## Side by side: old {old.rev} against new {new.rev}",
        "",
        f"By runtime/benches/side_by_side.py, finished {now:%Y-%m-%d %H:%M} UTC: "
        f"{plural(len(rounds), 'round')} in {(time.monotonic() - t0) / 60:.1f} min, "
        "odd rounds old first, even rounds new first; "
        f"criterion args `{args.criterion_args}`; {', '.join(UNSET_ENV)} unset. "
        f"Machine: nproc = {os.cpu_count()}. Ratios are new / old: below 1, new is faster. "
        f"Raw figures: {out / 'figures.jsonl'}.",
        "",
    ]
    if skipped:
        text += [
            "Benches not compared: " + "; ".join(f"`{n}` ({why})" for n, why in skipped) + ".",
            "",
        ]
    for n in names:
        text += report(n, rounds, results.get(n, {}), runs.get(n, {}))
    (out / "report.md").write_text("\n".join(text))
    print("\n".join(text))
    log(f"== results in {out}")


if __name__ == "__main__":
    main()
