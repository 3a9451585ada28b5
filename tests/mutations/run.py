"""The mutation check: does the default test run fail for each deliberate fault?

    python tests/mutations/run.py                      # every fault of faults.toml
    python tests/mutations/run.py --only pressure-sign,checkpoint-velocities-lost
    python tests/mutations/run.py --list               # the faults, and whether each snippet is found
    python tests/mutations/run.py --without-golden     # which physics test catches it, golden aside

Copies the repository's files (git's tracked and untracked-but-not-ignored
ones) to --work (default build/mutations/tree), then for each fault of
tests/mutations/faults.toml in turn: replaces the one occurrence of its
`old` text in its `file` with `new`, rebuilds sphpy._core in the copy when
the file is C++ (cmake and ninja in --work's build directory, incremental
from one fault to the next), runs the default test run there (`pytest -x`,
PYTHONPATH at the copy), records the first failing test, and restores the
file. Python faults run against the module already built in the source
tree (sphpy/_core*.so), or a clean build of the copy when there is none. A
snippet not found, or found more than once, is reported as an error for
that fault (the faults name today's files and lines; update faults.toml
when the code moves). Prints a Markdown table (docs/testing.md keeps one)
and writes results.json and each run's output (<id>.log) beside the copy.
Not collected by pytest.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
FAULTS = Path(__file__).with_name("faults.toml")
CPP_SUFFIXES = (".hpp", ".cpp", ".h", ".txt", ".cmake")


def load_faults(path: Path = FAULTS) -> list[dict]:
    faults = tomllib.loads(path.read_text())["fault"]
    for f in faults:
        missing = {"id", "file", "old", "new", "breaks"} - set(f)
        if missing:
            raise SystemExit(f"{path}: fault {f.get('id', '?')}: missing {sorted(missing)}")
    return faults


def snippet_problem(tree: Path, fault: dict) -> str | None:
    """Why the fault cannot be applied in `tree`, or None."""
    path = tree / fault["file"]
    if not path.is_file():
        return f"{fault['file']}: no such file"
    count = path.read_text().count(fault["old"])
    if count != 1:
        return f"{fault['file']}: the snippet occurs {count} times (expected once): {fault['old'].strip()!r}"
    return None


def copy_tree(work: Path) -> None:
    """The repository's files (tracked, and untracked but not ignored) into work, replacing what was there."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    if work.exists():
        shutil.rmtree(work)
    for name in filter(None, listed):
        src = ROOT / os.fsdecode(name)
        if src.is_file():
            dst = work / os.fsdecode(name)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(src, dst)  # new mtimes: a build left by an earlier fault is rebuilt, not reused


def build_module(tree: Path, build: Path, pybind11_dir: str, jobs: int) -> float:
    """Build sphpy._core from tree's sources (incremental in build) and put it in tree/sphpy; seconds taken."""
    start = time.monotonic()
    configure = [
        "cmake", "-S", str(tree), "-B", str(build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
        "-DSPHPY_PYTHON=ON", "-DBUILD_TESTING=OFF", f"-Dpybind11_DIR={pybind11_dir}",
        f"-DPython_EXECUTABLE={sys.executable}",
    ]  # fmt: skip
    if not (build / "CMakeCache.txt").exists():
        subprocess.run(configure, check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "-j", str(jobs), "--target", "_core"], check=True)
    (module,) = build.glob("_core*.so")
    for old in (tree / "sphpy").glob("_core*.so"):
        old.unlink()
    shutil.copy2(module, tree / "sphpy" / module.name)
    return time.monotonic() - start


def first_failure(output: str) -> str:
    """The first FAILED or ERROR test of pytest's short summary, or "" when none failed."""
    m = re.search(r"^(?:FAILED|ERROR) (\S+)", output, flags=re.M)
    return m.group(1) if m else ""


def run_tests(tree: Path, extra: list[str], timeout: float, log: Path) -> tuple[str, str, float]:
    """pytest -x in tree, its output written to log: (first failing test or "", the summary line, seconds)."""
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_WAIT_POLICY="passive")
    env.pop("CI", None)  # the CI-only checks (Xvfb, OpenMP) are not what a fault is caught by
    start = time.monotonic()
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *extra],
            cwd=tree,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        output = proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as err:
        output = (err.stdout or b"").decode() if isinstance(err.stdout, bytes) else (err.stdout or "")
        log.write_text(output)
        return first_failure(output) or "(timed out, none failed yet)", "timeout", time.monotonic() - start
    log.write_text(output)
    lines = [line for line in output.strip().splitlines() if line.strip()]
    return first_failure(output), (lines[-1] if lines else ""), time.monotonic() - start


def main(argv=None) -> int:
    # started as a shell's background job, SIGINT is ignored, and the test runs would inherit that
    # (tests/test_cli_options.py interrupts a run)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated fault ids (default: all)")
    ap.add_argument("--list", action="store_true", help="list the faults and check their snippets; run nothing")
    ap.add_argument("--work", type=Path, default=ROOT / "build" / "mutations", help="where the copy and build go")
    ap.add_argument("--without-golden", action="store_true", help="ignore tests/test_golden.py in the runs")
    ap.add_argument("--pybind11-dir", default=os.environ.get("pybind11_DIR", ""), help="pybind11's CMake directory")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=3600, help="seconds for one test run")
    args = ap.parse_args(argv)

    faults = load_faults()
    if args.only:
        wanted = args.only.split(",")
        unknown = set(wanted) - {f["id"] for f in faults}
        if unknown:
            raise SystemExit(f"unknown fault ids: {sorted(unknown)}")
        faults = [f for f in faults if f["id"] in wanted]
    if args.list:
        for f in faults:
            print(f"{f['id']:28} {f['file']:28} {snippet_problem(ROOT, f) or 'found'}")
        return 0

    tree, build = args.work / "tree", args.work / "build"
    copy_tree(tree)
    cpp = [f for f in faults if f["file"].endswith(CPP_SUFFIXES)]
    clean = sorted((ROOT / "sphpy").glob("_core*.so"))
    if (cpp or not clean) and not args.pybind11_dir:
        try:
            args.pybind11_dir = subprocess.run(
                [sys.executable, "-m", "pybind11", "--cmakedir"], capture_output=True, text=True, check=True
            ).stdout.strip()
        except (subprocess.CalledProcessError, FileNotFoundError):
            raise SystemExit("C++ faults need pybind11: pip install pybind11, or give --pybind11-dir") from None
    extra = ["--ignore=tests/test_golden.py"] if args.without_golden else []
    results = []
    for f in faults:
        problem = snippet_problem(tree, f)
        row = {"id": f["id"], "file": f["file"], "breaks": f["breaks"]}
        if problem:
            row.update(status="error", why=problem)
            results.append(row)
            print(f"{f['id']}: ERROR {problem}", flush=True)
            continue
        path = tree / f["file"]
        original = path.read_text()
        path.write_text(original.replace(f["old"], f["new"]))
        try:
            if f in cpp:
                row["build_s"] = round(build_module(tree, build, args.pybind11_dir, args.jobs), 1)
            elif clean:
                for old in (tree / "sphpy").glob("_core*.so"):
                    old.unlink()
                shutil.copy2(clean[0], tree / "sphpy" / clean[0].name)
            else:
                build_module(tree, build, args.pybind11_dir, args.jobs)  # path is Python: a clean module
            failed, summary, seconds = run_tests(tree, extra, args.timeout, args.work / f"{f['id']}.log")
        except subprocess.CalledProcessError as err:
            failed, summary, seconds = "", f"build failed: {err}", 0.0
        finally:
            path.write_text(original)
        row.update(status="caught" if failed else "NOT CAUGHT", first_failure=failed, summary=summary)
        row["tests_s"] = round(seconds, 1)
        results.append(row)
        print(f"{f['id']}: {row['status']} by {failed or '-'} ({summary}; {seconds:.0f} s)", flush=True)

    (args.work / "results.json").write_text(json.dumps(results, indent=1))
    print("\n| fault | file | what it breaks | first failing test |\n|---|---|---|---|")
    for r in results:
        outcome = f"`{r['first_failure']}`" if r.get("first_failure") else f"**{r['status']}** {r.get('why', '')}"
        print(f"| {r['id']} | {r['file']} | {r['breaks']} | {outcome} |")
    return 0 if all(r["status"] == "caught" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
