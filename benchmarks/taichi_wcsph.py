"""The Taichi baseline of issue #8: a plain WCSPH in Taichi 1.7 on its CPU backend.

    python benchmarks/taichi_wcsph.py --n 20000 --steps 200      # fluid-particle-steps per second
    python benchmarks/peers.py --engines sphpy taichi-wcsph      # side by side with sphpy

"Straightforward", as the issue's reference run was: the course's formulas
and parameters (cubic spline, h = dx = 0.5 m, support 2h, Tait with
gamma = 7 and peers.py's stiffness k = rho0 c0^2 / 7, c0 = 980 m/s,
negative pressure clamped at 0, eq. 5's viscosity with nu = 0.08,
symplectic Euler at dt = 5e-4 s, the push-back walls of resolveCollision),
on the same square column in the same tank as benchmarks/peers.py's sphpy
run. Neighbours are found through a uniform grid of 2h cells rebuilt every
step with atomic counters (at most MAX_PER_CELL particles a cell); the
particles are never reordered, which is what makes such a code slow down
once the flow has mixed. Each loop over particles is one Taichi kernel,
parallel over the CPU threads (`cpu_max_num_threads`, from OMP_NUM_THREADS
when peers.py runs it). Written for this benchmark, not taken from a
project: a baseline, not a peer's tuned code.

pip install taichi==1.7.4 (an optional extra, `pip install ".[bench]"`);
without it peers.py skips this engine with a note.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np
from common import DT, DX, STIFFNESS, column, rss_bytes, square_side

H = DX
RHO0 = 1000.0
MASS = RHO0 * DX * DX
NU = 0.08
G = -9.8
MAX_PER_CELL = 48  # rest density puts 4 in a 2h cell


def run(n: int, steps: int, threads: int, until: float = 0.0, sample: int = 20) -> dict:
    """Time `steps` steps after 5 warm-up steps (or step to t = until, max compression every `sample` steps)."""
    base = rss_bytes()
    import taichi as ti

    ti.init(arch=ti.cpu, cpu_max_num_threads=threads, default_fp=ti.f32, offline_cache=True, log_level=ti.WARN)
    pos0, (_, (width, height)) = column(square_side(n))  # peers.py's column
    step, x, v, rho, dropped = _solver(ti, len(pos0), width, height)
    x.from_numpy(pos0)
    v.fill(0)
    step(5)  # compiles the kernels
    ti.sync()
    if until:
        return _run_until(ti, step, rho, dropped, len(pos0), until, sample)
    return _timed(ti, step, rho, dropped, len(pos0), steps, base)


def _cubic_spline(ti):
    """The 2D cubic spline W(r) and dW/dr (support 2h, 10 / (7 pi h^2)) as Taichi functions."""
    sigma = 10.0 / (7.0 * math.pi * H * H)

    @ti.func
    def w(r):
        q = r / H
        res = 0.0
        if q < 1.0:
            res = sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        elif q < 2.0:
            res = sigma * 0.25 * (2.0 - q) ** 3
        return res

    @ti.func
    def dw(r):
        q = r / H
        res = 0.0
        if q < 1.0:
            res = sigma / H * (-3.0 * q + 2.25 * q * q)
        elif q < 2.0:
            res = -sigma / H * 0.75 * (2.0 - q) ** 2
        return res

    return w, dw


def _solver(ti, count: int, width: float, height: float):
    """The fields and kernels of one WCSPH step: (step(k), x, v, rho, dropped)."""
    cell = 2 * H
    nx, ny = int(math.ceil(width / cell)), int(math.ceil(height / cell))
    lo, hi_x, hi_y = 0.5 * H, width - 0.5 * H, height - 0.5 * H  # sphpy's wall positions
    x = ti.Vector.field(2, ti.f32, count)
    v = ti.Vector.field(2, ti.f32, count)
    a = ti.Vector.field(2, ti.f32, count)
    rho = ti.field(ti.f32, count)
    p_over_rho2 = ti.field(ti.f32, count)
    cell_count = ti.field(ti.i32, (nx, ny))
    cell_items = ti.field(ti.i32, (nx, ny, MAX_PER_CELL))
    dropped = ti.field(ti.i32, ())
    w, dw = _cubic_spline(ti)

    @ti.kernel
    def build_grid():
        for i, j in cell_count:
            cell_count[i, j] = 0
        for p in x:
            c = ti.min(ti.max(ti.cast(x[p] / cell, ti.i32), 0), ti.Vector([nx - 1, ny - 1]))
            k = ti.atomic_add(cell_count[c], 1)
            if k < MAX_PER_CELL:
                cell_items[c[0], c[1], k] = p
            else:
                ti.atomic_add(dropped[None], 1)

    @ti.kernel
    def density_pressure():
        for p in x:
            c = ti.cast(x[p] / cell, ti.i32)
            s = 0.0
            for di, dj in ti.static(ti.ndrange((-1, 2), (-1, 2))):
                ci, cj = c[0] + di, c[1] + dj
                if 0 <= ci < nx and 0 <= cj < ny:
                    for k in range(ti.min(cell_count[ci, cj], MAX_PER_CELL)):
                        q = cell_items[ci, cj, k]
                        r = (x[p] - x[q]).norm()
                        if r < 2 * H:
                            s += w(r)
            d = MASS * s
            rho[p] = d
            pr = ti.max(STIFFNESS * ((d / RHO0) ** 7 - 1.0), 0.0)
            p_over_rho2[p] = pr / (d * d)

    @ti.kernel
    def forces():
        for p in x:
            c = ti.cast(x[p] / cell, ti.i32)
            acc = ti.Vector([0.0, G])
            for di, dj in ti.static(ti.ndrange((-1, 2), (-1, 2))):
                ci, cj = c[0] + di, c[1] + dj
                if 0 <= ci < nx and 0 <= cj < ny:
                    for k in range(ti.min(cell_count[ci, cj], MAX_PER_CELL)):
                        q = cell_items[ci, cj, k]
                        xij = x[p] - x[q]
                        r = xij.norm()
                        if 0.0 < r < 2 * H:
                            f = dw(r)
                            acc -= MASS * (p_over_rho2[p] + p_over_rho2[q]) * f / r * xij
                            acc += 2 * NU * MASS / rho[q] * (v[p] - v[q]) * (f * r) / (r * r + 0.01 * H * H)
            a[p] = acc

    @ti.kernel
    def integrate():
        for p in x:
            vp = v[p] + DT * a[p]
            xp = x[p] + DT * vp
            xc = ti.Vector([ti.min(ti.max(xp[0], lo), hi_x), ti.min(ti.max(xp[1], lo), hi_y)])
            if xc[0] != xp[0] or xc[1] != xp[1]:  # the course's push-back: velocity = displacement / dt
                vp = (xc - xp) / DT
            x[p] = xc
            v[p] = vp

    def step(k: int):
        for _ in range(k):
            build_grid()
            density_pressure()
            forces()
            integrate()

    return step, x, v, rho, dropped


def _run_until(ti, step, rho, dropped, count: int, until: float, sample: int) -> dict:
    """Step from t = 5 dt to `until`, the compression sampled every `sample` steps, untimed."""
    t, wall, done, worst, worst99 = 5 * DT, 0.0, 0, -1.0, -1.0
    while t < until:
        t0 = time.perf_counter()
        step(sample)
        ti.sync()
        wall += time.perf_counter() - t0
        done += sample
        t += sample * DT
        d = rho.to_numpy()
        worst = max(worst, float(d.max()) / RHO0 - 1.0)
        worst99 = max(worst99, float(np.percentile(d, 99)) / RHO0 - 1.0)
    return {
        "n_fluid": count,
        "simulated": done * DT,
        "wall": wall,
        "steps": done,
        "dt": DT,
        "sim_per_wall": done * DT / wall,
        "rate": count * done / wall,
        "compression": worst,
        "compression_p99": worst99,
        "dropped": int(dropped[None]),
        "complete": True,
    }


def _timed(ti, step, rho, dropped, count: int, steps: int, base: int) -> dict:
    t0 = time.perf_counter()
    step(steps)
    ti.sync()
    wall = time.perf_counter() - t0
    d = rho.to_numpy()
    return {
        "n_fluid": count,
        "rate": count * steps / wall,
        "sim_per_wall": steps * DT / wall,
        "dt": DT,
        "compression": float(d.max() / RHO0 - 1.0),
        "compression_p99": float(np.percentile(d, 99) / RHO0 - 1.0),
        "bytes_per_particle": (rss_bytes() - base) / count,
        "dropped": int(dropped[None]),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--threads", type=int, default=int(os.environ.get("OMP_NUM_THREADS", "1")))
    args = ap.parse_args(argv)
    print(json.dumps(run(args.n, args.steps, args.threads)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
