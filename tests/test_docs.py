"""The documentation stays short and free of measurement history: figures live in docs/ beside their
commands, without the commit they were measured at or the day."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# A commit hash (abbreviated or full): 7 to 40 hex digits with at least one digit and one letter,
# so that plain numbers and words such as "defaced" do not count.
COMMIT = re.compile(r"\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")
DATE = re.compile(r"\b(19|20)\d\d-(0[1-9]|1[0-2])-(0[1-9]|[12]\d|3[01])\b")


def test_the_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 180, f"README.md has {len(lines)} lines; measurements belong in docs/"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_no_commit_hashes_dates_or_stops(page):
    text = page.read_text()
    found = [m.group(0) for m in COMMIT.finditer(text)] + [m.group(0) for m in DATE.finditer(text)]
    found += re.findall(r"this stop", text, flags=re.I)
    assert not found, f"{page.name}: {found}"


def test_the_readme_opens_with_the_set_up_and_run_command():
    first = re.findall(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)[0].strip()
    assert first == "python3 -m venv .venv && . .venv/bin/activate && pip install . && sphpy run dam-break --video"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_reach_files(page):
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
        assert (page.parent / target).exists(), f"{page.name}: link to {target}"


def test_the_patterns_catch_what_they_are_for():
    assert COMMIT.search("main at 9ac9ad5") and COMMIT.search("sphpy._core 959d30bc47fa")
    assert not COMMIT.search("1000000 particles, 1.372e8 Pa, defaced")
    assert DATE.search("measured on 2026-12-16") and not DATE.search("t = 0.02-0.3 s")
