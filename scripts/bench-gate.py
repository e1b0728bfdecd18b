#!/usr/bin/env python3
"""The benchmark gate (issue 39): runs the speed benchmarks that matter, each with the calibration benchmark
of its own binary (tests/bench/calibration.hpp) in the same process, and compares each benchmark's time as a
multiple of the calibration's with the committed baseline of this CPU kind (tests/bench/baseline.json).
One line per benchmark that slipped by more than the margin; exit 1 if any did.

  python3 scripts/bench-gate.py [--build build/release] [--margin 1.40] [--record] [--force | --skip-busy]

--record writes this CPU kind's baseline (after a change that is meant to move a benchmark, say so in the
commit). The machine must be idle: a training sweep beside it slows the two-thread benchmarks by far more
than the calibration (OpenMP workers wait for a core; docs/reference.md, "Speed"), so a busy machine is
refused unless --force (--skip-busy: said and passed). A CPU kind without a baseline is said and passed.
Not in the test command: back-to-back runs on an idle machine spread by up to 1.4x on the training steps
(docs/reference.md, "Speed"), too much for a gate that must never fail by chance. It takes about 75 s on 2 cores (AMD EPYC Zen 5: three repetitions of each, the fastest compared).
"""
import argparse
import json
import os
import subprocess
import sys

# (binary, benchmark name as Google Benchmark reports it). bf16 rows only where the CPU has bf16 natively.
BENCHMARKS = [
    ("bench_loss", "BM_RCCDSmooth/12000/real_time"),
    ("bench_loss", "BM_NearestKdTree/12000/real_time"),
    ("bench_model", "BM_Inference/cpu/iterations:6"),
    ("bench_model", "BM_Inference/cpu_bf16/iterations:6"),
    ("bench_model", "BM_Inference/paper/iterations:6"),
    ("bench_model", "BM_Inference/paper_bf16/iterations:6"),
    ("bench_model", "BM_TrainStep/cpu/iterations:6"),
    ("bench_model", "BM_TrainStep/cpu_bf16/iterations:6"),
    ("bench_model", "BM_TrainStep/paper/iterations:4"),
    ("bench_model", "BM_TrainStep/paper_bf16/iterations:4"),
    ("bench_data", "BM_Voxelize"),
    ("bench_data", "BM_RansacGround/1/real_time"),  # one keyframe's ground, as data prepare runs it (1 thread)
]
CALIBRATION = "BM_Calibration/iterations:5"


def busy_cores(seconds=1.0):
    """Cores' worth of CPU that other processes used over the last `seconds` (from /proc/stat)."""
    import time

    def sample():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]  # total, idle + iowait

    t0, i0 = sample()
    time.sleep(seconds)
    t1, i1 = sample()
    return (os.cpu_count() or 1) * (1.0 - (i1 - i0) / max(1, t1 - t0))


def cpu_kind(build):
    out = subprocess.run([os.path.join(build, "motionlab"), "--version"], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith("cpu: "):
            return line[5:].strip()
    sys.exit("bench-gate: `motionlab --version` names no CPU")


def run(build, binary, names):
    stems = [n.split("/iterations")[0].split("/real_time")[0] for n in names + [CALIBRATION]]
    pattern = "^(" + "|".join(stems) + ")(/|$)"
    cmd = [os.path.join(build, "tests", binary), "--benchmark_filter=" + pattern, "--benchmark_format=json",
           "--benchmark_repetitions=3"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"bench-gate: {binary} failed ({res.returncode}): {res.stderr.strip().splitlines()[-1:]}")
    times = {}
    for b in json.loads(res.stdout)["benchmarks"]:  # the fastest of 3 repetitions of each: noise only adds
        if b.get("run_type") != "iteration" or b.get("error_occurred"):
            continue
        ms = b["real_time"] / {"ns": 1e6, "us": 1e3, "ms": 1.0, "s": 1e-3}[b["time_unit"]]
        times[b["run_name"]] = min(ms, times.get(b["run_name"], float("inf")))
    if CALIBRATION not in times:
        sys.exit(f"bench-gate: {binary} reported no {CALIBRATION}")
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/release")
    ap.add_argument("--baseline", default=os.path.join(os.path.dirname(__file__), "..", "tests", "bench", "baseline.json"))
    ap.add_argument("--margin", type=float, default=1.40, help="fail when a ratio grows by more than this factor")
    ap.add_argument("--record", action="store_true", help="write this CPU kind's baseline")
    ap.add_argument("--force", action="store_true", help="run on a busy machine")
    ap.add_argument("--skip-busy", action="store_true", help="on a busy machine, say so and pass (the test command)")
    a = ap.parse_args()
    busy = busy_cores()
    if busy > 0.3 and a.skip_busy and not a.force:
        print(f"bench-gate: skipped: the machine is busy ({busy:.1f} cores in use by other processes)")
        return 0
    if busy > 0.3 and not a.force:
        sys.exit(f"bench-gate: the machine is busy ({busy:.1f} cores in use by other processes): stop what runs beside it, or --force")
    kind = cpu_kind(a.build)
    native_bf16 = "bf16 native" in kind
    chosen = [(b, n) for b, n in BENCHMARKS if native_bf16 or "bf16" not in n]
    ratios, times = {}, {}
    for binary in sorted({b for b, _ in chosen}):
        names = [n for b, n in chosen if b == binary]
        t = run(a.build, binary, names)
        for n in names:
            if n not in t:
                sys.exit(f"bench-gate: {binary} reported no {n}")
            ratios[f"{binary}/{n}"] = t[n] / t[CALIBRATION]
            times[f"{binary}/{n}"] = t[n]
        times[f"{binary}/{CALIBRATION}"] = t[CALIBRATION]
    base = json.load(open(a.baseline)) if os.path.exists(a.baseline) else {}
    if a.record:
        base[kind] = {"ratios": {k: round(v, 4) for k, v in sorted(ratios.items())},
                      "ms": {k: round(v, 2) for k, v in sorted(times.items())}}
        with open(a.baseline, "w") as f:
            json.dump(base, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"bench-gate: recorded {len(ratios)} benchmarks for '{kind}' in {a.baseline}")
        return 0
    if kind not in base:
        print(f"bench-gate: no baseline for this CPU kind ('{kind}'): nothing compared; record one with --record")
        return 0
    slipped = 0
    for k, r in sorted(ratios.items()):
        b = base[kind]["ratios"].get(k)
        if b is None:
            print(f"bench-gate: {k}: not in the baseline (record it)")
            continue
        if r > b * a.margin:
            slipped += 1
            print(f"bench-gate: {k} slipped: {r / b:.2f}x its baseline ({times[k]:.1f} ms, {r:.3f} calibrations against {b:.3f}; margin {a.margin:.2f}x)")
    print(f"bench-gate: {len(ratios) - slipped} of {len(ratios)} benchmarks within {a.margin:.2f}x of the baseline of '{kind}'")
    return 1 if slipped else 0


if __name__ == "__main__":
    sys.exit(main())
