"""sphpy against SPlisHSPlasH (pysplishsplash 2.19) and a Taichi baseline on the same 2D dam break, side by side.

    python benchmarks/peers.py                          # N = 5k, 20k, 80k; 1 and 2 threads; 2 rounds
    python benchmarks/peers.py --sizes 20000 --threads 1 --rounds 3 --csv peers.csv
    python benchmarks/peers.py --quick                  # N = 2k, 1 thread, 1 round (the smoke test)
    python benchmarks/peers.py --fix-gl                 # make `import pysplishsplash` work (see below)

The scene is benchmarks/throughput.py's: a square column of N fluid particles
(spacing dx = 0.5 m) in the corner of a tank three columns wide and two high,
the course's WCSPH parameters in sphpy (h = dx, cubic spline, support
2h = 2 dx, rho0 = 1000, g = 9.8, eta = 0.01 so c0 = 980 m/s and
k = rho0 c0^2 / 7 = 1.372e8 Pa, gamma = 7, nu = 0.08, fixed dt = 5e-4 s,
push-back walls). SPlisHSPlasH gets the closest equivalent it has: 2D
(`sim2D`), particle radius dx/2 (so the same spacing and support radius
4 r = 2 dx), its 2D cubic spline, WCSPH with the same stiffness and exponent
and a fixed dt of 0.4 dx / c0 = 2.04e-4 s (its WCSPH has no sound-speed
limit, and at sphpy's 5e-4 s, CFL 0.98, its particles clump; --splash-dt
5e-4 shows it), the "Standard"
viscosity with nu = 0.08, the tank's walls as Akinci 2012 boundary particles
(its own sampling of a box), z-sort on (its default re-sort every 500
steps). Its DFSPH runs the same scene with the CFL settings and solver
bounds of the 2D dam break scene it ships (DamBreakModel_2D.json: CFL
factor 1, max time step 0.005 s, density error 0.1 %, at most 100
iterations, divergence solver on); a 10 times larger max step (scaled with
the radius) leaves its solver unconverged.

The dam-break run (--run-n, --run-tstar) steps each engine from t = 0 to
T* = t sqrt(g/H) = 1 (the column's front near the far wall) and reports
simulated seconds per wall second with the largest compression seen on
the way (sampled every 20 steps, untimed); it also has sphpy-stiff, sphpy at
eta = 0.005 (c0 = 1960 m/s) and dt = 2.5e-4 s, the same CFL number, and
sphpy-dfsph, sphpy's DFSPH with SPlisHSPlasH DFSPH's bounds (max step 5 ms,
0.1 % mean density error; its own CFL factor, 0.4, and 1 % peak bound).

Each measurement runs in a fresh process (so that thread count, memory and
OpenMP runtime are its own); the engines alternate within each round and
the best of the rounds is kept, so that load from other work on the
machine falls on all of them alike. Reported per engine: fluid-particle-
steps per second of the timed loop (start-up and the first steps
excluded), simulated seconds per wall second, the time step, the largest
compression max(rho/rho0 - 1) over the fluid at the end of the timed steps,
and bytes per particle (peak RSS minus that of the interpreter after its
imports, over N).

The Taichi baseline (engine taichi-wcsph) is benchmarks/taichi_wcsph.py: a
plain WCSPH in Taichi 1.7 on its CPU backend with sphpy's parameters and
walls, threads from OMP_NUM_THREADS; see its docstring.

pysplishsplash and taichi are optional extras (`pip install ".[bench]"`);
without them their columns are skipped with a note. pysplishsplash's 2.19 wheel bundles
libGLdispatch, libGLX and libOpenGL, and `import pysplishsplash` segfaults
when its bundled libGLU also loads the system libGL; `--fix-gl` replaces the
three bundled files by links to the system's (Debian: libgl1, libglx0,
libopengl0).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
import warnings

import splash
from common import DT, DX, MAX_WALL, SAMPLE, column, core_fingerprint, machine, rss_bytes, run_row, square_side

SPLASH_DT = 0.4 * DX / (9.8 / 0.01)  # 2.04e-4 s: CFL 0.4 at c0 = 980 m/s (at sphpy's 5e-4 its WCSPH clumps)
ENGINES = ("sphpy", "splash-wcsph", "splash-dfsph", "taichi-wcsph")
#: the dam-break run also has sphpy at half the course's eta (c0 = 1960 m/s, k x 4) and half its dt (the same
#: CFL number), the stiffness and dt that bring its max compression under 1 %, and sphpy's DFSPH with
#: SPlisHSPlasH DFSPH's bounds (max dt 5 ms, 0.1 % mean density error)
RUN_ENGINES = ("sphpy", "sphpy-stiff", "sphpy-dfsph", "splash-wcsph", "splash-dfsph", "taichi-wcsph")
DFSPH_DT_MAX = 0.005  # [s]: DamBreakModel_2D.json's cflMaxTimeStepSize


def dam_break_column(n: int):
    """The scene's fluid and domain: a square column of about n particles (common.column)."""
    return column(square_side(n))


# ---------------------------------------------------------------- sphpy
def run_sphpy(n: int, steps: int, until: float = 0.0, variant: str = "sphpy") -> dict:
    import numpy as np

    import sphpy

    base = rss_bytes()
    warnings.simplefilter("ignore", sphpy.StabilityWarning)  # the course's dt is at CFL 0.98 by design
    fluid, domain = dam_break_column(n)
    params = {
        "sphpy": sphpy.Parameters(),
        "sphpy-stiff": sphpy.Parameters(eta=0.005, dt=DT / 2),
        # its dt from the flow speed (cfl h / |v|max) up to SPlisHSPlasH DFSPH's max step
        "sphpy-dfsph": sphpy.Parameters(solver="dfsph", dt="adaptive", dt_max=DFSPH_DT_MAX),
    }[variant]
    sim = sphpy.Simulation(fluid, domain=domain, params=params)
    sim.step(5)
    if until:  # the dam break from t = 0 to `until`, max compression sampled every SAMPLE steps, untimed
        return _run_until(
            lambda k: sim.step(k),
            lambda: sim.time,
            lambda: np.asarray(sim.densities[: sim.n_fluid]),
            sim.n_fluid,
            until,
            1000.0,
        )
    t0, s0 = time.perf_counter(), sim.time
    sim.step(steps)
    wall = time.perf_counter() - t0
    rho = np.asarray(sim.densities[: sim.n_fluid])
    return {
        "n_fluid": sim.n_fluid,
        "rate": sim.n_fluid * steps / wall,
        "sim_per_wall": (sim.time - s0) / wall,
        "dt": sim.dt,
        "compression": float(rho.max() / 1000.0 - 1.0),
        "compression_p99": float(np.percentile(rho, 99) / 1000.0 - 1.0),
        "bytes_per_particle": (rss_bytes() - base) / sim.n_fluid,
    }


def _run_until(step, now, densities, n_fluid: int, until: float, rho0: float) -> dict:
    import numpy as np

    wall, steps, worst, worst99 = 0.0, 0, -1.0, -1.0
    t_start = now()
    while now() < until and wall < MAX_WALL:
        t0 = time.perf_counter()
        step(SAMPLE)
        wall += time.perf_counter() - t0
        steps += SAMPLE
        rho = densities()
        worst = max(worst, float(rho.max()) / rho0 - 1.0)
        worst99 = max(worst99, float(np.percentile(rho, 99)) / rho0 - 1.0)
    return run_row(n_fluid, now() - t_start, wall, steps, worst, worst99, now() >= until)


# ---------------------------------------------------------------- driver
def taichi_imports() -> bool:
    """Whether `import taichi` works (in a child: it takes a second and prints a banner)."""
    return subprocess.run([sys.executable, "-c", "import taichi"], capture_output=True).returncode == 0


def measure(engine: str, n: int, threads: int, steps: int, until: float = 0.0) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    env.setdefault("OMP_WAIT_POLICY", "passive")
    proc = subprocess.run(
        [sys.executable, __file__, "--one", f"{engine},{n},{steps},{until}"],
        capture_output=True,
        text=True,
        env=env,
        timeout=3600,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{engine} N={n} threads={threads} failed (exit {proc.returncode}): {proc.stderr[-2000:]}")
    row = json.loads(lines[-1][len("RESULT ") :])
    row.update(engine=engine, threads=threads)
    row.setdefault("steps", steps)
    return row


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5_000, 20_000, 80_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=2, help="rounds of alternating runs; the best is kept")
    ap.add_argument("--particle-steps", type=float, default=4e6, help="timed fluid-particle-steps per run (WCSPH)")
    ap.add_argument(
        "--engines",
        nargs="+",
        choices=RUN_ENGINES,
        default=list(RUN_ENGINES),
        help="sphpy-stiff and sphpy-dfsph run only in the dam-break run",
    )
    ap.add_argument(
        "--splash-dt",
        type=float,
        default=SPLASH_DT,
        help="SPlisHSPlasH WCSPH's fixed dt (default 0.4 dx / c0; 5e-4 is sphpy's course dt)",
    )
    ap.add_argument("--run-n", type=int, default=20_000, help="N of the dam-break run (simulated s per wall s)")
    ap.add_argument("--run-threads", type=int, default=1)
    ap.add_argument(
        "--run-tstar",
        type=float,
        default=1.0,
        help="the run goes to T* = t sqrt(g/H) (H the column's height); 0 skips it",
    )
    ap.add_argument("--quick", action="store_true", help="N = 2k, 1 thread, 1 round, short runs (smoke test)")
    ap.add_argument("--csv", default="")
    ap.add_argument("--fix-gl", action="store_true", help="link pysplishsplash's bundled GL libraries to the system's")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # internal: engine,n,steps -> one RESULT line
    return ap


def _one(spec: str) -> None:
    """One measurement in this process (a child of main): its RESULT line."""
    engine, n, steps, until = spec.split(",")
    n, steps, until = int(n), int(steps), float(until)
    if engine.startswith("sphpy"):
        row = run_sphpy(n, steps, until, engine)
    elif engine == "taichi-wcsph":  # benchmarks/taichi_wcsph.py, the issue's Taichi baseline
        import taichi_wcsph

        row = taichi_wcsph.run(n, steps, int(os.environ.get("OMP_NUM_THREADS", "1")), until, SAMPLE)
    else:
        row = splash.run(n, steps, 0 if engine == "splash-wcsph" else 4, until)
    print("RESULT " + json.dumps(row), flush=True)


def _available(engines: list[str]) -> list[str]:
    """The engines that can run here; a note for each peer that cannot."""
    status = splash.status() if any(e.startswith("splash") for e in engines) else "ok"
    if status != "ok":
        why = (
            "not installed (pip install '.[bench]')"
            if status == "absent"
            else "installed but its import crashes (the libGL clash: python benchmarks/peers.py --fix-gl)"
        )
        print(f"# SPlisHSPlasH skipped: pysplishsplash {why}")
        engines = [e for e in engines if not e.startswith("splash")]
    if "taichi-wcsph" in engines and not taichi_imports():
        print("# Taichi skipped: taichi not installed (pip install '.[bench]')")
        engines.remove("taichi-wcsph")
    return engines


def _sweep(args, engines) -> dict[tuple, dict]:
    """Every (engine, N, threads) from the start state, best of the rounds."""
    best: dict[tuple, dict] = {}
    for _ in range(args.rounds):
        for n in args.sizes:
            for threads in args.threads:
                for engine in (e for e in engines if e not in ("sphpy-stiff", "sphpy-dfsph")):
                    # DFSPH costs several WCSPH steps per step: a quarter of the particle-steps
                    work = args.particle_steps / (4 if engine == "splash-dfsph" else 1)
                    steps = max(10, int(work / n))
                    row = measure(engine, n, threads, steps)
                    key = (engine, n, threads)
                    if key not in best or row["rate"] > best[key]["rate"]:
                        best[key] = row
    return best


def _print_table(best, args) -> None:
    print(
        f"{'N':>7} {'thr':>3} | {'fluid-particle-steps/s (M)':^43} | {'sphpy /':^15} | "
        f"{'simulated s per wall s':^30} | {'max compression %':^31}"
    )
    print(
        f"{'':>7} {'':>3} | {'sphpy':>10} {'SPH WCSPH':>11} {'SPH DFSPH':>11} {'Taichi':>8} | {'SPH WC':>7} {'Taichi':>7} | "
        f"{'sphpy':>9} {'SPH WC':>9} {'SPH DF':>9} | {'sphpy':>7} {'WC':>7} {'DF':>7} {'Taichi':>7}"
    )

    def cell(engine, n, t, field, scale=1.0, fmt="{:.2f}", width=10):
        r = best.get((engine, n, t))
        return f"{fmt.format(r[field] * scale) if r else '-':>{width}}"

    for n in args.sizes:
        for t in args.threads:
            s, w, ti = (best.get((e, n, t)) for e in ("sphpy", "splash-wcsph", "taichi-wcsph"))
            ratio = f"{s['rate'] / w['rate']:.2f}" if s and w else "-"
            ratio_ti = f"{s['rate'] / ti['rate']:.2f}" if s and ti else "-"
            nf = (s or w or ti or {}).get("n_fluid", n)
            print(
                f"{nf:>7} {t:>3} | {cell('sphpy', n, t, 'rate', 1e-6)} {cell('splash-wcsph', n, t, 'rate', 1e-6, width=11)} "
                f"{cell('splash-dfsph', n, t, 'rate', 1e-6, width=11)} {cell('taichi-wcsph', n, t, 'rate', 1e-6, width=8)} | "
                f"{ratio:>7} {ratio_ti:>7} | "
                f"{cell('sphpy', n, t, 'sim_per_wall', fmt='{:.4f}', width=9)} "
                f"{cell('splash-wcsph', n, t, 'sim_per_wall', fmt='{:.4f}', width=9)} "
                f"{cell('splash-dfsph', n, t, 'sim_per_wall', fmt='{:.4f}', width=9)} | "
                f"{cell('sphpy', n, t, 'compression', 100, '{:.2f}', 7)} {cell('splash-wcsph', n, t, 'compression', 100, '{:.2f}', 7)} "
                f"{cell('splash-dfsph', n, t, 'compression', 100, '{:.2f}', 7)} "
                f"{cell('taichi-wcsph', n, t, 'compression', 100, '{:.2f}', 7)}",
                flush=True,
            )


def _print_notes(best, engines, args) -> None:
    dts = {e: next((r["dt"] for (en, _, _), r in best.items() if en == e), None) for e in engines}
    nbs = [r["neighbours"] for (e, _, _), r in best.items() if "neighbours" in r]
    print(
        "# dt: "
        + ", ".join(f"{e} {v:.3g} s" for e, v in dts.items() if v)
        + (
            f"; SPlisHSPlasH neighbours per fluid particle (boundary included) {min(nbs):.1f}-{max(nbs):.1f}"
            if nbs
            else ""
        )
    )
    big = max(args.sizes)
    for e in engines:
        r = best.get((e, big, min(args.threads)))
        if r:
            print(
                f"# {e} N = {r['n_fluid']}: {r['bytes_per_particle']:.0f} bytes per particle (peak RSS of its process)"
            )


def _dam_break_runs(args, engines) -> list[dict]:
    """Each engine from t = 0 to T* = run_tstar: simulated seconds per wall second, largest compression."""
    until = args.run_tstar * (square_side(args.run_n) / 9.8) ** 0.5
    print(
        f"# dam-break run, N ~ {args.run_n}, {args.run_threads} thread(s), t = 0 to {until:.2f} s "
        f"(T* = {args.run_tstar:g}); compression sampled every {SAMPLE} steps, untimed"
    )
    print(
        f"{'engine':>13} {'N':>7} {'steps':>6} {'mean dt':>9} {'wall s':>7} {'sim s / wall s':>14} "
        f"{'M steps/s':>9} {'max compression %':>17} {'p99 %':>6}  (runs stop after {MAX_WALL:g} s of wall time: "
        f"SPHPY_PEERS_MAX_WALL)"
    )
    runs = []
    for engine in engines:
        r = measure(engine, args.run_n, args.run_threads, 0, until)
        r["mode"] = "run"
        runs.append(r)
        print(
            f"{engine:>13} {r['n_fluid']:>7} {r['steps']:>6} {r['dt']:9.2e} {r['wall']:7.1f} "
            f"{r['sim_per_wall']:14.4f} {r['rate'] / 1e6:9.2f} {r['compression'] * 100:17.2f} "
            f"{r['compression_p99'] * 100:6.2f}"
            + ("" if r["complete"] else f"  stopped at t = {r['simulated']:.3f} s"),
            flush=True,
        )
    return runs


CSV_FIELDS = (
    "mode",
    "engine",
    "n_fluid",
    "threads",
    "steps",
    "rate",
    "sim_per_wall",
    "dt",
    "compression",
    "compression_p99",
    "neighbours",
    "bytes_per_particle",
    "simulated",
    "wall",
    "complete",
)


def _write_csv(path: str, best, runs) -> None:
    with open(path, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        wr.writeheader()
        for r in best.values():
            wr.writerow(dict(r, mode="start"))
        for r in runs:
            wr.writerow(r)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.fix_gl:
        splash.fix_gl()
        return 0
    if args.one:
        _one(args.one)
        return 0
    if args.quick:
        args.sizes, args.threads, args.rounds, args.particle_steps = [2_000], [1], 1, 1e5
        args.run_n, args.run_tstar = 2_000, min(args.run_tstar, 0.05)
    os.environ["SPHPY_PEERS_SPLASH_DT"] = repr(args.splash_dt)  # the children read it
    print(
        f"# sphpy vs SPlisHSPlasH 2.19 and a Taichi 1.7 baseline, 2D dam break, on {machine()}, "
        f"{core_fingerprint()}; best of {args.rounds} alternating round(s)"
    )
    engines = _available(list(args.engines))
    best = _sweep(args, engines)
    _print_table(best, args)
    _print_notes(best, engines, args)
    runs = _dam_break_runs(args, engines) if args.run_tstar else []
    if args.csv:
        _write_csv(args.csv, best, runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
