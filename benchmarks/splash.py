"""SPlisHSPlasH (pysplishsplash 2.19) on benchmarks/peers.py's dam break: its scene, a timed run, its install.

peers.py documents the settings (the closest equivalent of sphpy's WCSPH,
and its own DFSPH with the bounds of the 2D dam break it ships). Each run
happens in a child process of peers.py and prints one RESULT line.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

from common import DT, DX, MAX_WALL, SAMPLE, STIFFNESS, rss_bytes, run_row, square_side

SPLASH_DT_NOW = float(os.environ.get("SPHPY_PEERS_SPLASH_DT", "2.0408e-4"))  # set by peers.py --splash-dt


def scene(n: int, method: int, data: str) -> dict:
    side, r = square_side(n), DX / 2
    width, height = 3 * side + 1, 2 * side + 1
    config = {
        "pause": False,
        "sim2D": True,
        "particleRadius": r,
        "simulationMethod": method,
        "gravitation": [0, -9.8, 0],
        "kernel": 0,
        "gradKernel": 0,  # 0 in 2D: cubic spline 2D
        "boundaryHandlingMethod": 0,
        "enableZSort": True,
        "stopAt": 1e9,
        "enablePartioExport": False,
        "enableVTKExport": False,
        "numberOfStepsPerRenderUpdate": 1,
    }
    if method == 0:  # WCSPH: the course's stiffness, exponent and fixed dt
        config.update(timeStepSize=SPLASH_DT_NOW, cflMethod=0, stiffness=STIFFNESS, exponent=7)
    else:  # DFSPH: its own CFL step
        config.update(
            timeStepSize=DT,
            cflMethod=1,
            cflFactor=1.0,
            cflMaxTimeStepSize=0.005,
            DFSPH={
                "minIterations": 2,
                "maxIterations": 100,
                "maxError": 0.1,
                "maxIterationsV": 100,
                "maxErrorV": 0.1,
                "enableDivergenceSolver": True,
            },
        )
    return {
        "Configuration": config,
        "Materials": [
            {
                "id": "Fluid",
                "density0": 1000,
                "viscosityMethod": 1,
                "Standard viscosity": {"viscosity": 0.08},
                "stiffness": STIFFNESS,
                "exponent": 7,
            }
        ],
        "RigidBodies": [
            {
                "geometryFile": os.path.join(data, "models", "UnitBox.obj"),
                "translation": [width / 2, height / 2, 0],
                "scale": [width, height, 1],
                "isDynamic": False,
                "isWall": True,
                "mapInvert": True,
                "mapThickness": 0.0,
                "mapResolution": [20, 20, 20],
            }
        ],
        # a block's particles sit at start + 2 r (k + 1), k < (end - start) / 2r - 1: sphpy's lattice,
        # 0.25 + (k + 1/2) dx, k < side / dx
        "FluidBlocks": [{"denseMode": 0, "start": [0.0, 0.0, -1], "end": [side + DX + 0.01, side + DX + 0.01, 1]}],
    }


def _data_dir() -> str:
    """The wheel installs its scenes and models under <prefix>/bin/data, beside lib/pythonX.Y/site-packages."""
    import importlib.util

    site = os.path.dirname(importlib.util.find_spec("pysplishsplash").origin)
    for prefix in (os.path.join(site, "..", "..", ".."), sys.prefix):
        data = os.path.normpath(os.path.join(prefix, "bin", "data"))
        if os.path.isdir(data):
            return data
    raise FileNotFoundError("pysplishsplash's data folder (bin/data) not found")


def run(n: int, steps: int, method: int, until: float = 0.0) -> dict:
    import numpy as np

    base = rss_bytes()
    import pysplishsplash as sph
    import pysplishsplash.Exec as Exec

    tmp = tempfile.mkdtemp(prefix="sphpy-peers-")
    scene = os.path.join(tmp, "scene.json")
    with open(scene, "w") as fh:
        json.dump(scene(n, method, _data_dir()), fh)
    sim_base = Exec.SimulatorBase()
    sim_base.init(sceneFile=scene, useGui=False, initialPause=False, stopAt=1e9, outputDir=tmp)
    sim_base.initSimulation()
    sim = sph.Simulation.getCurrent()
    fm = sim.getFluidModel(0)
    tm = sph.TimeManager.getCurrent()
    warm = 5
    state = {"i": 0}
    if until:
        run = {"wall": 0.0, "steps": 0, "worst": -1.0, "worst99": -1.0}

        def on_step_until():
            state["i"] += 1
            if state["i"] == warm:
                run["t_start"], run["t0"] = tm.getTime(), time.perf_counter()
            elif state["i"] > warm and (state["i"] - warm) % SAMPLE == 0:
                run["wall"] += time.perf_counter() - run["t0"]
                run["steps"] += SAMPLE
                nf = fm.numActiveParticles()
                rho = np.asarray(fm.getFieldBuffer("density"))[:nf]
                run["worst"] = max(run["worst"], float(rho.max()) / fm.getDensity0() - 1.0)
                run["worst99"] = max(run["worst99"], float(np.percentile(rho, 99)) / fm.getDensity0() - 1.0)
                if tm.getTime() >= until or run["wall"] >= MAX_WALL:
                    simulated, done = tm.getTime() - run["t_start"], tm.getTime() >= until
                    row = run_row(nf, simulated, run["wall"], run["steps"], run["worst"], run["worst99"], done)
                    print("RESULT " + json.dumps(row), flush=True)
                    os._exit(0)
                run["t0"] = time.perf_counter()

        sim_base.setTimeStepCB(on_step_until)
        sim_base.runSimulation()
        raise RuntimeError("SPlisHSPlasH stopped before the run ended")

    def on_step():  # boundary set-up happens inside runSimulation(): count and time steps here
        state["i"] += 1
        if state["i"] == warm:
            state["t0"], state["s0"] = time.perf_counter(), tm.getTime()
        elif state["i"] == warm + steps:
            wall = time.perf_counter() - state["t0"]
            nf = fm.numActiveParticles()
            rho = np.asarray(fm.getFieldBuffer("density"))[:nf]
            neighbours = np.mean(
                [
                    sum(sim.numberOfNeighbors(0, q, j) for q in range(sim.numberOfPointSets()))
                    for j in range(0, nf, max(1, nf // 2000))
                ]
            )
            xy = np.array([fm.getPosition(j)[:2] for j in range(0, nf, max(1, nf // 50))])
            row = {
                "n_fluid": nf,
                "rate": nf * steps / wall,
                "sim_per_wall": (tm.getTime() - state["s0"]) / wall,
                "dt": tm.getTimeStepSize(),
                "compression": float(rho.max() / fm.getDensity0() - 1.0),
                "compression_p99": float(np.percentile(rho, 99) / fm.getDensity0() - 1.0),
                "lo": xy.min(0).tolist(),
                "neighbours": float(neighbours),
                "bytes_per_particle": (rss_bytes() - base) / nf,
            }
            print("RESULT " + json.dumps(row), flush=True)
            os._exit(0)  # ends the run (its stop time is far away)

    sim_base.setTimeStepCB(on_step)
    sim_base.runSimulation()
    raise RuntimeError("SPlisHSPlasH stopped before the timed steps ended")


def status() -> str:
    """'ok', 'absent', or 'crashes' (the libGL clash; --fix-gl)."""
    proc = subprocess.run([sys.executable, "-c", "import pysplishsplash.Exec"], capture_output=True, text=True)
    if proc.returncode == 0:
        return "ok"
    return "absent" if "ModuleNotFoundError" in proc.stderr else "crashes"


def fix_gl() -> None:
    import importlib.util

    spec = importlib.util.find_spec("pysplishsplash")
    if spec is None or spec.origin is None:
        sys.exit("pysplishsplash is not installed: pip install '.[bench]'")
    libs = os.path.join(os.path.dirname(spec.origin), "pysplishsplash.libs")
    system = "/usr/lib/x86_64-linux-gnu"
    for name in os.listdir(libs):
        for stem in ("libGLdispatch", "libGLX", "libOpenGL"):
            if name.startswith(stem + "-"):
                target = os.path.join(system, stem + ".so.0")
                if not os.path.exists(target):
                    sys.exit(f"{target} missing: apt-get install libgl1 libglx0 libopengl0")
                path = os.path.join(libs, name)
                os.remove(path)
                os.symlink(target, path)
                print(f"{path} -> {target}")
