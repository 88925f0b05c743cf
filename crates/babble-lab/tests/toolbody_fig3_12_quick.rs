//! The quick chapter-3 generation figures end to end, sharing one pipeline run (fig3.12 alone
//! took 21 s on 2 idle cores; the other figures reuse its cached trials, fig3.5 adds its own
//! st = 8 trials; the nine tests took 47-72 s on 2 cores busy with other runs):
//! the motions generated from an initial state and a target image (eq. 3.4), executed in the
//! tabletop world, bring the object toward the target more often than motions from a random
//! training code (fig3.12); the twins of the teaching data branch in Cs only after a few steps
//! (fig3.8); Ce(0) separates pulling from swinging (fig3.9); the cluster rows of Figures 3.5, 3.7
//! and 3.9 score trained and untrained tools apart; every figure and GIF is written; Figure 3.13
//! scores the one autoencoder the other figures encode with.

use std::path::Path;
use std::sync::OnceLock;

use babble_lab::experiments::registry;
use babble_lab::output::read_json;
use babble_lab::reproduce::{Settings, Silent, run_experiments};
use serde_json::Value;

const TOOLS: [&str; 7] = ["I", "T", "L", "RL", "J", "|-", "C"];

/// One quick run of every generation figure, shared by the tests of this file.
fn run() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let ids: Vec<String> =
            ["fig3.5", "fig3.6", "fig3.7", "fig3.8", "fig3.9", "fig3.11", "fig3.12", "fig3.13"]
                .iter()
                .map(|s| s.to_string())
                .collect();
        run_experiments(&registry(), &Settings::new(true, None, ids.clone()), dir.path(), 2, &Silent)
            .unwrap();
        dir
    })
    .path()
}

fn summary(id: &str) -> Value {
    read_json(&run().join(id).join("summary.json")).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn figure_3_13_scores_the_autoencoder_that_figure_3_12_encodes_with() {
    let cache = run().join("cache");
    let autoencoders: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.contains("autoencoder"))
        .collect();
    assert_eq!(autoencoders.len(), 1, "one trained autoencoder in the run's cache: {autoencoders:?}");
    assert!(autoencoders[0].starts_with("ch3-autoencoder-"), "{autoencoders:?}");
    let training: Value = read_json(&cache.join(&autoencoders[0]).join("training.json")).unwrap();
    let s = summary("fig3.13");
    assert_eq!(s["training_seconds"], training["seconds"], "fig3.13 reports that artefact's training");
    assert!(num(&s["trained_mse"]) < num(&s["mean_image_baseline"]["trained_mse"]));
}

#[test]
fn inferred_motions_approach_the_target_more_often_than_random_codes() {
    let s = summary("fig3.12");
    for tool in TOOLS {
        for n in 1..=5 {
            let v = num(&s["tools"][tool][format!("within_{n}d")]);
            assert!((0.0..=1.0).contains(&v), "{tool} within_{n}d = {v}");
        }
    }
    let (ours, chance) = (num(&s["toward_target"]), num(&s["baseline_toward_target"]));
    assert!(s["moved_targets"].as_u64().unwrap() >= 20, "too few moved targets: {}", s["moved_targets"]);
    assert!(ours > chance, "toward the target: inferred {ours}, random code {chance}");
    assert!(s["trained_within_2d"].is_f64() && s["untrained_within_2d"].is_f64());
}

#[test]
fn episode_gifs_show_initial_target_and_executed_motion() {
    let dir = run().join("fig3.12").join("episodes");
    let gifs: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(gifs.len(), 2 * TOOLS.len(), "{gifs:?}");
    for g in &gifs {
        let bytes = std::fs::read(g).unwrap();
        assert_eq!(&bytes[..6], b"GIF89a", "{g:?}");
        // 30 frames of 4 panels, 1,292 x 240: far more than one frame's worth of bytes.
        assert!(bytes.len() > 30_000, "{g:?}: {} bytes", bytes.len());
    }
    assert!(run().join("fig3.6").join("episodes").read_dir().unwrap().count() >= TOOLS.len());
}

#[test]
fn grasp_positions_are_counted_per_tool_and_object_position() {
    let s = summary("fig3.6");
    let mut grasped = 0.0;
    for tool in TOOLS {
        let t = &s["tools"][tool];
        let motions = t["close"]["motions"].as_u64().unwrap() + t["away"]["motions"].as_u64().unwrap();
        assert_eq!(motions, 8, "{tool}: Ch3Config::quick tests 8 grasping motions per tool");
        for side in ["close", "away"] {
            let f = &t[side];
            let total = num(&f["top"]) + num(&f["bottom"]) + num(&f["no_grasp"]);
            assert!((total - 1.0).abs() < 1e-9, "{tool} {side}: fractions sum to {total}");
            grasped += 1.0 - num(&f["no_grasp"]);
        }
        assert!(t["rule_holds"].is_boolean());
        let png =
            run().join("fig3.6").join(format!("fig3_6_{}.png", if tool == "|-" { "sidebar" } else { tool }));
        assert!(png.exists(), "{png:?}");
    }
    assert!(grasped > 0.0, "no generated motion grasped a tool");
}

#[test]
fn teaching_twins_branch_in_cs_only_after_the_first_steps() {
    let s = summary("fig3.8");
    assert_eq!(s["pairs"].as_u64(), Some(56), "7 tools x 8 grasping test motions");
    let (n, branching) = (num(&s["training_pairs"]), num(&s["training_pairs_branching"]));
    assert_eq!(n, 128.0, "64 grasping motions of I and of T");
    // Twins share Cs(0) (frozen body model) and differ only in Ce(0), which reaches Cs through
    // a tau-20 group: Cs moves apart, but not at once.
    assert!(branching >= n / 2.0, "{branching} of {n} teaching twins branch");
    let step = num(&s["training_codes_mean_branch_step"]);
    assert!((2.0..29.0).contains(&step), "mean branching step {step}");
}

#[test]
fn ce0_separates_pulling_from_swinging_better_than_chance() {
    let s = summary("fig3.9");
    assert_eq!(s["points"].as_u64(), Some(56));
    let (ce, chance) = (num(&s["ce0_nearest_centroid_accuracy_all"]), num(&s["chance_all"]));
    assert!(ce > chance, "Ce(0) nearest-centroid accuracy {ce}, chance {chance}");
    let f = num(&s["features_nearest_centroid_accuracy_all"]);
    assert!((0.0..=1.0).contains(&f));
}

#[test]
fn the_cluster_figures_score_trained_and_untrained_tools_apart() {
    for (id, rows) in [("fig3.5", 5), ("fig3.7", 5), ("fig3.9", 6)] {
        let o: babble_lab::reproduce::ExperimentOutcome =
            read_json(&run().join(id).join("outcome.json")).unwrap();
        assert_eq!(o.reduced.claims.len(), rows, "{id}: {:?}", o.reduced.claims);
        let code = &o.reduced.claims[0];
        assert!(
            code.test.starts_with("trained: ") && code.test.contains("; untrained: "),
            "{id}: {}",
            code.test
        );
        assert!(code.ours.contains("trained: ") && code.ours.contains("untrained: "), "{id}: {}", code.ours);
    }
    for id in ["fig3.5", "fig3.7"] {
        let s = summary(id);
        let (t, u) = (&s["trained"], &s["untrained"]);
        assert_eq!(
            t["motions"].as_u64().unwrap() + u["motions"].as_u64().unwrap(),
            s["points"].as_u64().unwrap()
        );
        assert!((0.0..=1.0).contains(&num(&t["features"])) && (0.0..=1.0).contains(&num(&u["code"])), "{s}");
    }
}

#[test]
fn every_tool_has_a_ce0_centre_in_the_pca() {
    let s = summary("fig3.11");
    let ratios: Vec<f64> = s["contribution_ratios"].as_array().unwrap().iter().map(num).collect();
    assert!((ratios.iter().sum::<f64>() - 1.0).abs() < 1e-6, "contribution ratios {ratios:?}");
    for tool in TOOLS {
        let pcs = s["tools"][tool]["pcs"].as_array().unwrap();
        assert!(pcs.len() >= 4 && pcs.iter().all(|v| num(v).is_finite()), "{tool}: {pcs:?}");
    }
}

#[test]
fn every_generation_figure_row_names_its_test_and_p() {
    for id in ["fig3.5", "fig3.6", "fig3.7", "fig3.8", "fig3.9", "fig3.11", "fig3.12"] {
        let o: babble_lab::reproduce::ExperimentOutcome =
            read_json(&run().join(id).join("outcome.json")).unwrap();

        assert!(!o.reduced.claims.is_empty(), "{id}: no claim");
        for c in &o.reduced.claims {
            assert!(!c.test.starts_with("none"), "{id}: `{}` has no test: {}", c.claim, c.test);
            assert!(c.test.contains("p = ") || c.test.contains("no test"), "{id}: {}", c.test);
            assert!(c.rule.contains("partly"), "{id}: the rule states its partly answer: {}", c.rule);
        }
    }
}
