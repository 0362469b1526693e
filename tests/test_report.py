"""Report figures, metrics, animation and the Typst PDF export."""

from __future__ import annotations

import base64
import csv
import io
import math
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import nbformat
import pytest
from nbconvert.exporters import MarkdownExporter, get_export_names, get_exporter
from PIL import Image

from turtlesim2d import report
from turtlesim2d.errors import InputError
from turtlesim2d.mission import run_mission


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    result = report.build_figures(out, animation=True)
    yield out, result
    plt.close("all")


def test_every_figure_is_written_as_png_and_pdf(built):
    out, result = built
    for stem in report.FIGURE_NAMES:
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        assert png.stat().st_size > 20_000, stem  # a real plot, not an empty canvas
        with Image.open(png) as im:
            assert im.width >= 600 and im.height >= 500
            # Not a blank image: many distinct colours.
            assert len(im.convert("RGB").getcolors(maxcolors=1 << 20)) > 50
        head = pdf.read_bytes()[:5]
        assert head == b"%PDF-"
        assert pdf.stat().st_size > 8_000
    assert {p.name for p in result["files"]} >= {"metrics.md", "metrics.csv", "square.gif"}


def test_saved_figures_are_reproducible(built, tmp_path):
    """No dates in the files: re-running the report leaves committed figures unchanged."""
    out, result = built
    report.save_figure(report.figure_trajectory(result["main"]), "again", tmp_path)
    for ext in ("png", "pdf"):
        again = (tmp_path / f"again.{ext}").read_bytes()
        assert again == (out / f"square_trajectory.{ext}").read_bytes(), ext


def test_animation_is_a_gif_of_the_drive(built):
    out, result = built
    with Image.open(out / "square.gif") as im:
        assert im.format == "GIF"
        # About mission_time / 1.5 s per frame at the default speed-up of 15 and 10 fps.
        expected = result["main"].mission_time / 1.5
        assert abs(im.n_frames - expected) <= 2
        im.seek(0)
        first = im.convert("RGB").tobytes()
        im.seek(im.n_frames - 1)
        last = im.convert("RGB").tobytes()
    assert first != last  # the robot moved


def test_metrics_table_rows_per_gain_set(built):
    out, result = built
    rows = result["metrics"]
    assert [(m.kp, m.kd) for m in rows] == list(report.GAIN_SETS)
    by_gain = {(m.kp, m.kd): m for m in rows}
    good = by_gain[(2.0, 0.5)]
    assert good.score == pytest.approx(60.0)
    assert all(e < 0.1 for e in good.vertex_errors)
    assert 30.0 < good.mission_time < 120.0
    assert good.path_deviation < 0.1
    # Kp + 2 Kd = 20 sits on the Jury boundary: under the Gazebo profile it loses the square.
    bad = by_gain[(12.0, 4.0)]
    assert bad.timed_out and bad.score < 20
    table = (out / "metrics.md").read_text(encoding="utf-8")
    assert table.count("\n") == 2 + len(rows)
    assert "240.0 ✗" in table and "60/60" in table
    with (out / "metrics.csv").open(encoding="utf-8") as fh:
        csv_rows = list(csv.DictReader(fh))
    assert len(csv_rows) == len(rows)
    assert float(csv_rows[1]["score"]) == pytest.approx(60.0)
    assert float(csv_rows[1]["vertex4_error_m"]) < 0.1


def test_overshoot_and_deviation_measure_the_path():
    gentle = run_mission(kp=2.0, kd=0.5)
    brisk = run_mission(kp=8.0, kd=2.0)
    # The Gazebo wheel ramp makes Kp = 8 swing far past the new heading at each corner.
    assert report.heading_overshoot(brisk) > math.radians(45)
    assert report.heading_overshoot(gentle) < math.radians(15)
    assert report.path_deviation(gentle) < report.path_deviation(brisk)


def test_empty_inputs_raise_input_error(tmp_path):
    with pytest.raises(InputError):
        report.metrics_markdown([])
    with pytest.raises(InputError):
        report.write_metrics_csv([], tmp_path / "x.csv")
    with pytest.raises(InputError):
        report.figure_gain_comparison([])
    with pytest.raises(InputError):
        report.run_gain_sets([(1.0,)])


# --------------------------------------------------------------------------------------------
# PDF through Typst
# --------------------------------------------------------------------------------------------


def _png_bytes() -> bytes:
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def _notebook() -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    md = nbformat.v4.new_markdown_cell(
        "# Heading loop\n\nThe plant is $P(z) = \\frac{T}{z-1}$ with heading φ and rate ω:\n\n"
        "$$\\varphi_{k+1} = \\varphi_k + T\\,\\omega_k$$\n"
    )
    hidden = nbformat.v4.new_code_cell("SECRET_CODE_LINE = 1", metadata={"tags": ["remove-input"]})
    hidden.outputs = [
        nbformat.v4.new_output(
            "display_data",
            data={"text/markdown": "| a | b |\n|---|---|\n| 1 | 2 |", "text/plain": "table"},
        ),
        nbformat.v4.new_output(
            "display_data",
            data={"image/png": base64.b64encode(_png_bytes()).decode(), "text/plain": "<Figure>"},
        ),
    ]
    gone = nbformat.v4.new_code_cell("GONE_CELL = 2", metadata={"tags": ["remove-cell"]})
    shown = nbformat.v4.new_code_cell("print('kept')")
    nb.cells = [md, hidden, gone, shown]
    return nb


def test_exporter_is_registered_for_nbconvert_and_jupyterlab():
    # JupyterLab's "Save and Export Notebook As" menu lists get_export_names().
    assert "typst_pdf" in get_export_names()
    assert get_exporter("typst_pdf") is report.TypstPDFExporter
    assert report.TypstPDFExporter().file_extension == ".pdf"


def test_markdown_step_honours_the_cell_tags():
    exporter = report.TypstPDFExporter()
    md, resources = MarkdownExporter(config=exporter.markdown_config()).from_notebook_node(
        _notebook()
    )
    assert "SECRET_CODE_LINE" not in md and "GONE_CELL" not in md
    assert "print('kept')" in md
    assert "| 1 | 2 |" in md  # the Markdown output, not its text/plain stand-in
    assert len(resources["outputs"]) == 1  # the PNG


def test_exporter_makes_a_pdf_with_math_fonts():
    pdf, resources = report.TypstPDFExporter().from_notebook_node(_notebook())
    assert pdf[:5] == b"%PDF-"
    fonts = set(re.findall(rb"/BaseFont\s*/[A-Z]+\+([A-Za-z-]+)", pdf))
    assert any(f.startswith(b"NewCMMath") for f in fonts), fonts  # the maths were typeset
    assert b"/Subtype /Image" in pdf or b"/Subtype/Image" in pdf  # the figure is embedded
    assert resources["output_extension"] == ".pdf"
    assert "outputs" not in resources


def test_export_pdf_finds_images_next_to_the_notebook(tmp_path):
    (tmp_path / "fig").mkdir()
    (tmp_path / "fig" / "plot.png").write_bytes(_png_bytes())
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("Figure:\n\n![a plot](fig/plot.png)\n")]
    path = tmp_path / "r.ipynb"
    nbformat.write(nb, path)
    out = report.export_pdf(path, tmp_path / "out" / "r.pdf")
    data = out.read_bytes()
    assert data[:5] == b"%PDF-"
    assert b"/Subtype /Image" in data or b"/Subtype/Image" in data


def test_export_pdf_of_a_missing_notebook_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        report.export_pdf(tmp_path / "nope.ipynb")


def test_bad_typst_input_is_an_input_error():
    # A raw Typst block that does not compile.
    with pytest.raises(InputError, match="Typst"):
        report.markdown_to_pdf("```{=typst}\n#let x = (\n```\n")


# -- captions keep with their tables and figures; table cells are not hyphenated ---------------
def test_captions_become_the_caption_of_what_precedes_them():
    md = ("| a | b |\n|--:|--:|\n| 1 | 2 |\n\n\n**Table 2.** Poles at [4, 4].\n\n"
          "![png](img001.png)\n\n**Figure 4.** The [Kp, Kd] plane.\n\n![png](img002.png)\n\n"
          "**Table 9.** not after a table\n")
    out = report._attach_captions(md)
    assert "| 1 | 2 |\n\nTable: **Table 2.** Poles at [4, 4]." in out
    assert "![**Figure 4.** The \\[Kp, Kd\\] plane.](img001.png)" in out
    assert "![](img002.png)" in out  # no caption: no figure, and no "png" caption either
    assert "\n\n**Table 9.** not after a table" in out


def test_a_caption_never_lands_on_the_page_after_its_table():
    from pypdf import PdfReader

    filler = "\n\n".join(f"Paragraph {k}: " + "words " * 60 for k in range(9))
    rows = "\n".join(f"| {k} | row{k} | {k * k} |" for k in range(12))
    md = (f"{filler}\n\n| n | name | over-the-top overshoot (°) |\n|--:|:--|--:|\n{rows}\n\n"
          "**Table 2.** The caption of the table above.\n")
    reader = PdfReader(io.BytesIO(report.markdown_to_pdf(md)))
    pages = [p.extract_text() for p in reader.pages]
    assert len(pages) >= 2
    page = next(p for p in pages if "Table 2." in p)
    assert "row0" in page and "row11" in page  # the whole table is on its caption's page
    assert "over-the-top overshoot" in page.replace("\n", " ")
    assert "oversho-" not in page and "over-\nshoot" not in page
