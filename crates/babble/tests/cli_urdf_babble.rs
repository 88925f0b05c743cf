//! Babbling an arm the user brings (`babble babble --urdf FILE [--ee LINK]`) and training on
//! it: the channels and their ranges come from the URDF's joints, limits and efforts, the same
//! seed gives the same data, `babble train` sizes the network's IO group to the data, and
//! a URDF whose end effector is ambiguous is refused listing the leaves (exit 2).
//!
//! The arm is babble's own `gripper_arm.urdf` (`babble-sim/tests/urdf/`): four revolute joints
//! and two prismatic fingers off the chain to `hand`, shaped like the Panda.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use babble_lab::dataset::SequenceSet;

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn gripper_arm() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../babble-sim/tests/urdf/gripper_arm.urdf")
}

fn babble_gripper(out: &Path, seed: &str) -> SequenceSet {
    let urdf = gripper_arm();
    let args = ["babble", "--urdf", urdf.to_str().unwrap(), "--ee", "hand", "--count", "10", "--seed", seed];
    let run = babble(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    SequenceSet::read_npz(&out.join("babbling.npz")).unwrap()
}

#[test]
fn a_urdf_arm_babbles_with_its_own_channels_and_trains() {
    let dir = tempfile::tempdir().unwrap();
    let set = babble_gripper(&dir.path().join("a"), "3");
    // 4 moving joints (the fingers are held): 4 angles, 4 velocities, 4 torques, 3 EE = 15.
    let names: Vec<&str> = set.scaling.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), 15);
    assert_eq!((names[0], names[4], names[8], names[12], names[14]), ("q1", "qd1", "tau1", "ee_x", "ee_z"));
    assert_eq!((set.sequences.len(), set.sequences[0].steps), (10, 30));
    // gripper_arm.urdf: joint4 limits [-3.07, -0.07] (the simulator keeps it inside), effort 87.
    let q4 = &set.scaling.channels[3];
    assert_eq!((q4.min, q4.max), (-3.07, -0.07));
    assert_eq!((set.scaling.channels[8].min, set.scaling.channels[8].max), (-87.0, 87.0));
    let moved = set.sequences.iter().any(|s| s.values.chunks(15).any(|r| (r[0] - s.values[0]).abs() > 0.1));
    assert!(moved, "babbling moves joint 1");

    let same = babble_gripper(&dir.path().join("b"), "3");
    assert_eq!(same.sequences, set.sequences, "same seed, same data");
    assert_ne!(babble_gripper(&dir.path().join("c"), "4").sequences, set.sequences);

    let npz = dir.path().join("a/babbling.npz");
    let train = dir.path().join("train");
    let out = babble(&[
        "train",
        "--data",
        npz.to_str().unwrap(),
        "--iterations",
        "200",
        "--optimizer",
        "adam",
        "--lr",
        "1e-3",
        "--out",
        train.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(train.join("model/model.json")).unwrap()).unwrap();
    assert_eq!(spec["groups"][0]["size"], 15, "IO group sized to the data: {spec}");
    let curve = std::fs::read_to_string(train.join("learning_curve.csv")).unwrap();
    let mse: Vec<f64> = curve.lines().skip(1).filter_map(|l| l.split(',').nth(1)?.parse().ok()).collect();
    // Logged every 100 iterations (the training config's default) and at the end.
    assert!(mse.len() >= 2 && mse[mse.len() - 1] < mse[0], "training lowers the error: {curve}");
}

#[test]
fn an_ambiguous_end_effector_is_refused_listing_the_leaves() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = gripper_arm();
    let out = babble(&[
        "babble",
        "--urdf",
        urdf.to_str().unwrap(),
        "--count",
        "1",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("`leftfinger`") && err.contains("`rightfinger`") && err.contains("--ee"), "{err}");
    let out = babble(&["babble", "--ee", "hand", "--count", "1", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("an end-effector link needs a `urdf`"), "{}", stderr(&out));
}

#[test]
fn sim_runs_a_urdf_arm_with_a_config_sized_to_its_joints() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = gripper_arm();
    let config = dir.path().join("sim_gripper.toml");
    std::fs::write(
        &config,
        "initial_q = [0.0, 0.3, 0.0, -1.5]\nduration = 1.0\n\n[[schedule]]\nat = 0.0\n[schedule.control]\n\
         mode = \"pd\"\ntarget = [0.5, 0.0, 0.2, -1.0]\n\n[gains]\np = [200.0, 200.0, 100.0, 50.0]\nd = [20.0, 20.0, 10.0, 5.0]\n",
    )
    .unwrap();
    let run = dir.path().join("run");
    let args =
        ["sim", "--config", config.to_str().unwrap(), "--urdf", urdf.to_str().unwrap(), "--ee", "hand"];
    let out = babble(&[&args[..], &["--out", run.to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let npz = babble_lab::output::Npz::read(&run.join("episode.npz")).unwrap();
    let q = npz.get("q").unwrap();
    assert_eq!(q.shape, vec![11, 4], "1 s every 0.1 s of 4 joints");
    let last = &q.data[40..44];
    assert!((last[0] - 0.5).abs() < 0.1, "joint 1 is driven towards its 0.5 rad target: {last:?}");

    // The shipped arm's 7-joint default pose does not fit this arm: a usage error naming both.
    let seven = dir.path().join("sim.toml");
    std::fs::write(&seven, "duration = 0.2\n").unwrap();
    let args = ["sim", "--config", seven.to_str().unwrap(), "--urdf", urdf.to_str().unwrap(), "--ee", "hand"];
    let out = babble(&[&args[..], &["--out", dir.path().join("r2").to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("sim.toml") && err.contains("has 4 joints") && err.contains("expected 4"), "{err}");
}
