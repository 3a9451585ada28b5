"""What a term costs: the same scene with and without viscosity, boundary particles, push-back walls.

    python benchmarks/passes.py                       # the hydrostatic tank, 5 rounds of 1000 steps
    python benchmarks/passes.py --scene dam-break --steps 500
    python benchmarks/passes.py --quick               # one short round (the test suite's smoke test)
    python benchmarks/passes.py --json passes.json    # also write the numbers

A scene runs only the passes it enables, so turning a term off removes its
pass (or, for viscosity, which shares the pressure pass's neighbour loop,
its part of that pass) and its cost. This measures both: each variant is the scene with one
override (nu = 0, particles = false, walls = false), built fresh, warmed up,
then timed for --steps steps. Variants run interleaved, round after round,
so that a change in the machine's load between rounds hits them all alike;
the report gives the median over rounds of fluid-particle-steps per second,
its ratio to the scene with every term, and the seconds each pass took per
step (from Simulation.pass_seconds). The default scene, the hydrostatic
tank, has all three terms and stays in place without any one of them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings

VARIANTS = (
    ("all terms", []),
    ("nu = 0", ["nu=0"]),
    ("no boundary particles", ["particles=false"]),
    ("no push-back walls", ["walls=false"]),
)


def measure(scene, start, steps: int, threads: int) -> dict:
    """One timed run of a fresh simulation from the fluid state of `start`: rate and per-pass seconds per step."""
    sim = scene.build(threads=threads)
    n = sim.n_fluid
    sim.positions[:n] = start.positions[:n]  # writable views of the solver's state
    sim.velocities[:n] = start.velocities[:n]
    sim.step(1)  # neighbours and densities of the new state, outside the timing
    before = sim.pass_seconds
    t0 = time.perf_counter()
    sim.step(steps)
    seconds = time.perf_counter() - t0
    after = sim.pass_seconds
    return {
        "rate": sim.n_fluid * steps / seconds,
        "n_fluid": sim.n_fluid,
        "passes": sim.pass_names,
        "pass_seconds_per_step": {p: (after[p] - before.get(p, 0.0)) / steps for p in sim.pass_names},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="hydrostatic", help="a scene with viscosity, boundary particles and walls")
    parser.add_argument("--steps", type=int, default=300, help="timed steps per run")
    parser.add_argument("--warmup", type=int, default=2000, help="steps of the full scene before the timed ones")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--threads", type=int, default=0, help="solver threads (0: OMP_NUM_THREADS)")
    parser.add_argument("--quick", action="store_true", help="one round of 50 steps after 50")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = parser.parse_args(argv)
    if args.quick:
        args.steps, args.rounds, args.warmup = 50, 1, 50

    from sphpy import scenes

    base = scenes.load(args.scene)
    variants = [(label, base.override(overrides)) for label, overrides in VARIANTS]
    runs: dict[str, list[dict]] = {label: [] for label, _ in variants}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a scene's own dt warning says nothing about cost
        start = base.build(threads=args.threads).step(args.warmup)
        for _ in range(args.rounds):
            for label, scene in variants:
                runs[label].append(measure(scene, start, args.steps, args.threads))

    results = []
    for label, _ in variants:
        rs = runs[label]
        passes = rs[0]["passes"]
        results.append(
            {
                "variant": label,
                "passes": passes,
                "rate": statistics.median(r["rate"] for r in rs),
                "pass_seconds_per_step": {
                    p: statistics.median(r["pass_seconds_per_step"][p] for r in rs) for p in passes
                },
            }
        )
    ref = results[0]["rate"]
    for r in results:
        r["ratio"] = r["rate"] / ref

    n = runs[variants[0][0]][0]["n_fluid"]
    print(
        f"scene {args.scene}: {n} fluid particles, {args.steps} steps x {args.rounds} rounds (interleaved) "
        f"from the state after {args.warmup} steps, threads {args.threads or 'OMP_NUM_THREADS'}"
    )
    print(f"{'variant':<24}{'passes':>7}{'M fluid-particle-steps/s':>27}{'ratio':>8}")
    for r in results:
        print(f"{r['variant']:<24}{len(r['passes']):>7}{r['rate'] / 1e6:>27.3f}{r['ratio']:>8.2f}")
    names = []
    for r in results:
        names += [p for p in r["passes"] if p not in names]
    print("\nmicroseconds per step in each pass (median over rounds; - : the pass does not run)")
    width = max(map(len, names)) + 2
    print(f"{'pass':<{width}}" + "".join(f"{r['variant']:>24}" for r in results))
    for p in names:
        cells = [
            f"{1e6 * r['pass_seconds_per_step'][p]:>24.1f}" if p in r["pass_seconds_per_step"] else f"{'-':>24}"
            for r in results
        ]
        print(f"{p:<{width}}" + "".join(cells))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                {
                    "scene": args.scene,
                    "n_fluid": n,
                    "steps": args.steps,
                    "rounds": args.rounds,
                    "warmup": args.warmup,
                    "results": results,
                },
                f,
                indent=2,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
