"""The experiments' table and figure helpers (latr.experiments.tables, .figures)."""

import pytest

from latr.experiments.figures import pyplot, save_figure, subplots
from latr.experiments.tables import csv_text, markdown_table


def test_markdown_table_lines_and_alignment():
    lines = markdown_table(["run", "n"], [["a", 1], ["b", ""]], align="lr")
    assert lines == ["| run | n |", "|---|---:|", "| a | 1 |", "| b |  |"]
    assert markdown_table(["x", "y", "z"], [])[1] == "|---|---|---|"


@pytest.mark.parametrize("align", ["l", "lrr", "lc"])
def test_markdown_table_refuses_a_bad_alignment(align):
    with pytest.raises(ValueError, match="align must be one of"):
        markdown_table(["a", "b"], [], align=align)


def test_csv_text_fills_missing_cells_and_quotes():
    text = csv_text([{"a": 1, "b": "x,y"}, {"a": 2}], ["a", "b"])
    assert text == 'a,b\r\n1,"x,y"\r\n2,\r\n'


def test_figures_draw_on_agg_and_save_atomically(tmp_path):
    assert pyplot().get_backend().lower() == "agg"
    fig, ax = subplots(figsize=(2, 2))
    ax.plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]
    assert not pyplot().fignum_exists(fig.number)
