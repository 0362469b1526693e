"""The figures notebook 04 and `make report` write into figures/ are real files.

nbval never compares images, so this checks them by size and content. The files are
committed; nbval's run of notebook 04 rewrites them with the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from turtlesim2d.report import FIGURE_NAMES

FIGURES = Path(__file__).resolve().parents[1] / "figures"


@pytest.mark.parametrize("stem", FIGURE_NAMES)
def test_each_report_figure_is_a_real_png_and_pdf(stem):
    png, pdf = FIGURES / f"{stem}.png", FIGURES / f"{stem}.pdf"
    assert png.stat().st_size > 20_000
    with Image.open(png) as im:
        im.verify()
    with Image.open(png) as im:
        assert im.width >= 600 and im.height >= 500
        assert len(im.convert("RGB").getcolors(maxcolors=1 << 20)) > 50
    data = pdf.read_bytes()
    assert data[:5] == b"%PDF-" and data.rstrip().endswith(b"%%EOF")
    assert len(data) > 8_000


def test_metrics_and_animation_exist():
    table = (FIGURES / "metrics.md").read_text(encoding="utf-8")
    assert table.startswith("| Kp | Kd |") and table.count("\n") >= 3
    assert (FIGURES / "metrics.csv").read_text(encoding="utf-8").startswith("profile,kp,kd")
    with Image.open(FIGURES / "square.gif") as im:
        assert im.format == "GIF" and im.n_frames > 10
