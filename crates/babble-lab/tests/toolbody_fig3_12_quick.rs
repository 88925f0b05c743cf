//! Figure 3.12's quick run end to end (21 s on 2 idle cores; 79-116 s when shared at load 8):
//! the motions generated from an initial state and a target image
//! (eq. 3.4), executed in the tabletop world, bring the object toward the target more often
//! than motions from a random training code, and the summary carries the Figure 3.12 keys.

use babble_lab::experiments::registry;
use babble_lab::output::read_json;
use babble_lab::reproduce::{Silent, run_experiments};
use serde_json::Value;

#[test]
fn inferred_motions_approach_the_target_more_often_than_random_codes() {
    let dir = tempfile::tempdir().unwrap();
    run_experiments(&registry(), &["fig3.12".to_string()], true, None, dir.path(), 2, &Silent).unwrap();
    let s: Value = read_json(&dir.path().join("fig3.12").join("summary.json")).unwrap();
    for tool in ["I", "T", "L", "RL", "J", "|-", "C"] {
        for n in 1..=5 {
            let v = s["tools"][tool][format!("within_{n}d")].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&v), "{tool} within_{n}d = {v}");
        }
    }
    let (ours, chance) =
        (s["toward_target"].as_f64().unwrap(), s["baseline_toward_target"].as_f64().unwrap());
    assert!(s["moved_targets"].as_u64().unwrap() >= 20, "too few moved targets: {}", s["moved_targets"]);
    assert!(ours > chance, "toward the target: inferred {ours}, random code {chance}");
    assert!(s["trained_within_2d"].is_f64() && s["untrained_within_2d"].is_f64());
}
