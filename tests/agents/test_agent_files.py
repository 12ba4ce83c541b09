"""The shipped agents are checked code: the SHA-256 manifest lists every zip with its bytes, a
changed or unlisted file is refused, each shipped pick is its seed's zip byte for byte, and the
safe loader acts exactly as SB3's own load without unpickling anything."""
import json
import shutil
import zipfile

import numpy as np
import pytest

from agents.pretrained import manifest
from agents.pretrained.manifest import ManifestError, read_manifest, sha256, verify

pytest.importorskip("stable_baselines3")
from stable_baselines3 import PPO, SAC  # noqa: E402

from agents.pretrained.sb3_zip import UnsafeAgentFile, load_for_acting, read_data  # noqa: E402

ROOT = manifest.PRETRAINED
TOP = sorted(ROOT.glob("*.zip"))


def test_every_shipped_zip_is_listed_with_its_bytes():
    listed = read_manifest()
    files = {p.relative_to(ROOT).as_posix() for p in manifest.shipped_files()}
    assert files == set(listed), (sorted(files - set(listed)), sorted(set(listed) - files))
    assert len(TOP) >= 20 and any(n.startswith("seeds/") for n in listed)
    for p in manifest.shipped_files():
        assert verify(p) == listed[p.relative_to(ROOT).as_posix()]


def test_each_shipped_pick_is_its_seed_zip():
    """A shipped ``<algo>_<Task>.zip`` is byte-identical to the agent of the seed its run JSON
    names: the run's zip in the benchmark's compact sweep that its ``picked_from`` names (the
    current IDs), else ``seeds/<algo>_<Task>_seed<k>.zip`` (the -v0 benchmark, shipped from a
    sweep outside the repository)."""
    listed = read_manifest()
    prefix = "agents/pretrained/"
    for zip_path in TOP:
        run = json.loads(zip_path.with_suffix(".json").read_text())
        if run.get("picked_from", "").startswith(prefix):  # a committed run's zip
            source = run["picked_from"][len(prefix):]
            assert source == f"rerun/sweep/runs/{zip_path.stem}_seed{run['seed']}/{zip_path.name}"
        else:  # shipped from a sweep outside the repository: its seeds' copies
            source = f"seeds/{zip_path.stem}_seed{run['seed']}.zip"
            if source not in listed:  # agents trained outside the benchmark's seeds
                assert zip_path.stem.split("_", 1)[1].startswith("Robust"), zip_path.name
                continue
        assert listed[zip_path.name] == listed[source], zip_path.name


@pytest.fixture
def copy_root(tmp_path):
    src = TOP[0]
    shutil.copy(src, tmp_path / src.name)
    manifest.write_manifest(tmp_path)
    return tmp_path, tmp_path / src.name


def test_a_changed_byte_is_refused(copy_root):
    root, path = copy_root
    verify(path, root)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(ManifestError, match="differs from the manifest"):
        verify(path, root)


def test_an_unlisted_file_is_refused(copy_root):
    root, path = copy_root
    other = root / "extra.zip"
    shutil.copy(path, other)
    with pytest.raises(ManifestError, match="not listed"):
        verify(other, root)


def test_a_malformed_manifest_line_is_named(copy_root):
    root, _ = copy_root
    (root / manifest.MANIFEST_NAME).write_text("abc file.zip\n")
    with pytest.raises(ManifestError, match=":1:"):
        read_manifest(root)


def _algo(path):
    module = read_data(path)["policy_class"]["__module__"]
    if module.startswith("sb3_contrib.tqc"):
        from sb3_contrib import TQC
        return TQC
    return SAC if module.startswith("stable_baselines3.sac") else PPO


def test_safe_load_acts_as_sb3_load_without_unpickling(monkeypatch):
    rng = np.random.default_rng(0)
    safe = {}
    import cloudpickle

    def refuse(*args, **kwargs):
        raise AssertionError("the safe loader unpickled an entry")

    with monkeypatch.context() as m:
        m.setattr(cloudpickle, "loads", refuse)
        for path in TOP:
            safe[path] = load_for_acting(path, _algo(path))
    for path in TOP:
        ref = _algo(path).load(path, device="cpu")
        obs = rng.uniform(-3, 3, (32,) + ref.observation_space.shape).astype(np.float32)
        np.testing.assert_array_equal(safe[path].predict(obs, deterministic=True)[0],
                                      ref.predict(obs, deterministic=True)[0], err_msg=path.name)


def test_a_scheduled_learning_rate_loads_without_unpickling(tmp_path, monkeypatch):
    """The yaml's ``lin_...`` schedules are pickled callables in the zip; the safe loader
    replaces them and acts as SB3's own load."""
    import cloudpickle
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from agents.rl.hyperparams import sb3_kwargs

    env = gym.make("tss_gym/Libration-A-v0")
    kw = sb3_kwargs({"learning_rate": "lin_1e-3", "clip_range": "lin_0.2", "n_steps": 16,
                     "batch_size": 16, "n_epochs": 1})
    assert callable(kw["learning_rate"]) and callable(kw["clip_range"])
    PPO("MlpPolicy", env, seed=0, device="cpu", **kw).learn(32).save(tmp_path / "lin.zip")
    assert ":serialized:" in read_data(tmp_path / "lin.zip")["learning_rate"]
    ref = PPO.load(tmp_path / "lin.zip", device="cpu")
    with monkeypatch.context() as m:
        m.setattr(cloudpickle, "loads", lambda *a, **k: pytest.fail("unpickled an entry"))
        safe = load_for_acting(tmp_path / "lin.zip", PPO, env=env)
    obs = np.random.default_rng(1).uniform(-3, 3, (16,) + env.observation_space.shape)
    obs = obs.astype(np.float32)
    np.testing.assert_array_equal(safe.predict(obs, deterministic=True)[0],
                                  ref.predict(obs, deterministic=True)[0])


def _rewrite_data(src, dst, edit):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            body = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(body)
                edit(data)
                body = json.dumps(data).encode()
            zout.writestr(item, body)


def test_a_class_outside_the_allow_list_is_refused(tmp_path):
    src = ROOT / "ppo_Libration-A-v0.zip"
    bad = tmp_path / "bad.zip"
    _rewrite_data(src, bad, lambda d: d["policy_kwargs"].update(activation_fn="<class 'os.system'>"))
    with pytest.raises(UnsafeAgentFile, match=r"policy_kwargs\['activation_fn'\]"):
        load_for_acting(bad, PPO)


def test_another_policy_class_is_refused(tmp_path):
    src = ROOT / "ppo_Libration-A-v0.zip"
    bad = tmp_path / "bad.zip"
    _rewrite_data(src, bad, lambda d: d["policy_class"].update(__module__="evil.policies"))
    with pytest.raises(UnsafeAgentFile, match="evil.policies"):
        load_for_acting(bad, PPO)


def test_the_env_spaces_must_match():
    import gymnasium as gym

    import tss_gym  # noqa: F401

    env = gym.make("tss_gym/ClimberTransfer-A-v0")
    with pytest.raises(ValueError, match="observation_space"):
        load_for_acting(ROOT / "ppo_Libration-A-v0.zip", PPO, env=env)
    assert sha256(ROOT / "ppo_Libration-A-v0.zip") == read_manifest()["ppo_Libration-A-v0.zip"]


def test_load_agent_refuses_a_changed_shipped_file(tmp_path, monkeypatch):
    """load_agent checks a shipped file against the manifest before reading it."""
    from agents.evaluation import loading

    root = tmp_path / "pretrained"
    root.mkdir()
    path = root / "ppo_Libration-A-v0.zip"
    shutil.copy(ROOT / path.name, path)
    manifest.write_manifest(root)
    monkeypatch.setattr(loading, "is_shipped", lambda p: manifest.is_shipped(p, root))
    monkeypatch.setattr(loading, "verify", lambda p: verify(p, root))
    assert loading.load_agent(path) is not None
    data = bytearray(path.read_bytes())
    data[-10] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(ManifestError):
        loading.load_agent(path)


def test_load_agent_names_an_unknown_policy_module(tmp_path):
    from agents.evaluation.loading import load_agent

    bad = tmp_path / "odd.zip"
    _rewrite_data(ROOT / "ppo_Libration-A-v0.zip", bad,
                  lambda d: d["policy_class"].update(__module__="my.policies"))
    with pytest.raises(ValueError, match="my.policies"):
        load_agent(bad)
    with pytest.raises(ValueError, match="no such file"):
        load_agent(tmp_path / "absent.zip")


def test_a_residual_run_loads_as_its_policy(tmp_path):
    """A zip whose record names a residual base loads, in one call, into a policy acting on the
    ID's own observations: a fresh residual (zero head) acts as SDRE exactly."""
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from agents import SDREPolicy
    from agents.control.residual import ResidualPolicy
    from agents.evaluation.loading import load_agent
    from agents.rl.residual import zero_residual_head

    env = gym.make("tss_gym/Libration-A-v0")
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu")
    zero_residual_head(model)
    path = tmp_path / "ppo_residual_Libration-A-v0.zip"
    model.save(path)
    path.with_suffix(".json").write_text(json.dumps(
        {"residual": {"base": "sdre", "alpha": 0.0, "scale": 0.3}}))
    with pytest.raises(ValueError, match="needs the env"):
        load_agent(path)
    policy = load_agent(path, env)
    assert isinstance(policy, ResidualPolicy)
    obs, _ = env.reset(seed=1_000_000_001)
    np.testing.assert_array_equal(policy.predict(obs)[0], SDREPolicy(env).predict(obs)[0])


def test_shipping_writes_the_manifest(tmp_path):
    """A shipped run's zip and its record are listed with their bytes in the destination's
    manifest at once."""
    from agents.rl.ship import ship

    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(ROOT / "ppo_Libration-A-v0.zip", run / "model.zip")
    record = json.loads((ROOT / "ppo_Libration-A-v0.json").read_text())
    record.update(model="model.zip")
    (run / "run.json").write_text(json.dumps(record))
    dest = tmp_path / "pretrained"
    shipped = ship(run, dest)
    record = shipped.with_suffix(".json")
    assert read_manifest(dest) == {shipped.name: sha256(shipped), record.name: sha256(record)}
    verify(shipped, dest)
    verify(record, dest)


def test_load_agent_refuses_a_changed_shipped_record(tmp_path, monkeypatch):
    """The record beside a shipped zip is in the manifest: changing it (a residual agent's base,
    say) is refused as a changed zip is."""
    from agents.evaluation import loading

    root = tmp_path / "pretrained"
    root.mkdir()
    path = root / "ppo_Libration-A-v0.zip"
    shutil.copy(ROOT / path.name, path)
    record = path.with_suffix(".json")
    shutil.copy(ROOT / record.name, record)
    manifest.write_manifest(root)
    assert set(read_manifest(root)) == {path.name, record.name}
    monkeypatch.setattr(loading, "is_shipped", lambda p: manifest.is_shipped(p, root))
    monkeypatch.setattr(loading, "verify", lambda p: verify(p, root))
    assert loading.load_agent(path) is not None
    info = json.loads(record.read_text())
    info["residual"] = {"base": "sdre", "alpha": 1.0, "scale": 0.3}
    record.write_text(json.dumps(info))
    with pytest.raises(ManifestError, match="ppo_Libration-A-v0.json"):
        loading.load_agent(path)
