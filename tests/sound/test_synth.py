"""The saw sound synthesiser: length, seeds, streaming, and the physics each source stands for."""

import subprocess
import sys
from dataclasses import fields, replace
from itertools import pairwise

import numpy as np
import pytest
from scipy import signal

from latr.sound.audio import SAMPLE_RATE, SoundError
from latr.sound.synth import ContactTrace, SynthConfig, Synthesizer, SynthRanges, synthesize

DT = 0.002
PITCH = 1.4e-3


def steady(
    seconds=0.5,
    v=0.2,
    chip=20e-6,
    cut=None,
    friction=7.0,
    normal=20.0,
    stuck=None,
    dt=DT,
):
    """A trace of constant contact: cutting force proportional to chip unless given."""
    n = round(seconds / dt)
    full = np.full
    return ContactTrace(
        dt=dt,
        velocity=full(n, float(v)),
        normal_force=full(n, normal),
        chip=full(n, chip),
        friction_force=full(n, friction),
        cutting_force=full(n, chip * 8e5 if cut is None else cut),
        stuck=np.zeros(n, bool) if stuck is None else stuck,
        tooth_pitch=PITCH,
    )


def configs(n, seed=0):
    """The nominal synthesiser and n - 1 randomised ones."""
    rng = np.random.default_rng(seed)
    return [SynthConfig()] + [SynthConfig.sample(rng) for _ in range(n - 1)]


def band_share(audio, lo, hi=SAMPLE_RATE / 2):
    p = np.abs(np.fft.rfft(audio.astype(float))) ** 2
    f = np.fft.rfftfreq(audio.size, 1 / SAMPLE_RATE)
    return p[(f >= lo) & (f < hi)].sum() / p[f >= 20].sum()


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x, float) ** 2)))


def test_length_type_and_sample_rate():
    assert SAMPLE_RATE == 16_000
    trace = steady(seconds=137 * DT)
    audio = synthesize(trace, SynthConfig(), np.random.default_rng(0))
    assert audio.dtype == np.float32 and audio.ndim == 1
    assert audio.size == 137 * 32  # T dt fs
    assert np.all(np.abs(audio) <= 1.0) and rms(audio) > 1e-3
    odd = steady(seconds=0.1, dt=0.0021)  # 33.6 samples per tick
    n = len(odd.velocity)
    assert synthesize(odd, SynthConfig(), np.random.default_rng(0)).size == round(
        n * 0.0021 * SAMPLE_RATE
    )


def test_same_seed_same_sound_other_seed_other_sound():
    trace = steady()
    a = synthesize(trace, SynthConfig(), np.random.default_rng(5))
    b = synthesize(trace, SynthConfig(), np.random.default_rng(5))
    c = synthesize(trace, SynthConfig(), np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert rms(a - c) > 0.3 * rms(a)


def test_sample_draws_differ_across_seeds_and_stay_in_ranges():
    r = SynthRanges()
    one = SynthConfig.sample(np.random.default_rng(1))
    assert one == SynthConfig.sample(np.random.default_rng(1))
    drawn = [SynthConfig.sample(np.random.default_rng(s)) for s in range(20)]
    for name in ("blade_hz", "wood_hz", "squeal_hz", "room_level", "mic_gain", "friction_band"):
        assert len({getattr(c, name) for c in drawn}) == 20, name
    for c in drawn:
        assert all(r.blade_hz[0] <= f <= r.blade_hz[1] for f in c.blade_hz)
        assert list(c.blade_hz) == sorted(c.blade_hz)
        assert all(r.wood_damping[0] <= z <= r.wood_damping[1] for z in c.wood_damping)
        assert r.room_level_db[0] <= 20 * np.log10(c.room_level) <= r.room_level_db[1]
        assert r.mic_gain_db[0] <= 20 * np.log10(c.mic_gain) <= r.mic_gain_db[1]
        for g, g0 in zip(c.blade_gain, SynthConfig().blade_gain, strict=True):
            assert abs(20 * np.log10(g / g0)) <= r.mode_gain_db + 1e-9
    # the sounds differ too: the blade modes move from recording to recording
    trace = steady()
    a, b = (synthesize(trace, c, np.random.default_rng(0)) for c in drawn[:2])
    assert abs(band_share(a, 3000) - band_share(b, 3000)) > 0.01 or abs(rms(a) / rms(b) - 1) > 0.1


def test_pieces_give_the_same_samples_as_one_call():
    rng = np.random.default_rng(3)
    n = 400
    v = 0.25 * np.sin(np.linspace(0, 2 * np.pi, n))
    stuck = (np.arange(n) % 37) < 9
    v[stuck] = 0.0
    trace = ContactTrace(
        DT, v, np.full(n, 30.0), np.abs(v) * 1e-4, np.full(n, 10.0), np.abs(v) * 80, stuck, PITCH
    )
    whole = synthesize(trace, SynthConfig.sample(rng), np.random.default_rng(9))
    synth = Synthesizer(SynthConfig.sample(np.random.default_rng(3)), np.random.default_rng(9))
    cuts = [0, 1, 10, 11, 57, 200, 390, 400]
    parts = [
        synth.process(ContactTrace(DT, *(a[i:j] for a in trace[1:7]), PITCH))
        for i, j in pairwise(cuts)
    ]
    assert [p.size for p in parts] == [32 * (j - i) for i, j in pairwise(cuts)]
    np.testing.assert_allclose(np.concatenate(parts), whole, rtol=0, atol=1e-6)
    assert synth.n_samples == whole.size
    with pytest.raises(SoundError, match="one tick and tooth pitch"):
        synth.process(steady(seconds=0.01, dt=0.001))


def envelope_line(audio, hz):
    """How far the power envelope's spectrum at hz stands above its neighbourhood (a ratio)."""
    env = audio.astype(float) ** 2
    env -= env.mean()
    spec = np.abs(np.fft.rfft(env * np.hanning(env.size)))
    f = np.fft.rfftfreq(env.size, 1 / SAMPLE_RATE)
    line = spec[np.abs(f - hz) <= 1.5].max()
    around = (np.abs(f - hz) > 3) & (np.abs(f - hz) < 0.2 * hz)
    return line / np.median(spec[around])


def comb(audio, hz, lo=300.0, hi=4000.0):
    """Median over the harmonics k hz in [lo, hi] of their power over the power between them."""
    x = audio.astype(float)
    p = np.abs(np.fft.rfft(x * np.hanning(x.size))) ** 2
    f = np.fft.rfftfreq(x.size, 1 / SAMPLE_RATE)
    ks = np.arange(np.ceil(lo / hz), np.floor(hi / hz) + 1)
    on = np.array([p[np.abs(f - k * hz) <= 1.5].max() for k in ks])
    off = np.array([np.median(p[np.abs(f - (k + 0.5) * hz) < 0.25 * hz]) for k in ks])
    return float(np.median(on / off))


def test_tooth_passing_rate_shows_in_spectrum_and_envelope():
    """Teeth pass at |v| / pitch: 71 Hz at 0.1 m/s, 164 Hz at -0.23 m/s.

    The spectrum is a comb of harmonics of that rate and the power envelope has a line at it;
    not at the other rate.
    """
    slow, fast = 0.1 / PITCH, 0.23 / PITCH
    for cfg in configs(4):
        a = synthesize(steady(seconds=1.0, v=0.1), cfg, np.random.default_rng(1))
        b = synthesize(steady(seconds=1.0, v=-0.23), cfg, np.random.default_rng(1))
        assert comb(a, slow) > 10 and comb(b, fast) > 10
        assert comb(a, fast) < 4 and comb(b, slow) < 4
        assert envelope_line(a, slow) > 3 and envelope_line(b, fast) > 3
        assert envelope_line(a, fast) < 3 and envelope_line(b, slow) < 3


def test_thicker_chip_is_louder_and_broader_band():
    for cfg in configs(4, seed=1):
        quiet = replace(cfg, room_level=1e-6)
        thin, thick = (
            synthesize(steady(chip=h, friction=0.0), quiet, np.random.default_rng(2))
            for h in (5e-6, 40e-6)
        )
        assert rms(thick) > 3 * rms(thin)
        assert band_share(thick, 2000) > band_share(thin, 2000) + 0.02
        # with friction hiss the thick chip is still louder
        with_friction = [
            synthesize(steady(chip=h), cfg, np.random.default_rng(2)) for h in (5e-6, 40e-6)
        ]
        assert rms(with_friction[1]) > 2 * rms(with_friction[0])


def test_standing_still_is_only_room_noise():
    cfg = SynthConfig()
    n = 250
    zero = ContactTrace(DT, *(np.zeros(n) for _ in range(5)), np.zeros(n, bool), PITCH)
    pressed = steady(seconds=n * DT, v=0.0, chip=0.0, cut=0.0, friction=8.0, normal=40.0)
    held = pressed._replace(stuck=np.ones(n, bool))  # stuck the whole time: nothing released
    room = synthesize(zero, cfg, np.random.default_rng(4))
    for trace in (pressed, held):
        np.testing.assert_array_equal(synthesize(trace, cfg, np.random.default_rng(4)), room)
    level = 20 * np.log10(rms(room))
    assert -62 < level < -48  # the room noise of -54 dBFS, less the microphone's high-pass
    moving = synthesize(steady(seconds=n * DT), cfg, np.random.default_rng(4))
    assert rms(moving) > 10 * rms(room)


def test_slip_events_give_bursts():
    """Stick 80 ms, slip 20 ms: each release rings the squeal mode.

    The same motion without sticking does not; the squeal band swells at each release.
    """
    n = 500
    stuck = np.arange(n) % 50 < 40
    v = np.where(stuck, 0.0, 0.3)
    base = ContactTrace(
        DT, v, np.full(n, 40.0), np.where(stuck, 0, 30e-6), np.full(n, 16.0),
        np.where(stuck, 0, 24.0), stuck, PITCH,
    )  # fmt: skip
    smooth = base._replace(stuck=np.zeros(n, bool))
    onsets = np.flatnonzero(stuck[:-1] & ~stuck[1:]) + 1
    assert onsets.size == 10
    for cfg in configs(4, seed=2):
        a = synthesize(base, cfg, np.random.default_rng(0)).astype(float)
        b = synthesize(smooth, cfg, np.random.default_rng(0)).astype(float)
        band = signal.butter(
            2, [0.97 * cfg.squeal_hz, 1.03 * cfg.squeal_hz], "bandpass", fs=SAMPLE_RATE,
            output="sos",
        )  # fmt: skip
        sa, sb = signal.sosfilt(band, a), signal.sosfilt(band, b)
        after = [slice(i * 32, i * 32 + 320) for i in onsets]  # 20 ms after each release
        squeal = np.array([rms(sa[s]) / rms(sb[s]) for s in after])
        assert np.all(squeal > 3), squeal.min()
        broad = np.array([rms(a[s]) / rms(b[s]) for s in after])
        assert np.median(broad) > 1.15, np.median(broad)
        # the squeal band swells at a release: 4-20 ms after it against the 16 ms before it
        # (median over releases: a new ring may meet the last one's in anti-phase)
        swell = [
            rms(sa[(i + 2) * 32 : (i + 10) * 32]) / rms(sa[(i - 8) * 32 : i * 32]) for i in onsets
        ]
        assert np.median(swell) > 1.5, swell


def test_bad_traces_are_refused():
    good = steady(seconds=0.02)
    cases = {
        "one length": good._replace(chip=good.chip[:-1]),
        "non-finite": good._replace(velocity=np.r_[good.velocity[:-1], np.nan]),
        "normal_force must be >= 0": good._replace(normal_force=-good.normal_force),
        "at least one audio sample": good._replace(dt=0.0),
        "tooth_pitch": good._replace(tooth_pitch=-1.0),
        "booleans": good._replace(stuck=np.full(10, 2)),
        "1-D": good._replace(chip=np.zeros((10, 1))),
    }
    for text, trace in cases.items():
        with pytest.raises(SoundError, match=text):
            synthesize(trace, SynthConfig(), np.random.default_rng(0))
    with pytest.raises(SoundError, match="fields of ContactTrace"):
        synthesize(object(), SynthConfig(), np.random.default_rng(0))  # type: ignore[arg-type]
    ints = good._replace(stuck=np.zeros(10, int))  # 0/1 are accepted as booleans
    assert synthesize(ints, SynthConfig(), np.random.default_rng(0)).size == 320


def test_bad_configs_are_refused():
    assert issubclass(SoundError, ValueError)
    with pytest.raises(SoundError, match=r"\(0, 8000\) Hz"):
        SynthConfig(blade_hz=(1000.0, 9000.0), blade_damping=(0.01, 0.01), blade_gain=(1.0, 1.0))
    with pytest.raises(SoundError, match="one entry per mode"):
        SynthConfig(wood_hz=(300.0,))
    with pytest.raises(SoundError, match="damping ratios in"):
        SynthConfig(squeal_damping=1.5)
    with pytest.raises(SoundError, match=">= 0"):
        SynthConfig(friction_gain=-1.0)
    with pytest.raises(SoundError, match="low < high"):
        SynthConfig(friction_band=(5000.0, 2000.0))
    with pytest.raises(SoundError, match="SynthConfig"):
        Synthesizer({"mic_gain": 1.0}, np.random.default_rng(0))  # type: ignore[arg-type]


def test_every_field_is_documented_and_sampled_fields_change():
    source = open(sys.modules[SynthConfig.__module__].__file__).read()
    for f in fields(SynthConfig):
        assert f"    {f.name}:" in source
    base, drawn = SynthConfig(), SynthConfig.sample(np.random.default_rng(0))
    changed = {
        f.name for f in fields(SynthConfig) if getattr(base, f.name) != getattr(drawn, f.name)
    }
    fixed = {
        "tooth_cut_fraction",
        "tooth_rub_fraction",
        "friction_to_blade",
        "slip_jitter",
        "direct_gain",
    }
    assert changed == {f.name for f in fields(SynthConfig)} - fixed


def test_contact_trace_matches_the_cutting_models_record():
    saw = pytest.importorskip("latr.robot.processes.saw")
    assert saw.SawTrace._fields == ContactTrace._fields
    trace = steady(seconds=0.05)
    ours = synthesize(trace, SynthConfig(), np.random.default_rng(0))
    theirs = synthesize(saw.SawTrace(*trace), SynthConfig(), np.random.default_rng(0))
    np.testing.assert_array_equal(ours, theirs)


def test_sound_does_not_import_the_robot():
    code = (
        "import sys, latr.sound, latr.sound.sound_cli, latr.sound.demo, latr.sound.spectrogram;"
        "bad = [m for m in sys.modules if m.startswith('latr.robot')];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
