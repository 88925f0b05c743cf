//! Property test of the `babble dynamics` filter (issue #21): any JSON line (vectors of any
//! length, numbers at the edges of f64, wrong types) answers exit 0 with finite numbers only,
//! or exit 2 with one `error:` line naming the line number; never a panic, never `null`.
//! 48 processes of a few milliseconds each.

use std::io::Write;
use std::process::{Command, Stdio};

use proptest::prelude::*;

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-3.0f64..3.0).prop_map(|v| format!("{v}")),
        1 => prop::sample::select(vec!["1e308", "-1e308", "1e300", "1e-320", "0", "-0.0", "1e309", "\"1\"", "null", "[]"])
            .prop_map(str::to_string),
    ]
}

fn vector() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::collection::vec(number(), 7..=7),
        1 => prop::collection::vec(number(), 0..10),
    ]
    .prop_map(|v| format!("[{}]", v.join(",")))
}

fn line() -> impl Strategy<Value = String> {
    (vector(), vector(), vector(), any::<bool>()).prop_map(|(q, qd, tau, extra)| {
        let extra = if extra { "" } else { r#","x":1"# };
        format!(r#"{{"q":{q},"qd":{qd},"tau":{tau}{extra}}}"#)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn any_line_is_answered_with_finite_numbers_or_refused_with_exit_2(lines in prop::collection::vec(line(), 1..4)) {
        let mut child = Command::new(env!("CARGO_BIN_EXE_babble"))
            .arg("dynamics")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all((lines.join("\n") + "\n").as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        prop_assert!(!stdout.contains("null"), "{lines:?}: {stdout}");
        prop_assert!(!stderr.contains("panicked"), "{lines:?}: {stderr}");
        match out.status.code() {
            Some(0) => prop_assert_eq!(stdout.lines().count(), lines.len()),
            Some(2) => prop_assert!(stderr.starts_with("error: line "), "{lines:?}: {stderr}"),
            other => prop_assert!(false, "{lines:?}: exit {other:?}: {stderr}"),
        }
    }
}
