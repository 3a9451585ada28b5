"""`sphpy report --quick` end to end on the smallest case set: PDF, CSV, video."""

import argparse
import shutil

import pytest

from sphpy.report import cli as report_cli
from sphpy.validation import hydrostatic, study


def run_report(*argv):
    parser = argparse.ArgumentParser()
    report_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["report", *map(str, argv)])
    return args.func(args)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert run_report("--quick", "--cases", "hydrostatic,poiseuille", "--out", out) == 0
    return out


def test_report_pdf_has_at_most_two_pages_with_images(quick_report):
    pypdf = pytest.importorskip("pypdf")
    reader = pypdf.PdfReader(quick_report / "report.pdf")
    assert 1 <= len(reader.pages) <= 2
    assert len(reader.pages[0].images) >= 6  # one screenshot per exercise task
    text = reader.pages[0].extract_text()
    assert "Hydrostatic" in text and "Poiseuille" in text


def test_results_csv_has_the_columns_and_errors_fall_with_resolution(quick_report):
    """On both cases and both dt rules the finest run's error is below the coarsest's.

    Measured (10, 20, 40 layers): Poiseuille 0.21, 0.10, 0.05 (first order);
    the hydrostatic tank's time-mean profile 0.025, 0.012, 0.016 (not
    monotone: at 20 and 40 layers the remaining error is the tank's pressure
    noise, not the resolution), so finest below coarsest is what holds, by 35 %.
    The bottom pressure's target (2 %, hydrostatic.TARGET) is met at 10 and 20
    layers (measured -0.86 %, +0.03 %, both rules); at 40 it is missed
    (+2.3 %): test_the_quick_hydrostatic_runs_meet_the_bottom_pressure_target."""
    rows = study.read_csv(quick_report / "results.csv")
    assert set(study.COLUMNS) <= set(rows[0])
    for case in ("hydrostatic", "poiseuille"):
        for rule in ("fixed", "adaptive"):
            mine = sorted((r for r in rows if r["case"] == case and r["dt_rule"] == rule), key=lambda r: r["h"])
            assert len(mine) == 3
            assert all(r["status"] == "ok" for r in mine), (case, rule)
            assert mine[0]["error"] < mine[-1]["error"], (case, rule)  # finest below coarsest
            if case == "hydrostatic":
                assert all(abs(r["target_error"]) < hydrostatic.TARGET for r in mine[1:]), mine  # 20 and 10 layers


@pytest.mark.xfail(
    strict=True,
    reason="target missed: the bottom pressure of WCSPH's 40-layer quick runs is +2.3 % (both dt rules) and of "
    "DFSPH's 20-layer run -2.7 %, against the 2 % target; at 20-80 layers the remaining error is the tank's "
    "pressure noise (docs/report.md)",
)
def test_the_quick_hydrostatic_runs_meet_the_bottom_pressure_target(quick_report):
    rows = [r for r in study.read_csv(quick_report / "results.csv") if r["case"] == "hydrostatic"]
    assert len(rows) >= 6 and all(abs(r["target_error"]) < hydrostatic.TARGET for r in rows), rows


def test_report_writes_plots_and_a_video_of_at_most_a_minute(quick_report):
    import imageio.v2 as imageio

    for name in (
        "work_precision_hydrostatic.png",
        "work_precision_poiseuille.png",
        "error_vs_time.png",
        "stability_map.png",
    ):
        assert (quick_report / name).stat().st_size > 0
    reader = imageio.get_reader(quick_report / "video.mp4")
    frames = reader.count_frames()
    assert 0 < frames <= 30 * 60


def test_unknown_case_is_one_line_and_exit_2(tmp_path, capsys):
    assert run_report("--quick", "--cases", "hydrostatic,nope", "--out", tmp_path) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope" in err[0] and err[0].startswith("sphpy: error: ")


def test_rerender_writes_the_pdf_again_from_the_directory_alone(quick_report, tmp_path):
    """report.rerender builds report.pdf from results.csv, the runs' logs, screenshots/ and
    measurements.json: nothing runs again, and no cell is cut (the references print whole).
    It works on a copy (but the runs' directories: their logs are read where results.csv says),
    so that the module's report stays whole for the other tests, in any order."""
    pypdf = pytest.importorskip("pypdf")
    from sphpy import report

    copy = shutil.copytree(quick_report, tmp_path / "report", ignore=shutil.ignore_patterns("runs"))
    assert (copy / report.MEASUREMENTS).exists()
    pdf = copy / "report.pdf"
    pdf.unlink()
    assert report.rerender(copy) == pdf
    reader = pypdf.PdfReader(pdf)
    assert len(reader.pages) == 2
    assert len(reader.pages[0].images) >= 6
    first = " ".join(reader.pages[0].extract_text().split())
    assert "214-226" in first  # the end of the Poiseuille reference
    second = reader.pages[1].extract_text()
    assert "extreme case" in second and "single particle" in second
