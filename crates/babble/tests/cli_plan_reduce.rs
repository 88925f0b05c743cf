//! `babble plan` + any scheduler + `babble reduce` gives the same summaries as one `babble
//! reproduce`: the plan's cells are run here by the generated shell script (`xargs -P 2`).
//!
//! It trains the quick fig2.6 (one seed, crank and door) twice: about 80 s on 2 cores.

use std::process::Command;

fn babble(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

#[test]
fn plan_run_by_xargs_then_reduce_equals_reproduce() {
    let dir = tempfile::tempdir().unwrap();
    let (planned, direct) = (dir.path().join("planned"), dir.path().join("direct"));
    let (p, d) = (planned.to_str().unwrap(), direct.to_str().unwrap());
    let out = babble(&["plan", "fig2.6", "--quick", "--seeds", "1", "--format", "shell", "--out", p]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let commands = std::fs::read_to_string(planned.join("plan/commands.txt")).unwrap();
    assert_eq!(commands.lines().count(), 10, "one command per task (crank, door) and condition");
    let run = Command::new("bash").arg(planned.join("plan/run.sh")).env("JOBS", "2").output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let out =
        babble(&["reproduce", "fig2.6", "--quick", "--seeds", "1", "--jobs", "1", "--json", "--out", d]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |root: &std::path::Path| std::fs::read_to_string(root.join("fig2.6/summary.json")).unwrap();
    assert_eq!(read(&planned), read(&direct));
    assert!(planned.join("report.md").exists() && direct.join("report.html").exists());
}
