"""Benchmark of a study (exudyn_twt.studies.study): the four track models serially and in parallel.

The paper's four track models (adaptive, band, fixed, stiff) as a :class:`~exudyn_twt.studies.study.Study`
of coupled full-vehicle runs (``--duration`` s of the Profile-4-like course after the
2.5 s settling) and of one-way runs (the adaptive run's recorded wheel motion over the
same time fed to each model's segment), each run with 1 process and with ``--processes``
processes (``exudyn.processing.ParameterVariation`` with multiprocessing), ``--repeats``
times. Prints the best (smallest) wall time of each, the speed-up, and what one variant
costs (its wall time inside the worker, best of the repeats, per simulated second).

The study's wall time (``time.perf_counter``) is what running in parallel is for; it
depends on what else runs on the machine (the load average before and after each
measurement is printed with it). The cost of one variant is also given as the CPU time of
its worker process (``time.process_time`` inside the worker), less sensitive to that.

    python benchmarks/bench_study.py                           # 10 s, 2 repeats, 2 processes
    python benchmarks/bench_study.py --duration 30 --repeats 1
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from exudyn_twt.studies.study import Study, Variant  # noqa: E402
from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS  # noqa: E402


def _measure(study: Study, processes: int, tmp: Path, label: str) -> dict:
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    res = study.run(tmp / f"{label}_{processes}p_{time.monotonic_ns()}", processes=processes)
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    bad = [r.name for r in res if not r.ok]
    return {"wall": wall, "load": (load0, load1), "variants": {r.name: r.wall_time for r in res},
            "cpu": {r.name: r.cpu_time for r in res},
            "failed": bad, "folder": str(res.out)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time after settling [s] (default 10)")
    ap.add_argument("--repeats", type=int, default=2, help="repeats of each measurement (best is reported)")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    coupled = Study([Variant(f"coupled_{tr}", track=tr) for tr in TRACK_VARIANTS], duration=args.duration)
    report: dict = {"duration": args.duration, "repeats": args.repeats, "processes": args.processes,
                    "cores": os.cpu_count(), "coupled": {}, "one_way": {}}
    # the recorded wheel motion for the one-way study: one adaptive run first
    ref = Study([Variant("ref")], duration=args.duration).run(tmp / "ref")
    if not ref["ref"].ok:
        print(f"the reference run failed: {ref['ref'].error}")
        return 1
    one_way = Study([Variant(f"oneway_{tr}", track=tr, mode="one-way", wheel_motion=str(tmp / "ref" / "ref"))
                     for tr in TRACK_VARIANTS])
    for label, study in (("coupled", coupled), ("one_way", one_way)):
        for procs in (1, args.processes):
            runs = [_measure(study, procs, tmp, label) for _ in range(args.repeats)]
            report[label][procs] = runs
            best = min(r["wall"] for r in runs)
            loads = ", ".join(f"{a:.1f}->{b:.1f}" for r in runs for a, b in [r["load"]])
            failed = sorted({n for r in runs for n in r["failed"]})
            walls = ", ".join(f"{r['wall']:.1f}" for r in runs)
            print(f"{label:8s} 4 variants on {procs} process(es): best wall {best:6.1f} s of {args.repeats} "
                  f"(all: {walls} s; load average {loads})"
                  + (f"; FAILED: {', '.join(failed)}" if failed else ""))
        serial = min(r["wall"] for r in report[label][1])
        par = min(r["wall"] for r in report[label][args.processes])
        print(f"{label:8s} speed-up {serial / par:.2f} on {args.processes} processes")
        per, cpu = {}, {}
        for name in report[label][1][0]["variants"]:
            per[name] = min(r["variants"][name] for procs in (1, args.processes) for r in report[label][procs])
            cpu[name] = min(r["cpu"][name] for procs in (1, args.processes) for r in report[label][procs])
        sim = args.duration + (coupled.settle_time if label == "coupled" else 0.0)
        for name, w in per.items():
            print(f"{'':8s} one variant {name:18s} best wall {w:6.1f} s, best CPU {cpu[name]:6.1f} s "
                  f"({cpu[name] / sim:.2f} CPU s per simulated s{' incl. settling' if label == 'coupled' else ''})")
        report[label]["per_variant_cpu"] = cpu
        report[label]["best_serial"], report[label]["best_parallel"], report[label]["per_variant"] = serial, par, per
    print(f"machine: {os.cpu_count()} cores, shared with other jobs (see the load averages); files in {tmp}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
