#!/usr/bin/env python3
"""Compare the outputs of two phrod binaries, byte for byte, on every example scenario.

    scripts/compare_outputs.py OLD_BINARY NEW_BINARY [--reproduce] [--work DIR]

Each example under examples/ that `phrod run` takes (a scenario, not a sweep or an
identification config) is run by both binaries with --no-plots; trajectory.csv and shapes.csv
must be equal byte for byte, and summary.json equal once its timing keys (wall time and what
is derived from it) are removed. With --reproduce, `phrod reproduce` is run by both and
report.json compared the same way. Exits 1 on the first difference it reports, 0 when all
agree. A refactoring that claims "no change of behaviour or numbers" is checked with it
against the commit before.
"""

import argparse
import json
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
TIMING = ("wall_seconds", "preload_wall_seconds", "microseconds_per_step", "real_time_factor",
          "wall_s", "seconds", "elapsed_s")

WALL_IN_TEXT = re.compile(r"in \d+(\.\d+)? s")


def strip_timing(value):
    """The JSON value without its timing keys (at any depth)."""
    if isinstance(value, dict):
        return {k: strip_timing(v) for k, v in value.items()
                if k not in TIMING and "wall" not in k}
    if isinstance(value, list):
        return [strip_timing(v) for v in value]
    if isinstance(value, str):
        # wall times written into the report's sentences ("54 simulations in 1.8 s")
        return WALL_IN_TEXT.sub("in <wall> s", value)
    return value


def scenarios():
    """Example files `phrod run` takes: TOML scenarios with a [rod] table."""
    for path in sorted((ROOT / "examples").rglob("*.toml")):
        text = path.read_text()
        if "[rod]" in text and "[sweep]" not in text and "[[parameter]]" not in text:
            yield path


def run(binary, args, cwd):
    return subprocess.run([binary, *args], cwd=cwd, capture_output=True, text=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--reproduce", action="store_true")
    parser.add_argument("--work", default=None)
    args = parser.parse_args()
    work = pathlib.Path(args.work or tempfile.mkdtemp(prefix="phrod-compare-"))
    failures = 0
    compared = 0
    for path in scenarios():
        rel = path.relative_to(ROOT)
        outs = {}
        for tag, binary in (("old", args.old), ("new", args.new)):
            out = work / tag / rel.with_suffix("")
            r = run(binary, ["run", str(path), "--out", str(out), "--no-plots"], ROOT)
            outs[tag] = (out, r.returncode)
        (old, rc_old), (new, rc_new) = outs["old"], outs["new"]
        if rc_old != rc_new:
            print(f"DIFFER {rel}: exit {rc_old} against {rc_new}")
            failures += 1
            continue
        if not (old / "summary.json").is_file():
            print(f"skip   {rel}: no summary (exit {rc_old})")
            continue
        same = True
        for name in ("trajectory.csv", "shapes.csv"):
            a, b = old / name, new / name
            if a.is_file() != b.is_file() or (a.is_file() and a.read_bytes() != b.read_bytes()):
                print(f"DIFFER {rel}: {name}")
                same = False
        sa = strip_timing(json.loads((old / "summary.json").read_text()))
        sb = strip_timing(json.loads((new / "summary.json").read_text()))
        if sa != sb:
            keys = [k for k in set(sa) | set(sb) if sa.get(k) != sb.get(k)]
            print(f"DIFFER {rel}: summary.json keys {sorted(keys)}")
            same = False
        compared += 1
        failures += not same
        if same:
            print(f"same   {rel}")
    if args.reproduce:
        reports = {}
        for tag, binary in (("old", args.old), ("new", args.new)):
            out = work / tag / "reproduce"
            r = run(binary, ["reproduce", "--out", str(out)], ROOT)
            reports[tag] = (out / "report.json", r.returncode)
        (a, ra), (b, rb) = reports["old"], reports["new"]
        if ra != rb or not a.is_file() or strip_timing(json.loads(a.read_text())) != strip_timing(
                json.loads(b.read_text())):
            print("DIFFER reproduce: report.json")
            failures += 1
        else:
            print("same   reproduce: report.json")
    print(f"{compared} scenarios compared, {failures} differ (outputs in {work})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
