"""babble.Mtrnn from numpy: shapes, determinism (the same seed gives the same weights, and
the same weights as `babble train`), errors with the CLI's messages, the GIL released while
training, save/load of the CLI's files, the S-MTRNN's variance, initial-state inference, and a
numpy re-implementation of the MTRNN forward pass (eq. 2.1-2.3) matching `generate` to 1e-12."""
import json
import threading
import time

import numpy as np
import pytest

import babble


def toy_data(n=3, t=25, d=4, seed=0):
    """n smooth sequences of d channels (sines of random phase and frequency)."""
    rng = np.random.default_rng(seed)
    s = np.arange(t)[None, :, None] * rng.uniform(0.1, 0.3, (n, 1, d)) + rng.uniform(0, 6, (n, 1, d))
    return np.sin(s) * rng.uniform(0.5, 2.0, (1, 1, d))


def fitted(iterations=50, seed=0, **kw):
    m = babble.Mtrnn.preset("ch2")
    log = m.fit(toy_data(), iterations=iterations, optimizer="adam", lr=1e-3, seed=seed, **kw)
    return m, log


def test_fit_and_generate_shapes():
    m, log = fitted(iterations=200)
    assert log["iterations"] == 200
    assert log["curve"].shape[1] == 2 and log["curve"][-1, 0] == 200
    assert log["curve"][-1, 1] < log["curve"][0, 1], "training lowers the error"
    assert m.generate(40).shape == (40, 4)
    w = m.weights()
    # ch2 with 4 IO nodes: n_rec = n_in = 4 + 50 + 20; one Cs(0) row of 20 per sequence.
    assert w["w_rec"].shape == (74, 74) and w["b_rec"].shape == (74,)
    assert w["init"].shape == (3, 20)
    assert json.loads(m.spec)["groups"][0]["size"] == 4
    assert list(m.scaling["names"]) == ["c0", "c1", "c2", "c3"]


def test_the_same_seed_gives_the_same_weights_and_another_seed_others():
    a, _ = fitted(seed=4)
    b, _ = fitted(seed=4)
    c, _ = fitted(seed=5)
    for k in ("w_rec", "b_rec", "init"):
        assert np.array_equal(a.weights()[k], b.weights()[k]), k
    assert not np.array_equal(a.weights()["w_rec"], c.weights()["w_rec"])
    assert np.array_equal(a.generate(30), b.generate(30))


def test_generation_starts_at_the_first_row_of_the_sequence():
    m, _ = fitted()
    data = toy_data()
    y = m.generate(10, sequence=2)
    np.testing.assert_allclose(y[0], data[2, 0], rtol=0, atol=1e-12)
    first = data[1, 0] * 0.5
    np.testing.assert_allclose(m.generate(5, first=first)[0], first, rtol=0, atol=1e-12)


def numpy_generate(spec, w, x0_scaled, init_row, steps):
    """Eq. 2.1-2.3 written out for an all-sigmoid MTRNN (preset ch2): z = [x, C],
    u(t) = (1 - 1/tau) u(t-1) + (1/tau) (W z(t-1) + b), C(t) = sigmoid(u_C), y(t) = sigmoid(u_IO),
    x(t+1) = y(t); u_IO(0) = logit(x(0)), u_Cf(0) = 0, u_Cs(0) = the learned row."""
    groups = spec["groups"]
    assert all(g["activation"] == "sigmoid" for g in groups)
    tau = np.concatenate([np.full(g["size"], float(g["tau"])) for g in groups])
    sig = lambda v: 1.0 / (1.0 + np.exp(-v))
    n_io = groups[0]["size"]
    u = np.zeros(len(tau))
    u[:n_io] = np.log(x0_scaled / (1.0 - x0_scaled))
    cs = next(i for i, g in enumerate(groups) if g["kind"] == "slow_context")
    start = sum(g["size"] for g in groups[:cs])
    u[start : start + groups[cs]["size"]] = init_row
    z = sig(u)
    z[:n_io] = x0_scaled
    out = [x0_scaled]
    for _ in range(1, steps):
        u = (1.0 - 1.0 / tau) * u + (w["w_rec"] @ z + w["b_rec"]) / tau
        z = sig(u)
        out.append(z[:n_io].copy())
    return np.array(out)


def test_a_numpy_forward_pass_matches_generate_to_1e_12():
    m, _ = fitted(iterations=100)
    data = toy_data()
    lo, hi = m.scaling["min"], m.scaling["max"]
    for seq in range(3):
        x0 = 0.1 + 0.8 * (data[seq, 0] - lo) / (hi - lo)
        ours = numpy_generate(json.loads(m.spec), m.weights(), x0, m.weights()["init"][seq], 60)
        theirs = m.generate(60, sequence=seq, scaled=True)
        assert np.max(np.abs(ours - theirs)) < 1e-12, np.max(np.abs(ours - theirs))
    physical = m.generate(60, sequence=2)
    np.testing.assert_allclose(physical, lo + (theirs - 0.1) / 0.8 * (hi - lo), rtol=0, atol=1e-12)


def test_save_and_load_write_and_read_the_cli_files(tmp_path):
    m, _ = fitted()
    m.save(tmp_path / "model")
    assert sorted(p.name for p in (tmp_path / "model").iterdir()) == ["model.json", "model.safetensors", "scaling.json"]
    back = babble.Mtrnn.load(tmp_path / "model")
    first = toy_data()[0, 0]
    assert np.array_equal(back.generate(30, first=first), m.generate(30))
    with pytest.raises(ValueError, match="holds no fitted sequence"):
        back.generate(30)
    with pytest.raises(OSError, match="missing/model.json"):
        babble.Mtrnn.load(tmp_path / "missing")


def test_fit_equals_babble_train_on_the_same_npz(cli, urdf, tmp_path):
    out = cli("babble", "--urdf", urdf("gripper_arm"), "--ee", "hand", "--count", "4", "--seed", "11", "--out", tmp_path / "b")
    assert out.returncode == 0, out.stderr
    npz = np.load(tmp_path / "b" / "babbling.npz")
    args = ["--iterations", "60", "--optimizer", "adam", "--lr", "1e-3", "--seed", "3"]
    out = cli("train", "--data", tmp_path / "b" / "babbling.npz", *args, "--out", tmp_path / "t")
    assert out.returncode == 0, out.stderr
    theirs = babble.Mtrnn.load(tmp_path / "t" / "model")
    ours = babble.Mtrnn.preset("ch2")
    ours.fit(npz["data"], lengths=npz["lengths"], iterations=60, optimizer="adam", lr=1e-3, seed=3,
             channel_min=npz["channel_min"], channel_max=npz["channel_max"], channel_names=list(npz["channels"]))
    for k in ("w_rec", "b_rec", "init"):
        assert np.array_equal(ours.weights()[k], theirs.weights()[k]), k
    assert list(theirs.scaling["names"]) == list(npz["channels"])


def test_bad_input_raises_value_error_with_the_cli_messages():
    m = babble.Mtrnn.preset("ch2")
    with pytest.raises(ValueError, match=r"unknown preset `ch9` \(ch2, ch2-smtrnn"):
        babble.Mtrnn.preset("ch9")
    with pytest.raises(ValueError, match="should be N x T x D, has shape"):
        m.fit(np.zeros((5, 4)))
    bad = toy_data()
    bad[1, 3, 2] = np.nan
    with pytest.raises(ValueError, match="sequence 1: step 3 channel 2 is not finite"):
        m.fit(bad, channel_min=[-3] * 4, channel_max=[3] * 4)
    with pytest.raises(ValueError, match=r"sequence 0: length 40 is not in 1..=25"):
        m.fit(toy_data(), lengths=[40, 25, 25])
    with pytest.raises(ValueError, match=r"channel `c1`: range \[1, 1\] is empty"):
        m.fit(toy_data(), channel_min=[0, 1, 0, 0], channel_max=[2, 1, 2, 2])
    with pytest.raises(ValueError, match="unknown optimizer `sgd`"):
        m.fit(toy_data(), optimizer="sgd")
    with pytest.raises(ValueError, match="outside the output range"):
        m.fit(toy_data(), channel_min=[0] * 4, channel_max=[0.1] * 4)
    with pytest.raises(ValueError, match="no weights yet"):
        m.generate(10)
    with pytest.raises(ValueError, match="spec"):
        babble.Mtrnn.from_spec('{"architecture": "mtrnn"}')
    m, _ = fitted(iterations=5)
    with pytest.raises(ValueError, match="first: expected 4 values, got 3"):
        m.generate(10, first=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="predicts no variance"):
        m.variance(10)


def test_a_progress_callback_sees_the_curve_and_its_exception_stops_training():
    seen = []
    m = babble.Mtrnn.preset("ch2")
    log = m.fit(toy_data(), iterations=60, log_every=20, progress=lambda it, mse: seen.append((it, mse)))
    assert [it for it, _ in seen] == [20, 40, 60]
    assert np.allclose([mse for _, mse in seen], log["curve"][:3, 1], rtol=0, atol=0)

    def stop(it, mse):
        raise KeyError("stop here")

    fresh = babble.Mtrnn.preset("ch2")
    with pytest.raises(KeyError, match="stop here"):
        fresh.fit(toy_data(), iterations=60, log_every=20, progress=stop)
    with pytest.raises(ValueError, match="no weights yet"):
        fresh.generate(5)


def test_training_releases_the_gil():
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    time.sleep(0.05)
    m = babble.Mtrnn.preset("ch2")
    before = count[0]
    t0 = time.perf_counter()
    m.fit(toy_data(n=6, t=60), iterations=300, log_every=1000)
    elapsed = time.perf_counter() - t0
    during = count[0] - before
    stop.set()
    thread.join()
    # A GIL-holding fit would leave the spinning thread at a standstill (a handful of switches).
    assert elapsed > 0.05 and during > 10_000, (elapsed, during)


def test_smtrnn_predicts_a_variance_above_its_floor():
    m = babble.Mtrnn.preset("ch2-smtrnn")
    m.fit(toy_data(), iterations=20, optimizer="adam", lr=1e-3)
    v = m.variance(30)
    assert v.shape == (30, 4)
    assert np.all(v[0] == 0) and np.all(v[1:] >= 1e-4)
    assert m.generate(30).shape == (30, 4)


def test_inferring_the_initial_state_of_a_trained_sequence_lowers_its_error():
    m, _ = fitted(iterations=300)
    target = toy_data()[1]
    none = m.infer_initial_state(target, iterations=0)
    some = m.infer_initial_state(target, iterations=100)
    assert some["code"].shape == (20,) and some["outputs"].shape == target.shape
    assert some["loss"] < none["loss"], (some["loss"], none["loss"])
    np.testing.assert_allclose(m.generate(25, first=target[0], code=some["code"]), some["outputs"], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"expected a \(T >= 2, 4\) array"):
        m.infer_initial_state(target[:, :3])
