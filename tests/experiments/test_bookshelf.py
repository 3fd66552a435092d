"""The bookshelf job (paper IV-D): a small job from the shipped skills, its report, bad inputs."""

from __future__ import annotations

import json

import pytest

from latr.experiments.bookshelf import (
    BarJob,
    BookshelfConfig,
    BookshelfError,
    PlateJob,
    build,
    package_skill,
    skill_provenance,
)


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """A small job: one plate with one stroke allowed, one 6 mm bar.

    The plate is flagged unless its one stroke planes it all; the bar is cut through in a few
    strokes.
    """
    out = tmp_path_factory.mktemp("bookshelf") / "job"
    config = BookshelfConfig(
        plates=1,
        bars=1,
        plate=PlateJob(max_strokes=1, attempts=1),
        bar=BarJob(section=0.006, attempts=1),
    )
    build(out, config, show_progress=False)
    return out, json.loads((out / "parts.json").read_text())


def test_the_shipped_skills_and_their_provenance() -> None:
    import hashlib

    prov = skill_provenance()
    for tool in ("kanna", "hacksaw"):
        data = package_skill(tool).read_bytes()
        assert hashlib.sha256(data).hexdigest() == prov[tool]["sha256"]
        assert prov[tool]["episodes"] >= 100 and prov[tool]["made_by"]
    assert prov["hacksaw"]["taught"] >= 1


def test_a_small_job_measures_every_part_against_its_target(job) -> None:
    _, summary = job
    plate, bar = summary["parts"]
    assert plate["kind"] == "plate" and plate["strokes"] == 1
    m = plate["measurements"]
    assert 0 <= m["depth_min_um"] <= m["depth_mean_um"] <= m["depth_max_um"] < 200
    assert m["stretch_mm"] == pytest.approx(80, abs=5)
    # a part is within tolerance exactly when it has no problems, and flagged otherwise
    for part in (plate, bar):
        assert part["ok"] == (not part["problems"])
    # the shipped skills meet the parts' tolerances: the plate in its one stroke
    assert plate["ok"] and bar["ok"], (plate["problems"], bar["problems"])
    assert 15 <= m["depth_min_um"] and m["depth_max_um"] <= 55 and m["flatness_um"] <= 30
    assert bar["measurements"]["cut_through"] == 1.0
    assert abs(bar["measurements"]["angle_deg"] - 45.0) < 2.0
    assert abs(bar["measurements"]["length_mm"] - 250.0) < 5.0
    assert summary["sim_time_s"] > 0 and summary["peak_motor_temperature_c"] > 25.0


def test_the_report_shows_the_parts_pictures_and_the_assembly(job) -> None:
    out, summary = job
    report = (out / "report.md").read_text()
    for part in summary["parts"]:
        assert (out / part["picture"]).stat().st_size > 1000
        assert f"| {part['name']} |" in report
        if not part["ok"]:
            assert "FLAGGED" in report
    assert (out / "bookshelf.png").is_file()
    assert "assembly with adhesive" in report and "peak motor temperature" in report
    assert "| teachings |" in report and all(p["teachings"] == 0 for p in summary["parts"])


def test_a_part_out_of_reach_is_a_clear_error(tmp_path) -> None:
    far = BookshelfConfig(plates=0, bars=1, bar=BarJob(section=0.006, offset=(0.4, 0.0, 0.0)))
    with pytest.raises(BookshelfError, match="beyond the robot's reach"):
        build(tmp_path / "far", far, show_progress=False)


def test_a_missing_skill_and_bad_settings_are_clear_errors(tmp_path) -> None:
    missing = BookshelfConfig(plates=1, bars=0, kanna_skill=str(tmp_path / "none.zip"))
    with pytest.raises(BookshelfError, match="no kanna skill"):
        build(tmp_path / "a", missing, show_progress=False)
    with pytest.raises(BookshelfError, match="angle"):
        BarJob(angle=5.0)
    with pytest.raises(BookshelfError, match="tolerance must be below"):
        PlateJob(depth=10e-6, tolerance=20e-6)
    with pytest.raises(BookshelfError, match="plates"):
        BookshelfConfig(plates=-1)


def test_the_command_reports_a_missing_skill(tmp_path) -> None:
    from typer.testing import CliRunner

    from latr.cli import app

    args = ["bookshelf", "--out", str(tmp_path / "b"), "--bars", "0"]
    result = CliRunner().invoke(app, [*args, "--kanna-skill", str(tmp_path / "x.zip")])
    assert result.exit_code == 2 and "no kanna skill" in result.output


def test_a_skill_trained_with_the_plan_in_its_state_gets_it(tmp_path) -> None:
    from stable_baselines3 import DQN

    from latr.envs.tools.kanna import KannaConfig, KannaEnv
    from latr.experiments.bookshelf import load_skill, skill_observes_plan
    from latr.learners.serialization import sb3_zip_bytes

    assert not skill_observes_plan("kanna", None) and not skill_observes_plan("hacksaw", None)
    env = KannaEnv(KannaConfig(n_frames=4, observe_plan=True))
    model = DQN("MlpPolicy", env, seed=0)
    (tmp_path / "plan.zip").write_bytes(sb3_zip_bytes(model))  # as latr saves an agent
    assert skill_observes_plan("kanna", tmp_path / "plan.zip")
    model.save(tmp_path / "sb3.zip")  # SB3's own archive does not tell: the paper's state
    assert not skill_observes_plan("kanna", tmp_path / "sb3.zip")
    obs, _ = env.reset(seed=0)
    assert 0 <= load_skill("kanna", tmp_path / "plan.zip", env)(obs) < 25
    with pytest.raises(BookshelfError, match="cannot be used"):
        load_skill("kanna", tmp_path / "plan.zip", KannaEnv(KannaConfig(n_frames=4)))


def test_a_part_out_of_tolerance_is_flagged_in_the_report(tmp_path) -> None:
    # a flatness no stroke gives: the plate is measured, flagged, and the report says so
    config = BookshelfConfig(
        plates=1, bars=0, plate=PlateJob(max_strokes=1, attempts=1, flatness=1e-6)
    )
    build(tmp_path / "b", config, show_progress=False)
    (plate,) = json.loads((tmp_path / "b" / "parts.json").read_text())["parts"]
    assert not plate["ok"] and any("not flat" in p for p in plate["problems"])
    report = (tmp_path / "b" / "report.md").read_text()
    assert "FLAGGED" in report and "Not every part is within its tolerance" in report
