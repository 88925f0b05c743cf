"""babble.tabletop.dataset and babble.Autoencoder from numpy: the dataset equals `babble table
dataset`'s npz array for array, an autoencoder trained from Python encodes as `babble features
encode` does with the same model files, the same seed gives the same weights, and bad input
raises ValueError naming what is wrong."""
import numpy as np
import pytest

import babble
import babble.tabletop

SMALL = [768, 40, 15, 40, 768]


@pytest.fixture(scope="module")
def tool_i():
    """The 128 protocol motions of tool I, seed 3."""
    return babble.tabletop.dataset(tools="I", seed=3)


def test_the_dataset_equals_the_clis_npz_array_for_array(tool_i, cli, tmp_path):
    out = tmp_path / "i.npz"
    run = cli("table", "dataset", "--tools", "I", "--seed", "3", "--out", out)
    assert run.returncode == 0, run.stderr
    npz = np.load(out)
    assert sorted(npz.files) == sorted(tool_i)
    for name in npz.files:
        assert tool_i[name].dtype == npz[name].dtype, name
        assert np.array_equal(tool_i[name], npz[name]), name
    assert tool_i["images"].shape == (128, 30, 24, 32)
    assert tool_i["label_key_poses"].shape == (128, 3)


def test_bad_tools_and_world_files_raise_value_error_before_running(tmp_path):
    with pytest.raises(ValueError, match="Q"):
        babble.tabletop.dataset(tools="I,Q")
    bad = tmp_path / "world.toml"
    bad.write_text("[camera]\nwidht = 32\n")
    with pytest.raises(ValueError, match="widht"):
        babble.tabletop.dataset(tools="I", config=str(bad))


def trained(images, seed=1):
    ae = babble.Autoencoder(layers=SMALL, seed=seed)
    log = ae.fit(images, optimizer="adam", epochs=3, report_every=5)
    return ae, log


def test_an_autoencoder_fitted_from_python_encodes_as_the_cli_does(tool_i, cli, tmp_path):
    images = tool_i["images"][:, ::5]  # (128, 6, 24, 32)
    ae, log = trained(images)
    assert log["iterations"] > 0 and log["loss"].shape[1] == 2
    assert log["loss"][-1, 1] < log["loss"][0, 1], "training lowers the loss"
    feats = ae.encode(images)
    assert feats.shape == (128, 6, 15)
    assert feats.min() >= 0.1 - 1e-12 and feats.max() <= 0.9 + 1e-12
    assert ae.reconstruct(images).shape == images.shape
    assert ae.decode(feats).shape == images.shape
    model = tmp_path / "model"
    ae.save(str(model))
    data = tmp_path / "images.npz"
    np.savez(data, images=images)
    out = tmp_path / "f.npz"
    run = cli("features", "encode", "--model", model, "--data", data, "--out", out)
    assert run.returncode == 0, run.stderr
    np.testing.assert_array_equal(np.load(out)["features"], feats)
    loaded = babble.Autoencoder.load(str(model))
    np.testing.assert_array_equal(loaded.encode(images), feats)


def test_the_same_seed_gives_the_same_features_and_another_seed_others(tool_i):
    images = tool_i["images"][:32, ::10]
    a, _ = trained(images, seed=4)
    b, _ = trained(images, seed=4)
    c, _ = trained(images, seed=5)
    np.testing.assert_array_equal(a.encode(images), b.encode(images))
    assert not np.array_equal(a.encode(images, scaled=False), c.encode(images, scaled=False))


def test_bad_images_and_settings_raise_value_error_naming_them(tool_i):
    ae = babble.Autoencoder(layers=SMALL)
    with pytest.raises(ValueError, match="30 x 24"):
        ae.encode(np.zeros((2, 24, 30)))
    with pytest.raises(ValueError, match="images"):
        ae.fit(np.full((2, 24, 32), 1.5), optimizer="adam", epochs=1)
    with pytest.raises(ValueError, match="optimizer"):
        ae.fit(tool_i["images"][:2, 0], optimizer="sgd")
    with pytest.raises(ValueError, match="layers"):
        babble.Autoencoder(layers=[768, 15, 700])
    with pytest.raises(ValueError, match="features"):
        ae.decode(np.zeros((3, 14)))


def test_an_exception_in_the_progress_callback_stops_training_and_is_raised(tool_i):
    ae = babble.Autoencoder(layers=SMALL)

    def stop(iteration, loss):
        raise KeyboardInterrupt("stop here")

    with pytest.raises(KeyboardInterrupt, match="stop here"):
        ae.fit(tool_i["images"][:16, ::10], optimizer="adam", epochs=3, report_every=1, progress=stop)
