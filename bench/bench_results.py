#!/usr/bin/env python3
"""Raw-table and summary helper of bench/run_bench.sh (python3, stdlib only).

  bench_results.py add-lammps CSV --size S --rep R --nf NF --log LOG
  bench_results.py add-pfsph  CSV --size S --rep R --nf NF --run-json FILE --threads T
  bench_results.py fail       CSV --size S --rep R --nf NF --engine E --why TEXT
  bench_results.py summary    CSV [--large SIZE] [--lammps-only]

Rows of CSV (one per run): see COLUMNS. Particle-steps count fluid and wall
particles; per_core = particle_steps_per_s / (OpenMP threads or MPI ranks).
The summary takes medians over the rows with status "ok" (or "count-mismatch").
"""
import argparse
import csv
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_block  # noqa: E402

COLUMNS = ["time", "size", "engine", "rep", "status", "particles", "fluid", "wall",
           "steps", "seconds", "particle_steps_per_s", "workers", "per_core",
           "bytes_per_particle", "loadavg1", "detail"]


def append(path, row):
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            w.writeheader()
        full = {k: "" for k in COLUMNS}
        full.update({k: ("" if v is None else v) for k, v in row.items()})
        full["time"] = time.strftime("%Y-%m-%dT%H:%M:%S")
        full["loadavg1"] = "%.2f" % os.getloadavg()[0]
        w.writerow(full)


def base(a, engine):
    fluid, wall, total = lammps_block.counts(a.nf)
    return {"size": a.size, "engine": engine, "rep": a.rep, "fluid": fluid, "wall": wall}, total


def add_lammps(a):
    row, total = base(a, "lammps")
    try:
        with open(a.log, errors="replace") as f:
            r = lammps_block.parse(f.read(), a.steps)
    except (OSError, ValueError) as e:
        row.update(status="failed", detail=str(e))
        append(a.csv, row)
        print(f"bench: size={a.size} engine=lammps rep={a.rep} FAILED: {e}")
        return 1
    status = "ok" if r["particles"] == total else "count-mismatch"
    if r["nan"] or r["error"]:
        status = "unstable"
    row.update(status=status, particles=r["particles"], steps=r["steps"],
               seconds="%.4f" % r["loop_time_s"], particle_steps_per_s="%.6g" % r["particle_steps_per_s"],
               workers=r["procs"], per_core="%.6g" % r["per_core"],
               bytes_per_particle="" if r["bytes_per_particle"] is None else "%.1f" % r["bytes_per_particle"],
               detail=a.log)
    append(a.csv, row)
    print(f"bench:   run size={a.size} engine=lammps rep={a.rep} status={status} particles={r['particles']} "
          f"loop_time={r['loop_time_s']:.2f}s particle_steps_per_s={r['particle_steps_per_s']:.4g}")
    return 0 if status in ("ok", "count-mismatch") else 1


def add_pfsph(a):
    row, total = base(a, "pfsph")
    try:
        with open(a.run_json) as f:
            j = json.load(f)
        perf = j["performance"]
        pss = float(perf["particle_steps_per_s"])
        steps = int(perf["steps"])
        particles = int(perf["particles"])
        bpp = j.get("memory", {}).get("bytes_per_particle")
        # optional keys: top-level "threads" (the threads really used) and "status"
        t = j.get("threads", perf.get("threads"))
        threads = int(t) if isinstance(t, (int, float)) and t > 0 else a.threads
        run_status = j.get("status")
    except (OSError, ValueError, KeyError, TypeError) as e:
        row.update(status="failed", detail=f"{a.run_json}: {type(e).__name__}: {e}")
        append(a.csv, row)
        print(f"bench: size={a.size} engine=pfsph rep={a.rep} FAILED: cannot read "
              f"performance.particle_steps_per_s/steps/particles from {a.run_json}: {e}")
        return 1
    status = "ok" if particles == total else "count-mismatch"
    if pss <= 0 or (isinstance(run_status, str) and run_status != "finished"):
        status = "failed"
    if threads != a.threads:
        print(f"bench: WARNING pfsph ran {threads} threads, {a.threads} requested")
    row.update(status=status, particles=particles, steps=steps,
               seconds="%.4f" % (particles * steps / pss if pss > 0 else 0),
               particle_steps_per_s="%.6g" % pss, workers=threads, per_core="%.6g" % (pss / threads),
               bytes_per_particle="" if bpp is None else "%.1f" % float(bpp),
               detail=a.run_json if status != "failed" else f"{a.run_json}: status={run_status}")
    append(a.csv, row)
    print(f"bench:   run size={a.size} engine=pfsph rep={a.rep} status={status} particles={particles} "
          f"steps={steps} particle_steps_per_s={pss:.4g}")
    if status == "count-mismatch":
        print(f"bench: WARNING size={a.size} pfsph has {particles} particles, the LAMMPS input {total}")
    return 0 if status in ("ok", "count-mismatch") else 1


def fail(a):
    row, _ = base(a, a.engine)
    row.update(status="failed", detail=a.why)
    append(a.csv, row)
    print(f"bench: size={a.size} engine={a.engine} rep={a.rep} FAILED: {a.why}")
    return 0


def fmt(x):
    return "%.4g" % x


def summary(a):
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    sizes = []
    for r in rows:
        if r["size"] not in sizes:
            sizes.append(r["size"])
    med = {}
    rc = 0
    for size in sizes:
        for engine in (("lammps",) if a.lammps_only else ("pfsph", "lammps")):
            rs = [r for r in rows if r["size"] == size and r["engine"] == engine]
            good = [r for r in rs if r["status"] in ("ok", "count-mismatch")]
            if not good:
                print(f"bench: size={size} engine={engine} no successful run ({len(rs)} tried)")
                rc = 1
                continue
            pss = statistics.median(float(r["particle_steps_per_s"]) for r in good)
            pc = statistics.median(float(r["per_core"]) for r in good)
            bpps = [float(r["bytes_per_particle"]) for r in good if r["bytes_per_particle"]]
            bpp = "%.0f" % statistics.median(bpps) if bpps else "n/a"
            spread = (max(float(r["per_core"]) for r in good) / min(float(r["per_core"]) for r in good) - 1) * 100
            r0 = good[0]
            med[(size, engine)] = pc
            print(f"bench: size={size} engine={engine} particles={r0['particles']} fluid={r0['fluid']} "
                  f"wall={r0['wall']} steps={r0['steps']} workers={r0['workers']} runs={len(good)}/{len(rs)} "
                  f"particle_steps_per_s={fmt(pss)} per_core={fmt(pc)} bytes_per_particle={bpp} "
                  f"spread={spread:.0f}%")
    large = a.large or (sizes[-1] if sizes else None)
    if a.lammps_only:
        if (large, "lammps") in med:
            print(f"bench: lammps-only size={large} lammps_particle_steps_per_s_per_core={fmt(med[(large, 'lammps')])}")
        return rc
    if (large, "pfsph") in med and (large, "lammps") in med:
        p, l = med[(large, "pfsph")], med[(large, "lammps")]
        print(f"bench: pfsph_vs_lammps_ratio={p / l:.3f} pfsph_particle_steps_per_s_per_core={fmt(p)} "
              f"lammps_particle_steps_per_s_per_core={fmt(l)}")
    else:
        print(f"bench: no ratio: size={large} lacks a successful pfsph or lammps run")
        rc = 1
    return rc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("add-lammps", "add-pfsph", "fail"):
        p = sub.add_parser(name)
        p.add_argument("csv"); p.add_argument("--size", required=True)
        p.add_argument("--rep", type=int, required=True); p.add_argument("--nf", type=int, required=True)
        if name == "add-lammps":
            p.add_argument("--log", required=True); p.add_argument("--steps", type=int, default=200)
        elif name == "add-pfsph":
            p.add_argument("--run-json", required=True); p.add_argument("--threads", type=int, required=True)
        else:
            p.add_argument("--engine", required=True); p.add_argument("--why", required=True)
    p = sub.add_parser("summary"); p.add_argument("csv"); p.add_argument("--large")
    p.add_argument("--lammps-only", action="store_true")
    a = ap.parse_args()
    return {"add-lammps": add_lammps, "add-pfsph": add_pfsph, "fail": fail, "summary": summary}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
