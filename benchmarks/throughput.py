"""Throughput of the WCSPH step: fluid-particle-steps per second and bytes per particle.

    python benchmarks/throughput.py                 # N = 10k, 100k, 1M; 1 and 2 threads
    python benchmarks/throughput.py --quick         # N = 10k only, fewer steps (the CI smoke test)
    python benchmarks/throughput.py --sizes 100000 --threads 2 --csv out.csv
    python benchmarks/throughput.py --dimension 2 3  # 2D and 3D side by side
    python benchmarks/throughput.py --rounds 2 --developed-tstar 6 --developed-max 10000
                                                    # best of 2 alternating sweeps; developed flow at T* = 6

The scene is the course's (h = 0.5, eta = 0.01, nu = 0.08, dt = 5e-4, push-back
walls) scaled up: a square water column of N particles in the corner of a
tank three columns wide and two high (in 3D, --dimension 3: a cube of N
particles in the corner of a tank three wide, two high and one deep, at the
same h, eta, nu and dt). Each size runs in a fresh process so
that its peak memory is its own. Three states are timed, side by side in the
same process:

- start: the column as sampled (rows in lattice order: the best case for caches);
- shuffled: the same particles with their rows in random order, the memory
  order of a fully mixed flow (the worst case for a code that never reorders);
- developed: (N <= --developed-max only) the column after it has collapsed
  and splashed for --developed-time simulated seconds, or with
  --developed-tstar for T* = t sqrt(g / H) of the column's own time scale
  (H its height; the front reaches the far wall near T* = 2.5, the flow has
  run up, plunged and mixed by T* = 6).

Bytes per particle: peak RSS of the process minus that of the same
interpreter after importing sphpy and numpy, divided by N, taken after the
start state's timing (before the shuffled copy is made).

With --rounds R the whole sweep runs R times, configurations alternating, and
each figure is the best of its rounds (load from other work on a shared
machine then falls on all configurations alike). The cost per particle-step
relative to the smallest N, the 2-thread speed-up and developed / start are
printed under the table. A bit-identity check (--identity-n, 0 to skip) steps
the same scene on 1 and on 2 threads in one process and compares positions
and velocities by particle id, bit for bit.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
import warnings

from common import DX, child, column, core_fingerprint, machine, rss_bytes


def _column(n: int, dimension: int = 2):
    """A square (cube) column of n particles (n ** (1/D) of them along each side) and its tank."""
    return column(float(n ** (1.0 / dimension)) * DX, dimension)


def mean_neighbours(x, radius: float) -> float:
    """Mean number of other fluid particles closer than `radius` (cell lists in numpy; no SciPy needed)."""
    import numpy as np

    x = np.asarray(x, dtype=np.float64)
    n, dim = x.shape
    cells = np.floor((x - x.min(0)) / radius).astype(np.int64)
    span = int(cells.max()) + 3
    key = sum(cells[:, a] * span**a for a in range(dim))
    order = np.argsort(key, kind="stable")
    key, x = key[order], x[order]
    uniq, first, count = np.unique(key, return_index=True, return_counts=True)
    total = 0
    for offset in np.ndindex(*(3,) * dim):
        shift = sum((o - 1) * span**a for a, o in enumerate(offset))
        cell = np.searchsorted(uniq, key + shift).clip(0, len(uniq) - 1)
        rep = np.where(uniq[cell] == key + shift, count[cell], 0)
        i = np.repeat(np.arange(n), rep)
        j = np.repeat(first[cell], rep) + np.arange(rep.sum()) - np.repeat(np.cumsum(rep) - rep, rep)
        total += int((((x[i] - x[j]) ** 2).sum(1) < radius * radius).sum())
    return (total - n) / n


def _timed(sim, steps: int, repeats: int) -> float:
    """Best of `repeats` runs of `steps` steps, in fluid-particle-steps per second."""
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.step(steps)
        best = max(best, sim.n_fluid * steps / (time.perf_counter() - t0))
    return best


def measure(
    n: int,
    threads: int,
    steps: int,
    repeats: int,
    developed_max: int,
    developed_time: float,
    dimension: int = 2,
    developed_tstar: float = 0.0,
) -> dict:
    import numpy as np

    import sphpy

    base = rss_bytes()
    warnings.simplefilter("ignore", sphpy.StabilityWarning)  # the course's dt is at CFL 0.98 by design
    fluid, domain = _column(n, dimension)
    sim = sphpy.Simulation(fluid, domain=domain, threads=threads)
    sim.step(2)
    row = {"n_fluid": sim.n_fluid, "threads": threads, "dimension": dimension, "steps": steps}
    before = dict(sim.pass_seconds)
    row["start"] = _timed(sim, steps, repeats)
    passes = {k: v - before[k] for k, v in sim.pass_seconds.items()}
    total = sum(passes.values())
    row["passes"] = {k: round(v / total, 4) for k, v in passes.items()}
    row["bytes_per_particle"] = (rss_bytes() - base) / sim.n_fluid  # before the shuffled copy exists
    h = sim.params.h if hasattr(sim, "params") else 0.5
    if n <= 200_000:
        row["neighbours_start"] = mean_neighbours(sim.positions[: sim.n_fluid], 2 * h)

    shuffled = fluid[np.random.default_rng(0).permutation(len(fluid))]
    sim2 = sphpy.Simulation(shuffled, domain=domain, threads=threads)
    sim2.step(2)
    row["shuffled"] = _timed(sim2, steps, repeats)
    del sim2

    if n <= developed_max:
        if developed_tstar:
            height = float(fluid[:, 1].max() - fluid[:, 1].min()) + 0.5
            developed_time = developed_tstar * (height / 9.8) ** 0.5
        sim.run(until=developed_time)
        # side by side: a fresh start and the developed flow timed in turn, best of each
        fresh = sphpy.Simulation(fluid, domain=domain, threads=threads)
        fresh.step(2)
        row["start_paired"] = row["developed"] = 0.0
        for _ in range(repeats):
            row["start_paired"] = max(row["start_paired"], _timed(fresh, steps, 1))
            row["developed"] = max(row["developed"], _timed(sim, steps, 1))
        row["developed_time"] = developed_time
        row["neighbours_developed"] = mean_neighbours(sim.positions[: sim.n_fluid], 2 * h)
    return row


def identity(n: int, steps: int) -> dict:
    """The same scene stepped on 1 and on 2 threads: positions and velocities by id, bit for bit."""
    import numpy as np

    import sphpy

    warnings.simplefilter("ignore", sphpy.StabilityWarning)
    fluid, domain = _column(n)
    out = []
    for threads in (1, 2):
        sim = sphpy.Simulation(fluid, domain=domain, threads=threads)
        sim.step(steps)
        out.append((sim.by_id(sim.positions), sim.by_id(sim.velocities), sim.time))
    (p1, v1, t1), (p2, v2, t2) = out
    return {
        "n_fluid": len(fluid),
        "steps": steps,
        "time": t1,
        "identical": bool(
            np.array_equal(p1.view(np.uint32), p2.view(np.uint32))
            and np.array_equal(v1.view(np.uint32), v2.view(np.uint32))
            and t1 == t2
        ),
        "max_position_difference": float(np.abs(p1.astype(np.float64) - p2).max()),
    }


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=0, help="steps per timing (default: about 5e6 particle-steps)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--developed-max", type=int, default=100_000)
    ap.add_argument("--developed-time", type=float, default=2.0)
    ap.add_argument(
        "--developed-tstar",
        type=float,
        default=0.0,
        help="developed flow at T* = t sqrt(g/H) instead of --developed-time seconds",
    )
    ap.add_argument("--rounds", type=int, default=1, help="alternating sweeps; each figure is the best of them")
    ap.add_argument("--identity-n", type=int, default=10_000, help="N of the 1 vs 2 threads bit check (0: skip)")
    ap.add_argument("--identity-steps", type=int, default=500)
    ap.add_argument(
        "--dimension",
        type=int,
        nargs="+",
        choices=(2, 3),
        default=[2],
        help="2, 3, or both (each size in each dimension, side by side)",
    )
    ap.add_argument("--quick", action="store_true", help="N = 10k, 1 repeat, short runs (smoke test)")
    ap.add_argument("--csv", default="")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # internal: measure one configuration, print JSON
    ap.add_argument("--identity", help=argparse.SUPPRESS)  # internal: n,steps of the bit check, print JSON
    return ap


def _measure_in_child(args, n: int, threads: int, dimension: int) -> dict:
    steps = 20 if args.quick else (args.steps or max(10, int(5e6 / n)))
    cmd = [
        sys.executable,
        __file__,
        "--one",
        f"{n},{threads},{steps},{dimension}",
        "--repeats",
        str(args.repeats),
        "--developed-max",
        str(args.developed_max),
        "--developed-time",
        str(args.developed_time),
        "--developed-tstar",
        str(args.developed_tstar),
    ]
    return json.loads(child(cmd, dict(os.environ, OMP_NUM_THREADS=str(threads))).strip().splitlines()[-1])


def _keep_best(best: dict, key: tuple, row: dict) -> dict:
    """Each figure the best of its rounds (memory: the least)."""
    old = best.get(key)
    if old is None:
        best[key] = row
        return row
    for f in ("start", "shuffled", "developed", "start_paired"):
        if f in row:
            old[f] = max(old[f], row[f])
    old["bytes_per_particle"] = min(old["bytes_per_particle"], row["bytes_per_particle"])
    return old


def _sweep(args) -> dict[tuple, dict]:
    """Every (dimension, N, threads), round after round; the table's rows printed in the last round."""
    best: dict[tuple, dict] = {}
    for rnd in range(args.rounds):
        for n in args.sizes:
            for dimension in args.dimension:
                for threads in args.threads:
                    row = _measure_in_child(args, n, threads, dimension)
                    row = _keep_best(best, (dimension, row["n_fluid"], threads), row)
                    if rnd == args.rounds - 1:
                        dev = f"{row['developed'] / 1e6:9.2f}" if "developed" in row else f"{'-':>9}"
                        top = ", ".join(
                            f"{k} {v:.0%}" for k, v in sorted(row["passes"].items(), key=lambda kv: -kv[1])[:4]
                        )
                        print(
                            f"{dimension:>2} {row['n_fluid']:>9} {threads:>3} {row['start'] / 1e6:10.2f} "
                            f"{row['shuffled'] / 1e6:9.2f} {dev} {row['bytes_per_particle']:10.0f}  {top}",
                            flush=True,
                        )
    return best


def _print_ratios(by: dict[tuple, dict]) -> None:
    """The 2-thread speed-up, the cost per particle-step against the smallest N, developed / start, 3D / 2D."""
    for (d, n, t), r in by.items():
        if t == 2 and (d, n, 1) in by:
            print(f"# {d}D N = {n}: 2 threads / 1 thread = {r['start'] / by[(d, n, 1)]['start']:.2f}")
    for (d, n, t), r in by.items():
        ref = min((k for k in by if k[0] == d and k[2] == t), key=lambda k: k[1])
        if ref[1] != n:
            print(
                f"# {d}D N = {n}, {t} thread(s): cost per particle-step {by[ref]['start'] / r['start']:.2f}x "
                f"that at N = {ref[1]} (shuffled {by[ref]['shuffled'] / r['shuffled']:.2f}x)"
            )
    for (d, n, t), r in by.items():
        if "developed" in r:
            print(
                f"# {d}D N = {n}, {t} thread(s): developed (t = {r['developed_time']:.2f} s) / start = "
                f"{r['developed'] / r['start_paired']:.2f} (timed in turn: {r['developed'] / 1e6:.2f} M/s against "
                f"{r['start_paired'] / 1e6:.2f} M/s); neighbours per particle (within 2h) "
                f"{r['neighbours_start']:.1f} at the start, {r['neighbours_developed']:.1f} developed"
            )
    for (d, n, t), r in by.items():
        two = next((by[k] for k in by if k[0] == 2 and k[2] == t and abs(k[1] - n) <= 0.1 * n), None)
        if d == 3 and two is not None:
            print(
                f"# N ~ {n}, {t} thread(s): 3D / 2D = {r['start'] / two['start']:.2f} in fluid-particle-steps/s, "
                f"{r['bytes_per_particle'] / two['bytes_per_particle']:.2f} in bytes per particle"
            )


def _identity_check(args) -> dict:
    cmd = [sys.executable, __file__, "--identity", f"{args.identity_n},{args.identity_steps}"]
    ident = json.loads(child(cmd, dict(os.environ)).strip().splitlines()[-1])
    print(
        f"# 1 vs 2 threads, N = {ident['n_fluid']}, {ident['steps']} steps (t = {ident['time']:.3f} s): "
        + (
            "bit-identical"
            if ident["identical"]
            else f"DIFFERENT (max position difference {ident['max_position_difference']:.3g} m)"
        )
    )
    return ident


CSV_FIELDS = (
    "dimension",
    "n_fluid",
    "threads",
    "start",
    "shuffled",
    "developed",
    "bytes_per_particle",
    "steps",
    "developed_time",
    "neighbours_start",
    "neighbours_developed",
    "start_paired",
)


def _write_csv(path: str, rows: list[dict], ident: dict | None) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_FIELDS)
        for r in rows:
            w.writerow([r.get(f, "") for f in CSV_FIELDS])
    if ident is not None:
        with open(os.path.splitext(path)[0] + "_identity.json", "w") as fh:
            json.dump(ident, fh)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.one:
        n, threads, steps, dimension = (int(x) for x in args.one.split(","))
        row = measure(
            n, threads, steps, args.repeats, args.developed_max, args.developed_time, dimension, args.developed_tstar
        )
        print(json.dumps(row))
        return 0
    if args.identity:
        n, steps = (int(x) for x in args.identity.split(","))
        print(json.dumps(identity(n, steps)))
        return 0
    if args.quick:
        args.sizes, args.repeats, args.developed_time, args.developed_tstar = [10_000], 1, 0.05, 0.0
        args.identity_n, args.identity_steps = min(args.identity_n, 2_000), min(args.identity_steps, 20)
    fingerprint = core_fingerprint()
    print(f"# sphpy throughput on {machine()}, {fingerprint}; best of {args.rounds} round(s) x {args.repeats} repeats")
    print(f"{'D':>2} {'N':>9} {'thr':>3} {'start M/s':>10} {'shuffled':>9} {'developed':>9} {'B/particle':>10}  passes")
    best = _sweep(args)
    _print_ratios(best)
    if core_fingerprint() != fingerprint:
        print(f"# WARNING: the sphpy core changed during the run (now {core_fingerprint()}): figures mix two builds")
    ident = _identity_check(args) if args.identity_n else None
    if args.csv:
        _write_csv(args.csv, list(best.values()), ident)
    return 0


if __name__ == "__main__":
    sys.exit(main())
