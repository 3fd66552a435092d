"""Saved agents: no file runs code, every damaged file is one clear LATRError, SB3's habits work."""

import builtins
import io
import json
import math
import pickle
import shutil
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import DQN

from conftest import balance, small_dqn_kwargs
from latr.envs import ENV_ID
from latr.learners import serialization
from latr.learners.sb3 import (
    LATRDQN,
    LATRConfig,
    LATRError,
    learn_episodes,
    load_agent,
    save_agent,
)
from latr.teachers.policy import PolicyTeacher

AGENT_FILES = (
    "latr.json",
    "model.zip",
    "latr_state.json",
    "estimator.pt",
    "demo_buffer.npz",
    "replay_buffer.npz",
)


def _kwargs(seed=3):
    return small_dqn_kwargs(seed=seed, buffer_size=5_000)


def _train(seed=3, episodes=6, ir=math.inf):
    torch.set_num_threads(1)
    cfg = LATRConfig(window=1, interval=2, improve_threshold=ir)
    teacher = PolicyTeacher(balance, ENV_ID, seed=0)
    model = LATRDQN(
        "MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **_kwargs(seed)
    )
    return learn_episodes(model, episodes)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """Two LATR agents of different runs, saved with their replay buffers."""
    root = tmp_path_factory.mktemp("agents")
    save_agent(_train(3), root / "a", include_replay_buffer=True)
    save_agent(_train(4), root / "b", include_replay_buffer=True)
    return root


@pytest.fixture
def agent(saved, tmp_path):
    shutil.copytree(saved / "a", tmp_path / "agent")
    return tmp_path / "agent"


def _resign(agent, **changes):
    """Rewrite latr.json so that it lists the files as they are now (what an attacker can do)."""
    meta = json.loads((agent / "latr.json").read_text())
    meta.pop("checksum")
    meta.update(changes)
    meta["files"] = {
        name: serialization.sha256((agent / name).read_bytes()) for name in meta["files"]
    }
    meta["checksum"] = serialization.sha256(serialization.to_json(meta))
    (agent / "latr.json").write_bytes(serialization.to_json(meta))


class _Payload:
    """Unpickling this creates ``marker``: proof that code ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (builtins.open, (self.marker, "w"))


def _replace_member(zip_bytes: bytes, name: str, blob: bytes) -> bytes:
    src = zipfile.ZipFile(io.BytesIO(zip_bytes))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        for member in src.namelist():
            if member != name:
                z.writestr(member, src.read(member))
        z.writestr(name, blob)
    return out.getvalue()


def _with_pickled_entry(zip_bytes: bytes, key: str, payload: object) -> bytes:
    import base64

    data = json.loads(zipfile.ZipFile(io.BytesIO(zip_bytes)).read("data"))
    data[key] = {
        ":type:": "<class 'object'>",
        ":serialized:": base64.b64encode(pickle.dumps(payload)).decode(),
    }
    return _replace_member(zip_bytes, "data", json.dumps(data).encode())


# ---- 1. loading never runs code from a file ----------------------------------------------
def test_the_payload_is_live(agent, tmp_path):
    """The payloads below do run code where a loader unpickles: SB3's own load, torch.load."""
    marker = tmp_path / "ran"
    zip_bytes = (agent / "model.zip").read_bytes()
    evil = _with_pickled_entry(zip_bytes, "policy_class", _Payload(marker))
    with pytest.raises(Exception):  # noqa: B017 - the class is not the point, the marker is
        DQN.load(io.BytesIO(evil))
    assert marker.exists()
    marker.unlink()
    buf = io.BytesIO()
    torch.save({"x": _Payload(marker)}, buf)
    torch.load(io.BytesIO(buf.getvalue()), weights_only=False)
    assert marker.exists()


def _plant(agent, name, marker):
    """Put a pickle payload into file ``name`` of the agent, in the file's own format."""
    path = agent / name
    payload = _Payload(marker)
    if name == "model.zip":
        path.write_bytes(_with_pickled_entry(path.read_bytes(), "evil", payload))
    elif name in ("estimator.pt",):
        torch.save({"net": payload}, path)
    elif name.endswith(".npz"):
        arrays = dict(np.load(path))
        arrays["observations" if name == "demo_buffer.npz" else "actions"] = np.array(
            [payload], dtype=object
        )
        np.savez(path, **arrays)
    else:
        path.write_bytes(pickle.dumps(payload))


@pytest.mark.parametrize("name", AGENT_FILES)
@pytest.mark.parametrize("resign", [False, True], ids=["as-is", "re-signed"])
def test_a_planted_pickle_never_runs(agent, tmp_path, name, resign):
    marker = tmp_path / "ran"
    _plant(agent, name, marker)
    if resign and name != "latr.json":
        _resign(agent)
    with pytest.raises(LATRError, match=name.replace(".", r"\.")) as err:
        load_agent(agent, env=gym.make(ENV_ID))
    assert not marker.exists(), "code in a file ran"
    assert len(str(err.value).splitlines()) == 1
    assert "save_agent" in str(err.value)  # says what to do


@pytest.mark.parametrize("member", ["policy.pth", "policy.optimizer.pth", "pytorch_variables.pth"])
def test_a_pickle_in_a_tensor_member_never_runs(agent, tmp_path, member):
    marker = tmp_path / "ran"
    buf = io.BytesIO()
    torch.save({"x": _Payload(marker)}, buf)
    zip_path = agent / "model.zip"
    zip_path.write_bytes(_replace_member(zip_path.read_bytes(), member, buf.getvalue()))
    _resign(agent)
    with pytest.raises(LATRError, match=r"model\.zip"):
        load_agent(agent)
    assert not marker.exists()


def test_a_pickle_in_a_rebuilt_entry_is_never_decoded(agent, tmp_path):
    """Entries that latr rebuilds from data (policy class, spaces, ...) are not even read."""
    marker = tmp_path / "ran"
    zip_path = agent / "model.zip"
    evil = zip_path.read_bytes()
    for key in ("observation_space", "train_freq", "lr_schedule", "_last_obs"):
        evil = _with_pickled_entry(evil, key, _Payload(marker))
    zip_path.write_bytes(evil)
    _resign(agent)
    model = load_agent(agent)
    assert not marker.exists()
    assert model.observation_space == gym.make(ENV_ID).observation_space
    assert model.train_freq.frequency == 1
    # a policy class without SB3's readable attribute list matches no known class: refused
    zip_path.write_bytes(_with_pickled_entry(evil, "policy_class", _Payload(marker)))
    _resign(agent)
    with pytest.raises(LATRError, match=r"policy class .* none of LATRDQN's"):
        load_agent(agent)
    assert not marker.exists()


def test_foreign_sb3_zip_loads_without_unpickling(tmp_path):
    """A plain SB3 archive (no latr_sb3.json) loads with the env's spaces, or asks for them."""
    model = DQN("MlpPolicy", gym.make(ENV_ID), learning_starts=0, seed=0)
    model.learn(30)
    path = tmp_path / "plain.zip"
    model.save(path)
    data = path.read_bytes()
    with pytest.raises(LATRError, match="pass the environment"):
        serialization.load_sb3_zip(data, DQN, str(path))
    back = serialization.load_sb3_zip(data, DQN, str(path), env=gym.make(ENV_ID))
    obs = np.zeros((5, 4), dtype=np.float32)
    np.testing.assert_array_equal(back.predict(obs)[0], model.predict(obs)[0])


# ---- 2. a saved agent is checked before it is used ---------------------------------------
def _corrupt(agent, saved, name, how):
    path = agent / name
    blob = path.read_bytes()
    if how == "truncated":
        path.write_bytes(blob[: len(blob) // 2])
    elif how == "emptied":
        path.write_bytes(b"")
    elif how == "bit-flipped":
        i = len(blob) // 2
        path.write_bytes(blob[:i] + bytes([blob[i] ^ 0x10]) + blob[i + 1 :])
    elif how == "deleted":
        path.unlink()
    elif how == "from-another-run":
        shutil.copy(saved / "b" / name, path)


HOWS = ("truncated", "emptied", "bit-flipped", "deleted", "from-another-run")


@pytest.mark.parametrize("name", AGENT_FILES)
@pytest.mark.parametrize("how", HOWS)
def test_every_damaged_file_is_one_clear_error(agent, saved, name, how):
    _corrupt(agent, saved, name, how)
    with pytest.raises(LATRError) as err:
        load_agent(agent, env=gym.make(ENV_ID))
    text = str(err.value)
    assert name in text or (name == "latr.json" and how == "deleted"), text
    assert len(text.splitlines()) == 1
    assert "save" in text  # what to do


@pytest.mark.parametrize("name", AGENT_FILES[1:])
@pytest.mark.parametrize("how", ("truncated", "emptied"))
def test_damaged_files_are_caught_by_their_readers_too(agent, saved, name, how):
    """With latr.json re-signed, the file's own reader still refuses the damage clearly."""
    _corrupt(agent, saved, name, how)
    _resign(agent)
    with pytest.raises(LATRError, match=name.replace(".", r"\.")):
        load_agent(agent, env=gym.make(ENV_ID))


def test_latr_json_and_state_must_agree_on_the_config(agent):
    meta = json.loads((agent / "latr.json").read_text())
    config = dict(meta["config"], improve_threshold=0.5)
    _resign(agent, config=config)
    with pytest.raises(LATRError, match=r"latr_state\.json: its config differs"):
        load_agent(agent)


def test_an_agent_saved_before_a_config_field_existed_loads_with_its_default(agent):
    # demo_labels came later: an agent without it in latr.json and latr_state.json still loads
    meta = json.loads((agent / "latr.json").read_text())
    old = {k: v for k, v in meta["config"].items() if k != "demo_labels"}
    state = json.loads((agent / "latr_state.json").read_text())
    state["config"] = old
    (agent / "latr_state.json").write_bytes(serialization.to_json(state))
    _resign(agent, config=old)
    model = load_agent(agent, env=gym.make(ENV_ID))
    assert model.latr.config.demo_labels == "estimator"


def test_latr_state_in_a_plain_agent_is_refused(agent):
    meta = json.loads((agent / "latr.json").read_text())
    files = {k: v for k, v in meta["files"].items() if k in ("model.zip", "replay_buffer.npz")}
    _resign(agent, latr=False, files=files)
    with pytest.raises(LATRError, match=r"holds LATR state .* latr: false"):
        load_agent(agent)


def test_a_demonstration_buffer_of_other_shapes_is_refused(agent):
    arrays = dict(np.load(agent / "demo_buffer.npz"))
    for key in ("observations", "next_observations"):
        arrays[key] = np.zeros((len(arrays[key]), 5), dtype=np.float32)
    np.savez(agent / "demo_buffer.npz", **arrays)
    _resign(agent)
    with pytest.raises(LATRError, match=r"demo_buffer\.npz.*observations has shape"):
        load_agent(agent)


def test_missing_model_zip_is_named_as_such(agent):
    (agent / "model.zip").unlink()
    with pytest.raises(LATRError) as err:
        load_agent(agent)
    assert "model.zip is missing" in str(err.value) and "model.zip.zip" not in str(err.value)


def test_an_older_pickled_agent_is_refused(agent):
    legacy = json.loads((agent / "latr.json").read_text())
    legacy["format"] = 1
    (agent / "latr.json").write_text(json.dumps(legacy))
    with pytest.raises(LATRError, match="format 1 kept LATR's state in a pickle"):
        load_agent(agent)


# ---- 3. SB3's habits ---------------------------------------------------------------------
def test_model_save_and_latrdqn_load_keep_latr(tmp_path):
    model = _train(3, ir=10.0)
    model.save(tmp_path / "m")  # SB3 adds .zip
    back = LATRDQN.load(tmp_path / "m", env=gym.make(ENV_ID))
    assert (
        back.latr.config == model.latr.config and back.latr.config.trigger.improve_threshold == 10.0
    )
    assert back.latr.episode == model.latr.episode == 7
    assert back.latr.history == model.latr.history and back.latr.events == model.latr.events
    np.testing.assert_array_equal(
        back.latr.demo_buffer.observations, model.latr.demo_buffer.observations
    )
    assert back.latr.rng.bit_generator.state == model.latr.rng.bit_generator.state
    plain = DQN("MlpPolicy", gym.make(ENV_ID))
    plain.save(tmp_path / "plain.zip")
    with pytest.raises(LATRError, match="holds no LATR state"):
        LATRDQN.load(tmp_path / "plain.zip")


def test_sb3_replay_buffer_calls_are_data_only(tmp_path):
    model = _train(3)
    model.save_replay_buffer(tmp_path / "rb.npz")
    other = _train(4, episodes=2)
    other.load_replay_buffer(tmp_path / "rb.npz")
    n = model.replay_buffer.pos
    assert other.replay_buffer.pos == n
    np.testing.assert_array_equal(
        other.replay_buffer.observations[:n], model.replay_buffer.observations[:n]
    )
    (tmp_path / "rb.pkl").write_bytes(pickle.dumps(_Payload(tmp_path / "ran")))
    with pytest.raises(LATRError, match=r"rb\.pkl"):
        other.load_replay_buffer(tmp_path / "rb.pkl")
    assert not (tmp_path / "ran").exists()


def test_training_continues_after_loading(tmp_path):
    """Step counter, updates, warm-up and epsilon go on after load_agent, not from zero."""
    kwargs = dict(_kwargs(), learning_starts=150, exploration_initial_eps=1.0)
    kwargs.update(exploration_final_eps=0.1, exploration_fraction=0.5)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), teacher=None, **kwargs)
    learn_episodes(model, 12)
    assert model.num_timesteps > 150
    eps, steps, updates = model.exploration_rate, model.num_timesteps, model._n_updates
    assert eps < 1.0  # the schedule moved
    save_agent(model, tmp_path / "agent", include_replay_buffer=True)
    back = load_agent(tmp_path / "agent", env=gym.make(ENV_ID))
    assert back.replay_buffer.pos == model.replay_buffer.pos
    assert (back.num_timesteps, back._n_updates, back.exploration_rate) == (steps, updates, eps)
    learn_episodes(back, 1)
    length = back.latr.history[-1].length
    assert back.num_timesteps == steps + length
    assert back._n_updates == updates + length  # no new warm-up: every frame trains
    assert back.exploration_rate <= eps
    assert back.latr.history[-1].episode == 13


# ---- 6. the loop's edge cases ------------------------------------------------------------
def test_no_frame_runs_after_the_last_episode():
    model = _train(3, episodes=5)
    lengths = [h.length for h in model.latr.history]
    assert model.num_timesteps == sum(lengths) == model.replay_buffer.pos
    plain = DQN("MlpPolicy", gym.make(ENV_ID), **_kwargs())
    learn_episodes(plain, 5)
    assert (
        plain.num_timesteps == plain.replay_buffer.pos == sum(e["l"] for e in plain.ep_info_buffer)
    )


def test_a_second_call_checks_its_first_episode():
    model = _train(3, episodes=3)  # k = 1, m = 2: the first check is at e = 4
    learn_episodes(model, 3)
    h = model.latr.history
    assert [r.requested for r in h] == [False, False, False, True, False, True]
    assert h[3].n_demo == 10 and h[4].n_demo == 8  # N_demo of e = 4 and 5, not a stale one


def test_total_timesteps_moves_the_schedules():
    kwargs = dict(_kwargs(), exploration_initial_eps=1.0, exploration_final_eps=0.0)
    kwargs["exploration_fraction"] = 1.0
    model = DQN("MlpPolicy", gym.make(ENV_ID), **kwargs)
    learn_episodes(model, 3, total_timesteps=4000)
    assert model.exploration_rate == pytest.approx(1 - model.num_timesteps / 4000, abs=1e-6)
    with pytest.warns(UserWarning, match="ran out after"):
        learn_episodes(DQN("MlpPolicy", gym.make(ENV_ID), **kwargs), 50, total_timesteps=30)


def test_latr_seed_follows_the_algorithm_seed():
    a, b, c = _train(3, episodes=6), _train(4, episodes=6), _train(3, episodes=6)
    assert (a.latr.seed, b.latr.seed) == (3, 4)
    seeds = [[e.source for e in m.latr.events] for m in (a, b, c)]
    draws = [m.latr.demo_buffer.observations[0] for m in (a, b, c)]
    assert not np.array_equal(draws[0], draws[1])  # different teacher episodes
    np.testing.assert_array_equal(draws[0], draws[2])
    assert seeds[0] == seeds[2]


@pytest.mark.parametrize("in_warmup", [True, False])
def test_demonstration_updates_during_the_warm_up(in_warmup):
    cfg = LATRConfig(
        window=1, interval=2, improve_threshold=math.inf, demo_updates_in_warmup=in_warmup
    )
    kwargs = dict(_kwargs(), learning_starts=100_000)  # the whole run is SB3's warm-up
    teacher = PolicyTeacher(balance, ENV_ID, seed=0)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **kwargs)
    learn_episodes(model, 5)
    h = model.latr.history
    expected = [r.length * r.n_demo if in_warmup else 0 for r in h]
    assert [r.demo_updates for r in h] == expected
    assert h[3].n_demo == 10 and model._n_updates == sum(expected)
