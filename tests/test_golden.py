"""The refactored core reproduces the numbers of the core before it, bit for bit.

tests/golden/states.npz holds, for each scene below, the state after a fixed
number of steps on one thread (positions, velocities, densities, in particle
order), written by the build before the core was split by responsibility.
Any change of arithmetic order shows here as a mismatch; a change meant to
alter the numbers must regenerate the file (`python tests/test_golden.py`)
and say why in its commit.
"""

from pathlib import Path

import numpy as np
import pytest

import sphpy

GOLDEN = Path(__file__).parent / "golden" / "states.npz"

#: name: (built-in scene, overrides, steps). Steps cover several re-sorts
#: (sort_every = 25) and, for the bodies, their first contacts with the water.
CASES = {
    "course": ("course", [], 500),
    "dam-break": ("dam-break", [], 1000),
    "obstacle": ("obstacle", [], 1000),
    "floating": ("floating", [], 1000),
    "stirrer": ("stirrer", [], 500),
    "dam-break-dfsph": ("dam-break", ["solver=dfsph", "dt=0.001"], 200),
    "floating-dfsph": ("floating", ["solver=dfsph"], 200),
    "hydrostatic-adaptive": ("hydrostatic", ["dt=adaptive"], 300),
    "dam-break-3d": ("dam-break-3d", [], 100),
}
FIELDS = ("positions", "velocities", "densities")


def final_state(name: str) -> dict[str, np.ndarray]:
    scene, overrides, steps = CASES[name]
    sim = sphpy.load_scene(scene, overrides).build(threads=1)
    sim.step(steps)
    return {f: sim.by_id(getattr(sim, f)) for f in FIELDS}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_core_reproduces_the_stored_state_bit_for_bit(name):
    stored = np.load(GOLDEN)
    state = final_state(name)
    for f in FIELDS:
        want = stored[f"{name}.{f}"]
        got = state[f]
        assert got.shape == want.shape, f"{name}.{f}: shape {got.shape} against {want.shape}"
        diff = np.abs(got.astype(np.float64) - want.astype(np.float64))
        assert np.array_equal(got, want), (
            f"{name}.{f}: {np.count_nonzero(got != want)} of {got.size} values differ, largest by {diff.max():.3g}"
        )


if __name__ == "__main__":  # regenerate (only for a change meant to alter the numbers)
    GOLDEN.parent.mkdir(exist_ok=True)
    arrays = {f"{n}.{f}": a for n in CASES for f, a in final_state(n).items()}
    np.savez_compressed(GOLDEN, **arrays)
    print(f"wrote {GOLDEN} ({GOLDEN.stat().st_size} bytes)")
