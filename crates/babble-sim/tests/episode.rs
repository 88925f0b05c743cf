//! Scripted episodes: a babbling-style run (PD, switched to passive at 0.5 s as in §2.3.2)
//! records every channel at 0.1 s and repeats bit for bit; measurement noise stays inside its
//! amplitude and the EE delay shifts the channel by whole samples; a driven crank demonstration
//! (§2.3.3 step 1) counts its revolutions; a bad config names its field.

use babble_sim::episode::{EpisodeConfig, ScheduledControl, run_episode};
use babble_sim::mechanisms::{CrankParams, MechanismConfig};
use babble_sim::sensing::MeasurementNoise;
use babble_sim::{ArmModel, Control, SimError, Trajectory, metrics};

fn babbling() -> EpisodeConfig {
    EpisodeConfig {
        schedule: vec![
            ScheduledControl {
                at: 0.0,
                control: Control::Pd {
                    target: vec![0.9, 0.4, 0.2, 1.3, 0.1, 0.2, -0.2],
                    target_velocity: vec![],
                },
            },
            ScheduledControl { at: 0.5, control: Control::Passive },
        ],
        duration: 3.0,
        noise: MeasurementNoise { joint_angle_deg: 5.0, ee_mm: 25.0, ee_delay_samples: 3, seed: 42 },
        ..EpisodeConfig::default()
    }
}

#[test]
fn a_babbling_episode_records_all_channels_and_repeats_bit_for_bit() {
    let model = ArmModel::actoroid().unwrap();
    let a = run_episode(&model, &babbling()).unwrap();
    let b = run_episode(&model, &babbling()).unwrap();
    assert_eq!(a.time.len(), 31);
    assert_eq!(a.q.len(), 31 * 7);
    for ((_, _, x), (_, _, y)) in a.channels().iter().zip(b.channels()) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
    // The arm moved under PD and the torque went to zero once passive.
    assert!((a.q[5 * 7 + 3] - a.q[3]).abs() > 0.05);
    assert!(a.tau[10 * 7..].iter().all(|t| *t == 0.0));
}

#[test]
fn noise_stays_within_its_amplitude_and_delay_shifts_the_ee_channel() {
    let rec = run_episode(&ArmModel::actoroid().unwrap(), &babbling()).unwrap();
    let a = 5f64.to_radians();
    assert!(rec.q.iter().zip(&rec.q_measured).all(|(t, m)| (t - m).abs() <= a));
    assert!(rec.q.iter().zip(&rec.q_measured).any(|(t, m)| (t - m).abs() > 0.5 * a));
    for k in 3..rec.time.len() {
        for c in 0..3 {
            let err = rec.ee_measured[3 * k + c] - rec.ee[3 * (k - 3) + c];
            assert!(err.abs() <= 0.025, "sample {k}: {err}");
        }
    }
}

#[test]
fn a_driven_crank_demonstration_counts_its_revolutions() {
    let omega = std::f64::consts::TAU / 4.895; // 10 turns in 48.95 s (§2.3.3)
    let cfg = EpisodeConfig {
        mechanism: Some(MechanismConfig::Crank(CrankParams::default())),
        drive: Some(Trajectory::ConstantVelocity { start: 0.0, velocity: omega }),
        duration: 10.0,
        sample_interval: 0.05,
        ..EpisodeConfig::default()
    };
    let rec = run_episode(&ArmModel::actoroid().unwrap(), &cfg).unwrap();
    assert_eq!(rec.time.len(), 201);
    assert_eq!(metrics::crank_revolutions(&rec.mechanism, 1.0), 2); // 10 s / 4.895 s = 2.04
}

#[test]
fn a_bad_episode_config_names_the_field() {
    let cfg = EpisodeConfig { sample_interval: 0.0105, ..EpisodeConfig::default() };
    let err = run_episode(&ArmModel::actoroid().unwrap(), &cfg).unwrap_err();
    assert!(matches!(err, SimError::Param { ref field, .. } if field == "sample_interval"), "{err}");
    let text = "duration = 1.0\nduraton = 2.0\n";
    assert!(toml::from_str::<EpisodeConfig>(text).is_err(), "unknown fields are refused");
}
