import os
import stat
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from latr.experiments.figures import save_figure
from latr.experiments.files import (
    OutputError,
    check_run_dir,
    check_writable_dir,
    check_writable_file,
    clear_run_dir,
    read_json_object,
)
from latr.experiments.runner import EPISODE_COLUMNS, read_episodes


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_output_dirs_that_cannot_be_written(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is an existing file, not a directory"):
        check_writable_dir(tmp_path / "file", "--out")
    with pytest.raises(OutputError, match=r"lies below the file .*file, so it cannot be created"):
        check_writable_dir(tmp_path / "file" / "a" / "b", "--out")
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    with pytest.raises(OutputError, match="broken symbolic link"):
        check_writable_dir(tmp_path / "link")
    with pytest.raises(OutputError, match="is a directory; give a file name"):
        check_writable_file(tmp_path, "--out")
    with pytest.raises(OutputError, match=r"fig.png: folder .*file is an existing file, not a"):
        check_writable_file(tmp_path / "file" / "fig.png", "--out")
    before = _listing(tmp_path)
    check_writable_dir(tmp_path / "new" / "deeper")  # can be created: fine, and not created
    check_writable_dir(tmp_path)
    check_writable_file(tmp_path / "new" / "fig.png")
    assert _listing(tmp_path) == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_dir_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        with pytest.raises(OutputError, match="is not writable"):
            check_writable_dir(ro)
        with pytest.raises(OutputError, match=r"cannot be created: .* is not writable"):
            check_writable_dir(ro / "sub")
    finally:
        ro.chmod(stat.S_IRWXU)


def test_a_place_where_even_root_cannot_create():
    if not os.path.isdir("/sys"):
        pytest.skip("no /sys")
    try:
        os.rmdir(tempfile.mkdtemp(dir="/sys"))
    except OSError:
        pass
    else:
        pytest.skip("/sys is writable here")
    with pytest.raises(OutputError, match="cannot be created: /sys is not writable"):
        check_writable_dir("/sys/latr-out", "--out")


def test_a_run_dir_is_refused_unless_overwritten(tmp_path):
    run = tmp_path / "run"
    (run / "tb").mkdir(parents=True)
    (run / "episodes.csv").write_text("x")
    (run / ".summary.json.123.tmp").write_text("half")  # what a killed run leaves
    (run / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"already holds a run \(episodes.csv, tb\); give --ov"):
        check_run_dir(run)
    check_run_dir(run, overwrite=True)
    assert (run / "episodes.csv").exists()  # checking removes nothing
    clear_run_dir(run)
    assert _listing(run) == ["notes.txt"]
    check_run_dir(run)


def test_save_figure_writes_the_suffix_format_and_cleans_up(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    save_figure(fig, tmp_path / "f.pdf")
    assert (tmp_path / "f.pdf").read_bytes().startswith(b"%PDF")
    assert not plt.fignum_exists(fig.number)
    fig, _ = plt.subplots()
    with pytest.raises(ValueError, match="not supported"):
        save_figure(fig, tmp_path / "f.nope")
    assert not plt.fignum_exists(fig.number)
    assert _listing(tmp_path) == ["f.pdf"]


def test_json_errors_name_the_file(tmp_path):
    bad = tmp_path / "s.json"
    bad.write_text('{"a": ')
    with pytest.raises(ValueError, match=r"s.json is not valid JSON \(Expecting value"):
        read_json_object(bad)
    bad.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match=r"s.json is not a text file"):
        read_json_object(bad)
    bad.write_text("3")
    with pytest.raises(ValueError, match=r"s.json must hold a JSON object, not a int"):
        read_json_object(bad)
    with pytest.raises(FileNotFoundError, match="no file"):
        read_json_object(tmp_path / "none.json")


def _csv(path, header, *rows):
    path.write_text("\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n")
    return path


def test_read_episodes_names_what_is_wrong(tmp_path):
    cols = list(EPISODE_COLUMNS)
    good = ["1"] * len(cols)
    f = tmp_path / "episodes.csv"
    _csv(f, cols, good, ["2"] + [""] * (len(cols) - 1))
    ep = read_episodes(tmp_path)
    assert ep["episode"].tolist() == [1, 2] and np.isnan(ep["reward"][1])
    _csv(f, ["episode", "reward"], ["1", "0"])
    with pytest.raises(ValueError, match=r"episodes.csv lacks the column\(s\) length, success"):
        read_episodes(f)
    assert read_episodes(f, required=("reward",))["reward"].tolist() == [0.0]
    _csv(f, cols, good, ["2", "abc", *good[2:]])
    with pytest.raises(ValueError, match=r"episodes.csv, line 3, column reward: 'abc' is not a n"):
        read_episodes(f)
    _csv(f, cols, good, good[:3])
    with pytest.raises(ValueError, match=f"episodes.csv, line 3: not {len(cols)} cells"):
        read_episodes(f)
    _csv(f, cols)
    with pytest.raises(ValueError, match="holds no episodes"):
        read_episodes(f)
    f.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xff")
    with pytest.raises(ValueError, match=r"episodes.csv is not a text file"):
        read_episodes(f)
    f.write_text("")
    with pytest.raises(ValueError, match="lacks the column"):
        read_episodes(f)
