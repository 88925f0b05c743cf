//! The CLI's contract for training: `bench mtrnn` times the precision of products it is asked
//! for and says which; `train --products` reaches the run's recorded config; a bad precision
//! is refused naming the value (exit 2).

use std::process::{Command, Output};

fn babble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_babble")).args(args).output().expect("run babble")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn bench_mtrnn_reports_the_products_it_timed() {
    for products in ["f32", "f64"] {
        let out = babble(&[
            "bench",
            "mtrnn",
            "--preset",
            "ch2",
            "--batch",
            "3",
            "--steps",
            "6",
            "--iterations",
            "2",
            "--warmup",
            "0",
            "--products",
            products,
            "--json",
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["products"], products, "{v}");
        assert_eq!(
            (v["preset"].as_str(), v["batch"].as_u64(), v["steps"].as_u64()),
            (Some("ch2"), Some(3), Some(6))
        );
        // Table 2.3: 7,970 connected weights and biases, 20 Cs(0) values per sequence.
        assert_eq!(v["parameters"], 7970 + 3 * 20, "{v}");
        assert!(v["target_ms"].is_null() && v["median_ms"].as_f64().unwrap() > 0.0, "{v}");
    }
    let bad = babble(&["bench", "mtrnn", "--products", "f16"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("unknown products precision `f16`"), "{}", stderr(&bad));
}

#[test]
fn train_records_the_products_it_ran_in_its_config() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("babbling");
    let out = babble(&["babble", "--count", "2", "--out", data.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let npz = data.join("babbling.npz");
    let run = dir.path().join("train");
    let out = babble(&[
        "train",
        "--data",
        npz.to_str().unwrap(),
        "--iterations",
        "3",
        "--products",
        "f64",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("products = \"f64\""), "{config}");
    assert!(run.join("model").join("model.safetensors").exists());
}
