"""The spoken request: synthesised speech, graceful degradation, a teacher that speaks."""

import logging
import shutil
import wave

import numpy as np
import pytest
from typer.testing import CliRunner

import latr.envs  # noqa: F401  (registers the pendulum)
from latr.cli import app
from latr.envs import ENV_ID
from latr.teachers.policy import PolicyTeacher
from latr.teachers.speech import Speaker, SpeechConfig, SpeechError, SpokenRequests

HAVE_ENGINE = shutil.which("espeak-ng") is not None
needs_engine = pytest.mark.skipif(
    not HAVE_ENGINE, reason="espeak-ng is not installed (apt-get install espeak-ng)"
)


def _read(path):
    with wave.open(str(path)) as w:
        rate, n = w.getframerate(), w.getnframes()
        assert w.getsampwidth() == 2 and w.getnchannels() == 1
        x = np.frombuffer(w.readframes(n), dtype="<i2").astype(float) / 32768.0
    return x, rate


def _voiced_frames(x, rate):
    """Frames of 40 ms whose autocorrelation peaks at a voice's pitch (70-400 Hz)."""
    n = int(0.04 * rate)
    voiced = 0
    for lo in range(0, x.size - n, n):
        f = x[lo : lo + n] - x[lo : lo + n].mean()
        if np.sqrt(np.mean(f**2)) < 0.01:
            continue
        ac = np.correlate(f, f, "full")[n - 1 :]
        lags = np.arange(int(rate / 400), int(rate / 70))
        if ac[lags].max() > 0.3 * ac[0]:
            voiced += 1
    return voiced


@needs_engine
def test_the_request_is_synthesised_as_speech(tmp_path):
    speaker = Speaker(SpeechConfig(text="Help!"), echo=None)
    x, rate = _read(speaker.synthesize(tmp_path / "help.wav"))
    assert 0.2 < x.size / rate < 3.0  # a short word
    assert np.sqrt(np.mean(x**2)) > 0.01  # not silence
    assert _voiced_frames(x, rate) >= 3  # voiced speech: a pitch in the voice's range
    rms = np.sqrt([np.mean(f**2) for f in np.array_split(x, x.size // int(0.02 * rate))])
    assert rms.std() / rms.mean() > 0.5  # it starts and stops: not a steady tone or noise
    spectrum = np.abs(np.fft.rfft(x)) ** 2
    centroid = np.sum(np.fft.rfftfreq(x.size, 1 / rate) * spectrum) / spectrum.sum()
    assert 200 < centroid < 3000  # in the voice's band
    # a longer sentence lasts longer; silence (no text to say) is refused by the config
    y, _ = _read(speaker.synthesize(tmp_path / "long.wav", "I need help with the hacksaw"))
    assert y.size > 2 * x.size
    with pytest.raises(ValueError, match="non-empty"):
        SpeechConfig(text="  ")


def test_without_an_engine_it_shows_the_request_and_warns_once(caplog):
    shown = []
    speaker = Speaker(SpeechConfig(engine="no-such-tts-engine"), echo=shown.append)
    with caplog.at_level(logging.WARNING, logger="latr.teachers.speech"):
        assert speaker.say() is False
        assert speaker.say("Help again!") is False
    assert shown == ["robot: Help!", "robot: Help again!"]
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "apt-get install espeak-ng" in warnings[0].getMessage()
    with pytest.raises(SpeechError, match="apt-get install espeak-ng"):
        speaker.synthesize("x.wav")


@needs_engine
def test_speaking_never_raises_with_or_without_an_audio_device(caplog):
    # this machine may have no sound card: espeak-ng then says so on stderr, and the request
    # is shown instead; with one it is played
    shown = []
    speaker = Speaker(echo=shown.append)
    with caplog.at_level(logging.WARNING, logger="latr.teachers.speech"):
        played = speaker.say()
    assert shown == ["robot: Help!"]
    assert played == (speaker.spoken == 1)
    if not played:
        assert "audio device" in caplog.text


def test_a_spoken_request_comes_before_each_teaching():
    teacher = PolicyTeacher(lambda obs: int(obs[2] + 0.5 * obs[3] > 0), ENV_ID, seed=0)
    shown = []
    spoken = SpokenRequests(teacher, Speaker(SpeechConfig(audio=False), echo=shown.append))
    assert spoken.observation_space == teacher.observation_space
    demo = spoken.demonstrate(np.random.default_rng(0))
    assert demo is not None and len(demo) > 0 and shown == ["robot: Help!"]
    assert spoken.describe()["spoken_request"]["text"] == "Help!"


def test_train_speaks_its_requests(tmp_path):
    args = ["train", "--out", str(tmp_path / "r"), "--episodes", "5", "--k", "1", "--m", "2"]
    res = CliRunner().invoke(
        app, [*args, "--ir", "inf", "--speak", "--speak-text", "Please help me!"]
    )
    assert res.exit_code == 0, res.output
    assert res.output.count("robot: Please help me!") == 1  # one request, at episode 4
