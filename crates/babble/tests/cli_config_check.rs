//! `babble config check` runs the validation the commands run (issue #21): every value the
//! issue found "valid" although `babble sim` then failed is refused with exit 2 naming file and
//! field, every shipped config in `configs/` checks without `--kind`, and the reproduce and
//! run-cell inputs that used to exit 0 or 1 are usage errors.

use std::path::Path;
use std::process::{Command, Output};

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn check_text(dir: &Path, name: &str, text: &str) -> Output {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    babble(&["config", "check", path.to_str().unwrap()])
}

#[test]
fn sim_values_the_simulator_cannot_run_are_refused_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let crank = "[mechanism]\ntype = \"crank\"\ndiameter = 0.3\ncentre = [0.25, -0.2, -0.25]\naxis = [0.0, 0.0, 0.0]\n";
    let cases = [
        ("[sim]\ndt = 0.0\n", "sim.dt"),
        ("[sim]\ndt = -0.001\n", "sim.dt"),
        ("[sim]\ndt = nan\n", "sim.dt"),
        ("[sim]\ndt = inf\n", "sim.dt"),
        ("[sim]\nsolver_iterations = 0\n", "sim.solver_iterations"),
        ("[gains]\np = [1000.0, 1000.0]\n", "gains.p"),
        ("[gains]\ntorque_limit = [-1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n", "gains.torque_limit"),
        ("initial_q = [nan, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n", "initial_q"),
        (crank, "mechanism.axis"),
    ];
    for (text, field) in cases {
        let out = check_text(dir.path(), "sim_case.toml", text);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains("sim_case.toml") && err.contains(&format!("field `{field}`")), "{text}: {err}");
        // The command refuses the same file the same way, before writing anything.
        let run = dir.path().join("run");
        let sim = babble(&[
            "sim",
            "--config",
            dir.path().join("sim_case.toml").to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
        ]);
        assert_eq!(sim.status.code(), Some(2), "{text}: {}", stderr(&sim));
        assert!(!run.exists(), "{text}: sim wrote {}", run.display());
    }
}

#[test]
fn an_unknown_field_inside_schedule_control_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = check_text(
        dir.path(),
        "sim.toml",
        "[[schedule]]\nat = 0.0\n[schedule.control]\nmode = \"passive\"\ntarget = [0.0]\n",
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("target"), "{err}");
    let ok = check_text(
        dir.path(),
        "sim.toml",
        "[[schedule]]\nat = 0.0\n[schedule.control]\nmode = \"passive\"\n",
    );
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
}

#[test]
fn every_shipped_config_checks_without_kind() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let out = babble(&["config", "check", path.to_str().unwrap()]);
            assert_eq!(out.status.code(), Some(0), "{}: {}", path.display(), stderr(&out));
            n += 1;
        }
    }
    assert!(n >= 4, "configs/ holds babbling, sim, sim_crank and training");
    let training = dir.join("training.toml");
    let out = babble(&["config", "check", "--kind", "training", training.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

fn assert_usage(out: &Output, needle: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(needle) && !err.contains("panicked"), "`{needle}` not in {err}");
}

#[test]
fn reproduce_inputs_that_select_nothing_are_usage_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = out.to_str().unwrap();
    assert_usage(&babble(&["reproduce", "fig2.6", "--quick", "--seeds", "0", "--out", o]), "--seeds");
    assert_usage(&babble(&["reproduce", "fig2.6", "--quick", "--cells", "zzz/", "--out", o]), "zzz/");
    assert_usage(&babble(&["plan", "fig2.6", "--quick", "--seeds", "0", "--out", o]), "--seeds");
    assert!(!out.exists(), "refused runs leave no folder");
    // run-cell in a planned folder with a cell it does not have.
    assert!(babble(&["plan", "fig2.6", "--quick", "--seeds", "1", "--out", o]).status.success());
    assert_usage(&babble(&["run-cell", "--out", o, "fig2.6", "crank/zzz"]), "no cell `crank/zzz`");
    assert_usage(&babble(&["run-cell", "--out", o, "fig9.9", "x"]), "unknown experiment `fig9.9`");
    let missing = dir.path().join("none");
    assert_usage(&babble(&["run-cell", "--out", missing.to_str().unwrap(), "fig2.6", "x"]), "reproduce.json");
}

#[test]
fn resume_refuses_a_folder_of_another_experiment_or_reading_and_leaves_it_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = out.to_str().unwrap();
    assert!(babble(&["plan", "fig2.6", "--quick", "--seeds", "1", "--out", o]).status.success());
    let before = std::fs::read_to_string(out.join("reproduce.json")).unwrap();
    assert_usage(
        &babble(&["reproduce", "fig3.13", "--quick", "--seeds", "1", "--resume", o]),
        "holds a run of fig2.6",
    );
    assert_eq!(std::fs::read_to_string(out.join("reproduce.json")).unwrap(), before);
    assert_usage(
        &babble(&["reproduce", "fig2.6", "--quick", "--seeds", "2", "--resume", o]),
        "seeds = Some(1)",
    );
    // A run of one joint-model reading is not resumed under the other (the cells of both
    // would share one folder), and the refusal leaves its settings as they were.
    let literal = dir.path().join("literal");
    let l = literal.to_str().unwrap();
    let plan = ["plan", "fig2.6", "--quick", "--seeds", "1", "--joint-model", "literal", "--out", l];
    assert!(babble(&plan).status.success());
    let before = std::fs::read_to_string(literal.join("reproduce.json")).unwrap();
    assert_usage(
        &babble(&["reproduce", "fig2.6", "--quick", "--seeds", "1", "--resume", l]),
        "joint model literal",
    );
    assert_eq!(std::fs::read_to_string(literal.join("reproduce.json")).unwrap(), before);
    // Nor is it planned again under the other reading.
    assert_usage(&babble(&["plan", "fig2.6", "--quick", "--seeds", "1", "--out", l]), "joint model literal");
    assert_eq!(std::fs::read_to_string(literal.join("reproduce.json")).unwrap(), before);
    assert!(babble(&plan).status.success(), "the same plan again is fine");
}

#[test]
fn a_second_run_into_a_locked_folder_is_refused_naming_the_holder_and_a_dead_holder_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    std::fs::create_dir_all(&out).unwrap();
    let o = out.to_str().unwrap();
    // A live holder: a process of ours that sleeps while the second run starts.
    let mut holder = Command::new("sleep").arg("60").spawn().unwrap();
    std::fs::write(out.join(".lock"), format!("{}\n", holder.id())).unwrap();
    let reproduce = babble(&["reproduce", "fig2.6", "--quick", "--seeds", "1", "--out", o]);
    assert_usage(&reproduce, &format!("pid {}", holder.id()));
    assert!(!out.join("reproduce.json").exists(), "the refused run wrote nothing");
    let data = dir.path().join("d");
    assert!(babble(&["babble", "--count", "1", "--out", data.to_str().unwrap()]).status.success());
    let npz = data.join("babbling.npz");
    let train =
        |out: &str| babble(&["train", "--data", npz.to_str().unwrap(), "--iterations", "2", "--out", out]);
    assert_usage(&train(o), &format!("pid {}", holder.id()));
    assert!(!out.join("config.toml").exists(), "the refused run wrote nothing");
    holder.kill().unwrap();
    holder.wait().unwrap();
    // The holder is gone: its lock is stale and taken over; the run removes it when done.
    let res = train(o);
    assert_eq!(res.status.code(), Some(0), "{}", stderr(&res));
    assert!(out.join("config.toml").exists() && !out.join(".lock").exists());
}

#[test]
fn train_refuses_a_checkpoint_of_other_data_and_resumes_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let make = |name: &str, seed: &str| {
        let d = dir.path().join(name);
        assert!(
            babble(&["babble", "--count", "1", "--seed", seed, "--out", d.to_str().unwrap()])
                .status
                .success()
        );
        d.join("babbling.npz")
    };
    let (a, b) = (make("a", "0"), make("b", "1"));
    let config = dir.path().join("training.toml");
    std::fs::write(&config, "max_iterations = 2\ncheckpoint_every = 1\nlog_every = 1\n").unwrap();
    let run = dir.path().join("run");
    let train = |data: &Path, iterations: &str| {
        babble(&[
            "train",
            "--data",
            data.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--iterations",
            iterations,
            "--out",
            run.to_str().unwrap(),
        ])
    };
    let first = train(&a, "2");
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    assert!(run.join("checkpoint/inputs.json").exists());
    let written = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert_usage(&train(&b, "3"), "other data");
    assert_eq!(std::fs::read_to_string(run.join("config.toml")).unwrap(), written, "nothing rewritten");
    // The same data with a higher cap resumes.
    let resumed = train(&a, "3");
    assert_eq!(resumed.status.code(), Some(0), "{}", stderr(&resumed));
    assert!(
        String::from_utf8_lossy(&resumed.stdout).starts_with("3 iterations"),
        "{}",
        String::from_utf8_lossy(&resumed.stdout)
    );
}

#[cfg(unix)]
#[test]
fn every_file_of_a_train_run_and_an_autoencoder_is_written_0644_under_umask_022() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let model = dir.path().join("ae");
    let script = format!(
        "umask 022 && {exe} babble --count 1 --out {d} && {exe} train --data {d}/babbling.npz --iterations 2 --out {r}",
        exe = env!("CARGO_BIN_EXE_babble"),
        d = dir.path().join("d").display(),
        r = run.display()
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    babble_nn::autoencoder::Autoencoder::new(Default::default()).unwrap().save(&model).unwrap();
    // The autoencoder was saved by this process: compare with a file it writes plainly.
    std::fs::write(dir.path().join("plain"), "x").unwrap();
    let plain = std::fs::metadata(dir.path().join("plain")).unwrap().permissions().mode() & 0o777;
    let weights = model.join("autoencoder.safetensors");
    assert_eq!(
        std::fs::metadata(&weights).unwrap().permissions().mode() & 0o777,
        plain,
        "{}",
        weights.display()
    );
    let mut stack = vec![run, dir.path().join("d")];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let (path, meta) = (e.path(), e.metadata().unwrap());
            if meta.is_dir() {
                stack.push(path);
            } else {
                assert_eq!(meta.permissions().mode() & 0o777, 0o644, "{}", path.display());
                files += 1;
            }
        }
    }
    assert!(files >= 6, "{files} files");
}

#[test]
fn plan_with_an_explore_config_stores_it_resolved_and_refuses_a_bad_field_by_name() {
    // Figure 2.12's set-up (issue #22) reaches the cells through the run's settings.
    let dir = tempfile::tempdir().unwrap();
    let earlier = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/explore_earlier.toml");
    let out = dir.path().join("run");
    let ok = babble(&[
        "plan",
        "fig2.12",
        "--quick",
        "--config",
        earlier.to_str().unwrap(),
        "--format",
        "shell",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    let settings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reproduce.json")).unwrap()).unwrap();
    let explore = &settings["configs"]["explore"];
    assert_eq!(explore["teacher_ratio"], 0.5, "{settings}");
    assert_eq!(explore["planar"]["stiff_joints"], false, "{settings}");
    assert_eq!(explore["exploration"]["sigma2"], 15.0, "defaults filled in: {settings}");
    let bad = dir.path().join("explore_bad.toml");
    std::fs::write(&bad, "[exploration]\nunits = \"kelvin\"\n").unwrap();
    let res = babble(&[
        "plan",
        "fig2.12",
        "--quick",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(res.status.code(), Some(2), "{}", stderr(&res));
    let err = stderr(&res);
    assert!(err.contains("explore_bad.toml") && err.contains("exploration.units"), "{err}");
}
