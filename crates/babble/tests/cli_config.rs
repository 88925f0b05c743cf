//! The CLI's contract for configs: a bad config exits 2 and names file, line and field; a good
//! one validates; `--help` lists the commands.

use std::process::Command;

fn babble(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

#[test]
fn unknown_config_field_exits_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("babbling.toml");
    std::fs::write(&path, "count = 3\ncuont = 4\n").unwrap();
    let out = babble(&["config", "check", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&format!("{}:2: field `cuont`", path.display())), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn invalid_value_exits_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("babbling.toml");
    std::fs::write(&path, "count = 0\n").unwrap();
    let out = babble(&["config", "check", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("field `count`"));
}

#[test]
fn shipped_default_config_checks_and_show_prints_it() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/babbling.toml");
    assert_eq!(babble(&["config", "check", root]).status.code(), Some(0));
    let out = babble(&["config", "show", "babbling"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("count = 150"));
}

#[test]
fn help_lists_subcommands_and_unknown_command_is_a_usage_error() {
    let out = babble(&["--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("config"));
    assert_eq!(babble(&["no-such-command"]).status.code(), Some(2));
    assert_eq!(babble(&["--version"]).status.code(), Some(0));
}
