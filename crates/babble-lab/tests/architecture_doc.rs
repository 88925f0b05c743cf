//! ARCHITECTURE.md names only paths that exist: every backticked `crates/...`, `tools/...`,
//! `configs/...`, `docs/...` or `.ci/...` path in it is a file or folder of the repository.

use std::path::Path;

#[test]
fn every_path_architecture_md_names_exists() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md at the root");
    let prefixes = ["crates/", "tools/", "configs/", "docs/", ".ci/"];
    let named: Vec<&str> = text
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|s| prefixes.iter().any(|p| s.starts_with(p)) && !s.contains(' '))
        .collect();
    assert!(
        named.len() > 40,
        "only {} paths found: is the file's format still backticked paths?",
        named.len()
    );
    let missing: Vec<&&str> = named.iter().filter(|p| !root.join(p).exists()).collect();
    assert!(missing.is_empty(), "ARCHITECTURE.md names paths that do not exist: {missing:?}");
    // Every crate of the workspace has its section.
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(text.contains(&format!("### `crates/{name}/`")), "no section for crates/{name}");
    }
}
