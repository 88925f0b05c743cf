//! Property tests of the readers of user files (issue #21): the npz reader and the dataset
//! schema on top of it, and the config loader of every config kind, never panic on any input;
//! they answer `Ok` or an error naming the file. Bounded (a few hundred cases each, a few
//! seconds in all) so that CI runs them on every push.

use std::path::Path;

use babble_lab::configs::KINDS;
use babble_lab::dataset::SequenceSet;
use babble_lab::output::Npz;
use proptest::prelude::*;

#[path = "support/npy.rs"]
mod support;
use support::{npy, npz as write_npz};

/// Dimensions that are small, zero, or near the overflow limits.
fn dim() -> impl Strategy<Value = u64> {
    prop_oneof![0u64..6, Just(1 << 31), Just(1 << 32), Just(1 << 61), Just(1 << 63), Just(u64::MAX)]
}

fn shape() -> impl Strategy<Value = String> {
    prop::collection::vec(dim(), 0..5).prop_map(|dims| match dims.len() {
        0 => "()".to_string(),
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")),
    })
}

fn descr() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec!["<f8", "<f4", "<i8", "<i4", "|u1", "|b1", "<U3", ">f8", "<c16", "|O"])
}

fn entry() -> impl Strategy<Value = (String, Vec<u8>)> {
    let name =
        prop::sample::select(vec!["data", "lengths", "channels", "channel_min", "channel_max", "images"]);
    (name, descr(), shape(), prop::collection::vec(any::<u8>(), 0..96))
        .prop_map(|(n, d, s, bytes)| (n.to_string(), npy(d, &s, &bytes)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any shapes, dtypes and data lengths: `Npz::read` and the dataset schema never panic,
    /// and a refusal names the file.
    #[test]
    fn npz_with_any_header_is_read_or_refused_never_a_panic(entries in prop::collection::vec(entry(), 1..6)) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fuzz.npz");
        write_npz(&path, &entries);
        if let Err(e) = Npz::read(&path) {
            prop_assert!(e.to_string().contains("fuzz.npz"), "{e}");
        }
        if let Err(e) = SequenceSet::read_npz(&path) {
            prop_assert!(e.to_string().contains("fuzz.npz"), "{e}");
        }
    }

    /// A valid dataset archive with bytes overwritten or cut anywhere: never a panic.
    #[test]
    fn a_corrupted_dataset_archive_is_refused_never_a_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.npz");
        valid_dataset(&path);
        let mut bytes = std::fs::read(&path).unwrap();
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        if edits.len() % 2 == 1 {
            bytes.truncate(cut.index(bytes.len()));
        }
        std::fs::write(&path, &bytes).unwrap();
        let _ = SequenceSet::read_npz(&path);
    }
}

fn valid_dataset(path: &Path) {
    use babble_lab::dataset::{Channel, Scaling, Sequence};
    let channels = vec![
        Channel { name: "q1".into(), min: -1.0, max: 1.0 },
        Channel { name: "q2".into(), min: 0.0, max: 2.0 },
    ];
    let scaling = Scaling::new(channels, path).unwrap();
    let sequences = vec![Sequence { values: vec![0.0, 1.0, 0.5, 1.5, -0.5, 0.2], steps: 3 }];
    SequenceSet { scaling, sequences }.write_npz(path).unwrap();
}

/// Values a user might type into any field: numbers at the edges, strings, arrays, tables.
fn toml_value() -> impl Strategy<Value = toml::Value> {
    let leaf = prop_oneof![
        prop::sample::select(vec![
            0.0,
            -1.0,
            1e-300,
            1e308,
            -1e308,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.5,
            3.0
        ])
        .prop_map(toml::Value::Float),
        prop::sample::select(vec![0i64, 1, -1, 2, 7, 100_000_000, i64::MAX, i64::MIN])
            .prop_map(toml::Value::Integer),
        prop::sample::select(vec!["", "x", "crank", "passive", "f16", "gradient_descent"])
            .prop_map(|s| toml::Value::String(s.into())),
        any::<bool>().prop_map(toml::Value::Boolean),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| prop::collection::vec(inner, 0..8).prop_map(toml::Value::Array))
}

/// Replaces the leaf at `path` (indices into sorted keys, depth-first) of `table` with `value`.
fn mutate(table: &mut toml::Table, picks: &[prop::sample::Index], value: toml::Value) {
    let keys: Vec<String> = table.keys().cloned().collect();
    let Some((first, rest)) = picks.split_first() else { return };
    if keys.is_empty() {
        table.insert("extra".into(), value);
        return;
    }
    let key = &keys[first.index(keys.len())];
    match table.get_mut(key) {
        Some(toml::Value::Table(inner)) if !rest.is_empty() => mutate(inner, rest, value),
        Some(slot) => *slot = value,
        None => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Every config kind's default with one or two fields replaced by any value: `check` (the
    /// parse, the value check and the memory budget) never panics, and refuses with the origin.
    #[test]
    fn any_config_value_is_accepted_or_refused_never_a_panic(
        kind in any::<prop::sample::Index>(),
        edits in prop::collection::vec((prop::collection::vec(any::<prop::sample::Index>(), 1..4), toml_value()), 1..3),
    ) {
        let kind = &KINDS[kind.index(KINDS.len())];
        let mut table: toml::Table = toml::from_str(&kind.default_toml()).unwrap();
        for (picks, value) in edits {
            mutate(&mut table, &picks, value);
        }
        let text = toml::to_string(&table).unwrap_or_default();
        if let Err(e) = kind.check(&text, "fuzz.toml") {
            prop_assert!(e.to_string().starts_with("fuzz.toml"), "{e}");
        }
    }

    /// Arbitrary text is never a panic either.
    #[test]
    fn any_text_as_a_config_is_refused_or_accepted_never_a_panic(text in "[a-z_\\[\\]=. 0-9\"\n-]{0,120}") {
        for kind in KINDS {
            let _ = kind.check(&text, "fuzz.toml");
        }
    }
}
