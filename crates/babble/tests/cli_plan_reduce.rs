//! `babble plan` + a scheduler + `babble reduce` gives the same summaries as one `babble
//! reproduce`: the plan's cells run (1) by the generated shell script (`xargs -P 2`) from an
//! output path with a space and an apostrophe, and (2) by Slurm.
//!
//! Slurm: when a Slurm controller answers (`sinfo`; start a single-node one with
//! `sudo tools/slurm-local.sh start`, which needs Debian's `slurm-wlm` and `munge`), the plan is
//! submitted with its own `submit.sh` through the real `sbatch`, the reduce job queued with
//! `--dependency=afterok`, and the test waits for it. Without one (CI runners have no Slurm),
//! the fallback runs what slurmd would: each array task runs a *copy* of `jobs.slurm` from
//! another folder (slurmd runs `<spool>/job<id>/slurm_script`, so `$0` names the spool copy, not
//! the plan folder) with `SLURM_ARRAY_TASK_ID` set, then a copy of `reduce.slurm`.
//! `BABBLE_TEST_SLURM=1` makes a missing Slurm a failure instead.
//!
//! It runs the quick fig2.6 crank cells (one seed, 5 cells) three times: about 2 min on 2 cores.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const RUN: [&str; 6] = ["fig2.6", "--quick", "--seeds", "1", "--cells", "crank/"];

fn plan(out: &Path, format: &str) {
    let o = out.to_str().unwrap();
    let mut args = vec!["plan"];
    args.extend(RUN);
    args.extend(["--format", format, "--out", o]);
    let res = babble(&args);
    assert!(res.status.success(), "{}", stderr(&res));
}

fn summary(root: &Path) -> String {
    std::fs::read_to_string(root.join("fig2.6/summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
}

fn direct(dir: &Path) -> String {
    let direct = dir.join("direct");
    let mut args = vec!["reproduce"];
    args.extend(RUN);
    args.extend(["--jobs", "1", "--json", "--out", direct.to_str().unwrap()]);
    let out = babble(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    summary(&direct)
}

#[test]
fn plan_scripts_use_absolute_paths_slurm_limits_and_a_dependent_reduce_job() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    plan(&out, "slurm");
    let jobs = std::fs::read_to_string(out.join("plan/jobs.slurm")).unwrap();
    assert!(!jobs.contains("$0") && !jobs.contains("dirname"), "{jobs}");
    assert!(jobs.contains(&out.join("plan/commands.txt").display().to_string()), "{jobs}");
    assert!(jobs.contains("#SBATCH --array=1-5\n"), "{jobs}");
    let time = jobs.lines().find_map(|l| l.strip_prefix("#SBATCH --time=")).expect("--time");
    assert!(time.starts_with("0-0") && time.ends_with(":00"), "{time}");
    assert!(jobs.lines().any(|l| l.starts_with("#SBATCH --mem=") && l.ends_with('M')), "{jobs}");
    let submit = std::fs::read_to_string(out.join("plan/submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
    let reduce = std::fs::read_to_string(out.join("plan/reduce.slurm")).unwrap();
    assert!(reduce.contains(&format!("reduce {}", out.display())), "{reduce}");
    let commands = std::fs::read_to_string(out.join("plan/commands.txt")).unwrap();
    assert!(commands.lines().all(|l| l.starts_with(env!("CARGO_BIN_EXE_babble"))), "{commands}");
}

/// The Slurm config of a running controller, if any (`SLURM_CONF`, else the one
/// `tools/slurm-local.sh` writes).
fn slurm_conf() -> Option<PathBuf> {
    let conf = std::env::var_os("SLURM_CONF")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/babble-slurm/slurm.conf"));
    let up = Command::new("sinfo").arg("-h").env("SLURM_CONF", &conf).output().ok()?;
    (up.status.success() && !up.stdout.is_empty()).then_some(conf)
}

/// Submits the plan through `sbatch` and waits for its reduce job to end.
fn run_on_slurm(plan_dir: &Path, conf: &Path) {
    let submit =
        Command::new("bash").arg(plan_dir.join("submit.sh")).env("SLURM_CONF", conf).output().unwrap();
    assert!(submit.status.success(), "{}", stderr(&submit));
    let text = String::from_utf8_lossy(&submit.stdout).into_owned();
    let reduce_id = text.split_whitespace().last().unwrap().to_string();
    let start = Instant::now();
    loop {
        let q = Command::new("squeue")
            .args(["-h", "-j", &reduce_id, "-o", "%r"])
            .env("SLURM_CONF", conf)
            .output()
            .unwrap();
        let reason = String::from_utf8_lossy(&q.stdout).trim().to_string();
        if reason.is_empty() {
            break;
        }
        if reason.contains("DependencyNeverSatisfied") {
            let _ = Command::new("scancel").arg(&reduce_id).env("SLURM_CONF", conf).status();
            let logs: Vec<String> = std::fs::read_dir(plan_dir.join("logs"))
                .unwrap()
                .flatten()
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect();
            panic!("a cell task failed, reduce will never run; logs:\n{}", logs.join("\n"));
        }
        assert!(start.elapsed() < Duration::from_secs(900), "reduce job {reduce_id} still queued");
        std::thread::sleep(Duration::from_secs(2));
    }
}

/// Runs the plan as slurmd would, from spool-like copies of its scripts.
fn run_like_slurmd(plan_dir: &Path, spool: &Path, tasks: usize) {
    std::fs::create_dir_all(spool).unwrap();
    let script = spool.join("slurm_script");
    std::fs::copy(plan_dir.join("jobs.slurm"), &script).unwrap();
    for task in 1..=tasks {
        let out = Command::new("bash")
            .arg(&script)
            .current_dir(spool)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .output()
            .unwrap();
        assert!(out.status.success(), "task {task}: {}", stderr(&out));
    }
    std::fs::copy(plan_dir.join("reduce.slurm"), &script).unwrap();
    let out = Command::new("bash").arg(&script).current_dir(spool).output().unwrap();
    assert!(out.status.success(), "reduce: {}", stderr(&out));
}

#[test]
fn plan_run_by_xargs_from_a_quoted_path_and_by_slurm_equals_reproduce() {
    let dir = tempfile::tempdir().unwrap();
    let expected = direct(dir.path());

    // (1) The shell script from a path with a space and an apostrophe.
    let shell = dir.path().join("it's a run").join("planned");
    plan(&shell, "shell");
    let commands = std::fs::read_to_string(shell.join("plan/commands.txt")).unwrap();
    assert_eq!(commands.lines().count(), 5, "one command per crank condition");
    let run = Command::new("bash").arg(shell.join("plan/run.sh")).env("JOBS", "2").output().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(summary(&shell), expected);
    assert!(shell.join("report.md").exists());

    // (2) Slurm: the real sbatch when a controller answers, else slurmd's spool copies.
    let slurm = dir.path().join("slurm run");
    plan(&slurm, "slurm");
    match slurm_conf() {
        Some(conf) => run_on_slurm(&slurm.join("plan"), &conf),
        None => {
            assert!(
                std::env::var_os("BABBLE_TEST_SLURM").is_none(),
                "BABBLE_TEST_SLURM is set but no Slurm answers"
            );
            run_like_slurmd(&slurm.join("plan"), &dir.path().join("spool/job00001"), 5);
        }
    }
    assert_eq!(summary(&slurm), expected);
    assert!(slurm.join("report.md").exists());
}
