//! Bad input never panics and is refused before work starts (issue #21): each case the issue
//! found (a panic, an abort, a run that grew toward 58 GB, a `null` answer, a wrong exit code)
//! is one test here. The contract: exit code 2, one `error:` line naming the file or flag, the
//! field and the problem, no `panicked`, and nothing written.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

/// `babble` with the machine's memory set to 24 GB (the issue's machine), see `babble_lab::memory`.
fn babble_on_24_gb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble"))
        .args(args)
        .env("BABBLE_MEMORY_BYTES", "24e9")
        .output()
        .expect("run babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit 2, an `error:` first line containing every one of `needles`, and no panic.
fn assert_usage_error(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

#[path = "../../babble-lab/tests/support/npy.rs"]
mod support;
use support::{npy, npz};

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A one-channel dataset in the schema of `babble_lab::dataset` whose `data` claims `shape`.
fn dataset_claiming(path: &Path, shape: &str, lengths: &[f64]) {
    npz(
        path,
        &[
            ("data", npy("<f8", shape, &f64_bytes(&[0.5; 4]))),
            ("lengths", npy("<f8", &format!("({},)", lengths.len()), &f64_bytes(lengths))),
            ("channels", npy("<U2", "(1,)", &[b'q', 0, 0, 0, b'1', 0, 0, 0])),
            ("channel_min", npy("<f8", "(1,)", &f64_bytes(&[0.0]))),
            ("channel_max", npy("<f8", "(1,)", &f64_bytes(&[1.0]))),
        ],
    );
}

#[test]
fn train_refuses_an_npz_whose_shape_product_overflows() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("overflow.npz");
    // 2 x 2^63 x 1 wraps to 0 values in 64 bits: the reader used to slice past the data.
    dataset_claiming(&data, "(2, 9223372036854775808, 1)", &[1.0, 1.0]);
    let out_dir = dir.path().join("run");
    let out = babble(&["train", "--data", data.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_usage_error(&out, &["overflow.npz", "array `data`", "overflows"]);
    assert!(!out_dir.exists(), "a refused run writes nothing");
}

#[test]
fn train_refuses_an_npz_whose_header_claims_more_values_than_it_holds() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("short.npz");
    // 2^40 values claimed, 4 stored: reading must stop at the data, not reserve 8 TB.
    dataset_claiming(&data, "(1, 1099511627776, 1)", &[1.0]);
    let out =
        babble(&["train", "--data", data.to_str().unwrap(), "--out", dir.path().join("r").to_str().unwrap()]);
    assert_usage_error(&out, &["short.npz", "array `data`", "truncated"]);
}

#[test]
fn train_on_an_npz_with_no_sequences_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("empty.npz");
    npz(
        &data,
        &[
            ("data", npy("<f8", "(0, 30, 1)", &[])),
            ("lengths", npy("<f8", "(0,)", &[])),
            ("channels", npy("<U2", "(1,)", &[b'q', 0, 0, 0, b'1', 0, 0, 0])),
            ("channel_min", npy("<f8", "(1,)", &f64_bytes(&[0.0]))),
            ("channel_max", npy("<f8", "(1,)", &f64_bytes(&[1.0]))),
        ],
    );
    let out_dir = dir.path().join("run");
    let out = babble(&["train", "--data", data.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_usage_error(&out, &["empty.npz", "no sequences"]);
    assert!(!out_dir.exists());
}

#[test]
fn features_train_and_encode_refuse_images_shaped_2_pow_61_by_3_by_24_by_32() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("images.npz");
    npz(&data, &[("images", npy("<f8", "(2305843009213693952, 3, 24, 32)", &f64_bytes(&[0.5; 8])))]);
    let model = dir.path().join("model");
    babble_nn::autoencoder::Autoencoder::new(Default::default()).unwrap().save(&model).unwrap();
    let d = data.to_str().unwrap();
    let train_out = dir.path().join("train");
    let train = babble(&["features", "train", "--data", d, "--out", train_out.to_str().unwrap()]);
    assert_usage_error(&train, &["images.npz", "array `images`", "overflows"]);
    assert!(!train_out.exists());
    let enc_out = dir.path().join("f.npz");
    let m = model.to_str().unwrap();
    let encode =
        babble(&["features", "encode", "--model", m, "--data", d, "--out", enc_out.to_str().unwrap()]);
    assert_usage_error(&encode, &["images.npz", "array `images`", "overflows"]);
    assert!(!enc_out.exists());
}

#[test]
fn train_refuses_negative_nan_and_infinite_init_scales_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d");
    assert_eq!(babble(&["babble", "--count", "1", "--out", data.to_str().unwrap()]).status.code(), Some(0));
    let npz = data.join("babbling.npz");
    for (line, field) in [
        ("weight_scale = -1.0", "init.weight_scale"),
        ("weight_scale = nan", "init.weight_scale"),
        ("init_scale = inf", "init.init_scale"),
    ] {
        let config = dir.path().join("training.toml");
        let other = if field == "init.init_scale" { "weight_scale = 1.0" } else { "init_scale = 1.0" };
        std::fs::write(&config, format!("[init]\n{line}\n{other}\nseed = 0\n")).unwrap();
        let out_dir = dir.path().join("run");
        let out = babble(&[
            "train",
            "--data",
            npz.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert_usage_error(&out, &["training.toml", &format!("field `{field}`"), "finite and >= 0"]);
        assert!(!out_dir.exists(), "{line}: nothing written");
        let check = babble(&["config", "check", config.to_str().unwrap()]);
        assert_usage_error(&check, &[&format!("field `{field}`")]);
    }
}

#[test]
fn table_render_refuses_a_100000_square_camera_with_the_memory_it_would_need() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("world.toml");
    std::fs::write(
        &config,
        "[camera]\nwidth = 100000\nheight = 100000\nrender_width = 100000\nrender_height = 100000\n",
    )
    .unwrap();
    let png = dir.path().join("x.png");
    let args = ["table", "render", "--config", config.to_str().unwrap(), "--out", png.to_str().unwrap()];
    let out = babble_on_24_gb(&args);
    assert_usage_error(&out, &["world.toml", "field `camera`", "GB of memory", "24.0 GB here"]);
    assert!(!png.exists());
    // Without a known machine size the 10^10-pixel buffers still fit in 2^64 bytes: the real
    // machine's memory decides (this sandbox has far less than the ~2,400 GB needed).
    assert_eq!(babble(&args).status.code(), Some(2));
}

#[test]
fn table_render_and_dataset_refuse_100_million_protocol_steps() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("world.toml");
    std::fs::write(&config, "[protocol]\nsteps = 100000000\nkey_steps = [9, 19, 29]\n").unwrap();
    let png = dir.path().join("x.png");
    let c = config.to_str().unwrap();
    let out = babble_on_24_gb(&["table", "render", "--config", c, "--out", png.to_str().unwrap()]);
    assert_usage_error(&out, &["world.toml", "GB of memory"]);
    let npz = dir.path().join("d.npz");
    let out = babble_on_24_gb(&["table", "dataset", "--config", c, "--out", npz.to_str().unwrap()]);
    assert_usage_error(&out, &["world.toml", "GB of memory"]);
    assert!(!png.exists() && !npz.exists());
}

#[test]
fn babble_refuses_ten_million_motions_up_front_with_the_memory_they_need() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("b");
    let out = babble_on_24_gb(&["babble", "--count", "10000000", "--out", out_dir.to_str().unwrap()]);
    // 10^7 motions x 30 steps x 24 channels x 8 B, held twice (babble_lab::memory).
    assert_usage_error(&out, &["field `count`", "115.2 GB", "24.0 GB here"]);
    assert!(!out_dir.exists(), "refused before the folder is made");
    let config = dir.path().join("babbling.toml");
    std::fs::write(&config, "count = 10000000\n").unwrap();
    assert_usage_error(&babble_on_24_gb(&["config", "check", config.to_str().unwrap()]), &["115.2 GB"]);
}

#[test]
fn sim_refuses_a_duration_of_1e12_s_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("sim.toml");
    std::fs::write(&config, "duration = 1e12\n").unwrap();
    let out_dir = dir.path().join("s");
    let out =
        babble_on_24_gb(&["sim", "--config", config.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_usage_error(&out, &["sim.toml", "field `duration`", "GB of memory"]);
    assert!(!out_dir.exists());
    assert_usage_error(
        &babble_on_24_gb(&["config", "check", config.to_str().unwrap()]),
        &["field `duration`"],
    );
}

fn dynamics(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_babble"))
        .arg("dynamics")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // babble may refuse its arguments and exit before reading stdin: a broken pipe here is
    // that answer arriving early, not a failure (the output is what the tests check).
    if let Err(e) = child.stdin.take().unwrap().write_all(stdin.as_bytes()) {
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "{e}");
    }
    child.wait_with_output().unwrap()
}

#[test]
fn dynamics_with_q_or_qd_1e308_never_answers_null() {
    // q = 1e308 rad: sin and cos of any finite angle are finite, so the answer is a finite
    // (if physically meaningless) set of numbers; it is printed, and must hold no `null`.
    let q_line = r#"{"q":[1e308,0,0,0,0,0,0],"qd":[0,0,0,0,0,0,0],"tau":[0,0,0,0,0,0,0]}"#;
    let out = dynamics(&[], &format!("{q_line}\n"));
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let qdd = answer["qdd"].as_array().unwrap();
    assert!(qdd.len() == 7 && qdd.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)), "{answer}");
    // qd = 1e308 rad/s: the Coriolis terms (qd^2) overflow to infinity, which JSON would print
    // as `null`: refused with exit 2 naming the line, and nothing printed for it.
    let qd_line = r#"{"q":[0,0,0,0,0,0,0],"qd":[1e308,1e308,0,0,0,0,0],"tau":[0,0,0,0,0,0,0]}"#;
    let out = dynamics(&[], &format!("{q_line}\n{qd_line}\n"));
    assert_usage_error(&out, &["line 2", "not finite"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.lines().count(), 1, "only line 1 is answered: {stdout}");
    assert!(!stdout.contains("null"), "{stdout}");
}

#[test]
fn dynamics_refuses_a_urdf_with_a_nan_origin_naming_the_joint() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("nan.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="t">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 NaN 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint>
</robot>"#,
    )
    .unwrap();
    let out = dynamics(&["--urdf", urdf.to_str().unwrap()], "{\"q\":[0],\"qd\":[0],\"tau\":[0]}\n");
    assert_usage_error(&out, &["nan.urdf", "j1", "origin"]);
    assert!(out.stdout.is_empty());
}
