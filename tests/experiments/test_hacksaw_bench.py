"""The hacksaw's frame benchmark: every part timed, the learner's update included."""

import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.experiments.hacksaw_bench import SIM_PARTS, bench_hacksaw, bench_rows


def test_bench_times_every_part_and_the_learner():
    seen = []
    res = bench_hacksaw(frames=12, warmup=3, updates=3, progress=lambda k, n: seen.append((k, n)))
    assert seen[-1] == (15, 15)
    assert res.frames == 12 and set(res.parts) == set(SIM_PARTS)
    assert all(ms > 0 for ms in res.parts.values())
    assert res.sim_ms == pytest.approx(sum(res.parts.values()))
    assert res.update_ms > 0 and res.predict_ms > 0 and res.demo_updates == 10
    assert res.taught_ms == pytest.approx(res.learn_ms + 10 * res.update_ms)
    names = [r[0] for r in bench_rows(res)]
    assert names[:5] == [
        "physics + controller",
        "cutting model",
        "sound synthesis",
        "spectrogram window",
        "judge",
    ]
    assert "DQN update" in names and "frame after a teaching" in names


def test_bench_cli_hacksaw_and_bad_options():
    runner = CliRunner()
    ok = runner.invoke(app, ["robot", "bench", "--tool", "hacksaw", "--frames", "5"])
    assert ok.exit_code == 0, ok.output
    assert "cutting model" in ok.output and "DQN update" in ok.output
    bad = runner.invoke(app, ["robot", "bench", "--tool", "planer"])
    assert bad.exit_code == 2 and "--tool must be none or hacksaw" in bad.output
    bad = runner.invoke(app, ["robot", "bench", "--tool", "hacksaw", "--reward", "ears"])
    assert bad.exit_code == 2 and "--reward must be oracle or classifier" in bad.output
    missing = runner.invoke(
        app,
        [
            "robot",
            "bench",
            "--tool",
            "hacksaw",
            "--reward",
            "classifier",
            "--classifier",
            "/nonexistent/w.pt",
        ],
    )
    assert missing.exit_code == 2 and "latr sound train" in missing.output
