//! `babble record`: the full-size runs on record as the verdict summary of docs/results.md,
//! printed or written between its marker lines (a file without them is refused, unchanged).

use std::path::Path;
use std::process::{Command, Output};

fn babble(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).current_dir(dir).args(args).output().expect("run babble")
}

#[test]
fn record_prints_the_repository_runs_and_refuses_a_file_without_markers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = babble(&root, &["record"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("At full size (") && text.contains("ch2-passive-rich"), "{text}");
    assert!(text.contains("| fig2.6 | ch2-passive-rich ("), "{text}");

    let tmp = tempfile::tempdir().unwrap();
    let empty = babble(tmp.path(), &["record", "runs"]);
    let text = String::from_utf8_lossy(&empty.stdout);
    assert!(
        text.contains("0 run(s) on record in `runs`") && text.contains("for 18 of 18 experiments"),
        "{text}"
    );

    let file = tmp.path().join("results.md");
    std::fs::write(&file, "# results\n").unwrap();
    let refused = babble(tmp.path(), &["record", "runs", "--write", "results.md"]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("results.md"), "{refused:?}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "# results\n");
}
