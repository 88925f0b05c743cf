//! Small networks shared by the MTRNN tests: the Table 2.3 (MTRNN) and Table 2.4 (S-MTRNN)
//! connectivity at test sizes.

#![allow(dead_code)]

use babble_nn::mtrnn::{Activation, Architecture, Connection, GroupKind, GroupSpec, MtrnnSpec};

fn group(name: &str, kind: GroupKind, size: usize, tau: Option<f64>, activation: Activation) -> GroupSpec {
    GroupSpec { name: name.into(), kind, size, tau, activation }
}

fn connections(list: &[(&str, &str)]) -> Vec<Connection> {
    list.iter().map(|(t, f)| Connection { to: t.to_string(), from: f.to_string() }).collect()
}

/// An MTRNN with Table 2.3's connectivity (IO to IO and Cf, Cf to all, Cs to Cs and Cf) and
/// `(size, tau)` for IO, Cf and Cs; sigmoid units, with bias.
pub fn mtrnn(io: (usize, f64), cf: (usize, f64), cs: (usize, f64)) -> MtrnnSpec {
    use Activation::Sigmoid as S;
    MtrnnSpec {
        architecture: Architecture::Mtrnn,
        groups: vec![
            group("io", GroupKind::Io, io.0, Some(io.1), S),
            group("cf", GroupKind::FastContext, cf.0, Some(cf.1), S),
            group("cs", GroupKind::SlowContext, cs.0, Some(cs.1), S),
        ],
        connections: connections(&[
            ("io", "io"),
            ("io", "cf"),
            ("cf", "io"),
            ("cf", "cf"),
            ("cf", "cs"),
            ("cs", "cf"),
            ("cs", "cs"),
        ]),
        bias: true,
        variance_floor: 1e-4,
    }
}

/// An S-MTRNN with Table 2.4's connectivity (IO and V read from Cf; Cf to all; Cs to Cs and Cf),
/// `io` IO and as many V nodes, `(size, tau)` for Cf and Cs; tanh units, variance floor `floor`.
pub fn smtrnn(io: usize, cf: (usize, f64), cs: (usize, f64), floor: f64) -> MtrnnSpec {
    use Activation::Tanh as T;
    MtrnnSpec {
        architecture: Architecture::Smtrnn,
        groups: vec![
            group("io", GroupKind::Io, io, None, T),
            group("v", GroupKind::Variance, io, None, Activation::Exp),
            group("cf", GroupKind::FastContext, cf.0, Some(cf.1), T),
            group("cs", GroupKind::SlowContext, cs.0, Some(cs.1), T),
        ],
        connections: connections(&[
            ("io", "cf"),
            ("v", "cf"),
            ("cf", "io"),
            ("cf", "cf"),
            ("cf", "cs"),
            ("cs", "cf"),
            ("cs", "cs"),
        ]),
        bias: true,
        variance_floor: floor,
    }
}
