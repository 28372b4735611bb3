"""Report plots (report.py): with many planners the legend goes beside the curves, in a wider figure, and the
line style tells apart the series past matplotlib's ten colours."""

from __future__ import annotations

import struct
from pathlib import Path

from vistamp_ros.benchmark.report import plot_amortized, plot_success_vs_budget, read_records

ABLATION_RUN = Path(__file__).resolve().parents[2] / "docs" / "results" / "ablations6464" / "trials.jsonl"


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_many_planners_get_a_wider_figure_than_a_few(tmp_path):
    records = read_records(ABLATION_RUN)  # 21 planners, 12 of them roadmap planners
    few = [r for r in records if r["planner"] in ("fov_prm", "fov_rrt", "fov_rrt_connect")]
    assert len({r["planner"] for r in records}) == 21
    for plot in (plot_success_vs_budget, plot_amortized):
        plot(records, tmp_path / "many.png")
        plot(few, tmp_path / "few.png")
        (w_many, h_many), (w_few, h_few) = _png_size(tmp_path / "many.png"), _png_size(tmp_path / "few.png")
        assert w_many > 1.4 * w_few and h_many >= h_few, plot.__name__
