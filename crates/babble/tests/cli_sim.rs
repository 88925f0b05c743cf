//! The CLI's contract for the 7-DOF arm simulator: `dynamics` answers JSON lines and names a bad
//! line (exit 2); `sim` writes every recorded channel, the resolved config, task metrics and
//! plots, and refuses a bad config naming file, line and field (exit 2); `render` draws the
//! recorded episode as a GIF (one frame per sample) or a PNG strip.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use babble_lab::arm_render::RenderParams;
use babble_lab::output::Npz;
use babble_sim::episode::EpisodeConfig;

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

fn babble_with_stdin(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_babble"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run babble");
    child.stdin.take().expect("stdin").write_all(stdin.as_bytes()).expect("write stdin");
    child.wait_with_output().expect("wait for babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// 0.5 s of the crank demonstration of §2.3.3 (passive arm, crank driven at 1.2836 rad/s),
/// sampled every 0.05 s: 11 samples.
const CRANK: &str = r#"duration = 0.5
sample_interval = 0.05

[mechanism]
type = "crank"
diameter = 0.30

[drive]
type = "constant_velocity"
start = 0.0
velocity = 1.2836
"#;

/// Runs `babble sim` on `config_text` into `dir/run`; returns the run folder.
fn sim_run(dir: &Path, config_text: &str) -> PathBuf {
    let config = dir.join("crank.toml");
    std::fs::write(&config, config_text).unwrap();
    let run = dir.join("run");
    let out = babble(&["sim", "--config", config.to_str().unwrap(), "--out", run.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    run
}

fn json_line(q: &[f64], qd: &[f64], tau: &[f64]) -> String {
    serde_json::json!({"q": q, "qd": qd, "tau": tau}).to_string()
}

#[test]
fn dynamics_answers_good_lines_and_inverse_dynamics_torque_gives_zero_acceleration() {
    let q = [0.7, 0.1, 0.0, 1.05, 0.0, 0.0, -0.35];
    let qd = [0.3, -0.2, 0.1, 0.4, 0.0, 0.2, -0.1];
    let out = babble_with_stdin(&["dynamics"], &(json_line(&q, &qd, &[0.0; 7]) + "\n"));
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let bias: Vec<f64> = serde_json::from_value(answer["bias"].clone()).unwrap();
    assert_eq!(bias.len(), 7);
    assert_eq!(answer["mass"].as_array().unwrap().len(), 7);
    assert_eq!(answer["ee"].as_array().unwrap().len(), 3);
    // M(q) q̈ + b(q, q̇) = τ (the equation `dynamics` solves): τ = b must give q̈ = 0.
    let out = babble_with_stdin(&["dynamics"], &(json_line(&q, &qd, &bias) + "\n"));
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let qdd: Vec<f64> = serde_json::from_value(answer["qdd"].clone()).unwrap();
    assert!(qdd.iter().all(|a| a.abs() < 1e-9), "{qdd:?}");
}

#[test]
fn dynamics_bad_line_exits_2_naming_its_number() {
    let good = json_line(&[0.0; 7], &[0.0; 7], &[0.0; 7]);
    let short = json_line(&[0.0; 6], &[0.0; 7], &[0.0; 7]);
    let out = babble_with_stdin(&["dynamics"], &format!("{good}\n{short}\n{good}\n"));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("line 2") && err.contains("got 6"), "{err}");
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1, "the good first line is answered");
    let out = babble_with_stdin(&["dynamics"], &format!("{good}\n\n{{\"q\": [1, 2}}\n"));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("line 3"), "{}", stderr(&out));
}

#[test]
fn sim_writes_every_channel_the_resolved_config_metrics_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let run = sim_run(dir.path(), CRANK);
    let npz = Npz::read(&run.join("episode.npz")).unwrap();
    let shapes: Vec<(&str, Vec<usize>)> = vec![
        ("time", vec![11]),
        ("q", vec![11, 7]),
        ("q_measured", vec![11, 7]),
        ("qd", vec![11, 7]),
        ("tau", vec![11, 7]),
        ("ee", vec![11, 3]),
        ("ee_measured", vec![11, 3]),
        ("mechanism", vec![11]),
        ("handle_force", vec![11, 3]),
    ];
    for (name, shape) in &shapes {
        assert_eq!(&npz.get(name).unwrap().shape, shape, "{name}");
    }
    assert_eq!(npz.names().count(), shapes.len());
    // Drive s = start + v t (drive.rs): s(0.5 s) = 1.2836 × 0.5 = 0.6418 rad.
    let s = &npz.get("mechanism").unwrap().data;
    assert!((s[10] - 0.6418).abs() < 1e-9, "{}", s[10]);
    let time = &npz.get("time").unwrap().data;
    assert!((time[10] - 0.5).abs() < 1e-9 && time[0] == 0.0, "{time:?}");

    let given: EpisodeConfig = babble_lab::config::load(&dir.path().join("crank.toml")).unwrap();
    let resolved: EpisodeConfig = babble_lab::config::load(&run.join("config.toml")).unwrap();
    assert_eq!(resolved, given);

    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["mechanism"], "crank");
    assert_eq!(metrics["samples"], 11);
    assert_eq!(metrics["crank_revolutions"], 0, "0.64 rad is not a revolution");
    assert!(metrics["door_cycles"].is_null());
    // The loop is projected closed to 1e-12 m every step (SimParams::projection_tolerance).
    let violation = metrics["max_loop_closure_violation_m"].as_f64().unwrap();
    assert!(violation < 1e-9, "{violation}");
    for file in ["channels.svg", "channels.png", "mechanism.svg", "mechanism.png"] {
        assert!(run.join(file).metadata().unwrap().len() > 0, "{file}");
    }
}

#[test]
fn shipped_crank_config_turns_the_crank_10_times_in_48_95_s() {
    // §2.3.3: 10 revolutions in 48.95 s, 979 steps of 0.05 s (980 samples with t = 0).
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/sim_crank.toml");
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = babble(&["sim", "--config", config, "--out", run.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["samples"], 980);
    assert_eq!(metrics["crank_revolutions"], 10);
    assert!(metrics["max_loop_closure_violation_m"].as_f64().unwrap() < 1e-9, "{metrics}");
}

#[test]
fn sim_without_mechanism_has_no_mechanism_channels() {
    let dir = tempfile::tempdir().unwrap();
    let run = sim_run(dir.path(), "duration = 0.2\n");
    let npz = Npz::read(&run.join("episode.npz")).unwrap();
    assert_eq!(npz.get("q").unwrap().shape, vec![3, 7], "0.2 s every 0.1 s (the default)");
    assert!(npz.get("mechanism").is_err());
    let metrics = std::fs::read_to_string(run.join("metrics.json")).unwrap();
    assert!(metrics.contains("\"max_loop_closure_violation_m\": null"), "{metrics}");
}

#[test]
fn sim_bad_config_exits_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("never");
    // A misspelt field inside the internally tagged `[mechanism]` table is reported at the
    // table's header line: serde buffers tagged-enum tables, so toml loses the inner span.
    let cases = [
        ("duration = 0.5\n\n[mechanism]\ntype = \"crank\"\ndiametre = 0.3\n", ":3: field `diametre`"),
        ("duration = -1.0\n", "field `duration`"),
        ("[mechanism]\ntype = \"crank\"\ndiameter = 0.0\n", "field `mechanism.diameter`"),
        ("initial_q = [0.0, 0.0]\n", "field `initial_q`"),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = babble(&["sim", "--config", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "case {i}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains(&path.display().to_string()) && err.contains(expected), "case {i}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!out_dir.exists(), "nothing is written for a refused config");
}

/// Frames in a GIF file: walks its blocks (GIF89a spec: extensions 0x21, images 0x2C, 0x3B end).
fn gif_frame_count(b: &[u8]) -> usize {
    fn skip_sub_blocks(b: &[u8], mut i: usize) -> usize {
        while b[i] != 0 {
            i += usize::from(b[i]) + 1;
        }
        i + 1
    }
    let table = |flags: u8| if flags & 0x80 != 0 { 3usize << ((flags & 7) + 1) } else { 0 };
    let (mut i, mut frames) = (13 + table(b[10]), 0);
    loop {
        match b[i] {
            0x21 => i = skip_sub_blocks(b, i + 2),
            0x2C => {
                frames += 1;
                i = skip_sub_blocks(b, i + 10 + table(b[i + 9]) + 1);
            }
            0x3B => return frames,
            other => panic!("unexpected GIF block 0x{other:02x} at byte {i}"),
        }
    }
}

#[test]
fn render_draws_one_gif_frame_per_sample_and_a_png_strip() {
    let dir = tempfile::tempdir().unwrap();
    let run = sim_run(dir.path(), CRANK);
    let episode = run.join("episode.npz");
    let p = RenderParams::default();
    let (w, h) = (2 * p.panel + p.gap, p.panel + p.gap + p.bar);

    let out = babble(&["render", "--episode", episode.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let gif = std::fs::read(run.join("episode.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    assert_eq!(
        (u16::from_le_bytes([gif[6], gif[7]]), u16::from_le_bytes([gif[8], gif[9]])),
        (w as u16, h as u16)
    );
    assert_eq!(gif_frame_count(&gif), 11, "one frame per sample");

    let png_path = dir.path().join("strip.png");
    let out = babble(&[
        "render",
        "--episode",
        episode.to_str().unwrap(),
        "--out",
        png_path.to_str().unwrap(),
        "--every",
        "5",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let png = std::fs::read(&png_path).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let be = |k: usize| u32::from_be_bytes([png[k], png[k + 1], png[k + 2], png[k + 3]]) as usize;
    // Samples 0, 5 and 10, a gap between two frames.
    assert_eq!((be(16), be(20)), (w, 3 * h + 2 * p.gap));
}

#[test]
fn render_usage_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let run = sim_run(dir.path(), CRANK);
    let episode = run.join("episode.npz");
    let ep = episode.to_str().unwrap();
    let jpg = dir.path().join("x.jpg");
    let out = babble(&["render", "--episode", ep, "--out", jpg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains(".jpg"), "{}", stderr(&out));
    let out = babble(&["render", "--episode", ep, "--out", "a.gif", "--format", "png"]);
    assert_eq!(out.status.code(), Some(2));
    // An episode moved away from its config.toml needs --config.
    let lonely = dir.path().join("lonely");
    std::fs::create_dir(&lonely).unwrap();
    std::fs::copy(&episode, lonely.join("episode.npz")).unwrap();
    let out = babble(&["render", "--episode", lonely.join("episode.npz").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("config.toml") && stderr(&out).contains("--config"), "{}", stderr(&out));
    let cfg = run.join("config.toml");
    let out = babble(&[
        "render",
        "--episode",
        lonely.join("episode.npz").to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(lonely.join("episode.gif").exists());
}

#[test]
fn bench_planar_reports_one_60_s_check_and_its_solver_sweeps() {
    let out = babble(&["bench", "planar", "--task", "door", "--iterations", "1", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["inner_steps"], 59_950, "{v}");
    assert_eq!(v["locked"], true);
    assert!((v["simulated_s"].as_f64().unwrap() - 59.95).abs() < 1e-9, "{v}");
    let sweeps = v["sweeps_per_step"].as_f64().unwrap();
    assert!((1.0..=100.0).contains(&sweeps), "{v}");
    assert!(v["median_ms"].as_f64().unwrap() > 0.0);
    let bad = babble(&["bench", "planar", "--task", "drawer"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--task must be crank or door"));
}
