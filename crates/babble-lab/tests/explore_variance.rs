//! Exploratory babbling's premises on the planar arm (§2.5.1): the S-MTRNN predicts a larger
//! variance for motions it has not learned than for those it has, and eq. 2.17 (babble's
//! reading, variances in the network's scaled units) perturbs the motions with larger predicted
//! variance more.

use babble_lab::explore::babbling::{
    self, ExplorationConfig, PlanarBabblingConfig, VarianceUnits, exploratory_plans, noise_amplitude,
    noisy_plans, plan_change_deg, uniform_amplitudes,
};
use babble_lab::explore::variance::{
    SmtrnnTraining, Unit, adam, fresh_smtrnn, sequence_means, train_smtrnn, trained_variance, unseen_variance,
};
use babble_nn::mtrnn::InferenceConfig;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn predicted_variance_is_higher_on_held_out_motions_than_on_trained_ones() {
    let trained_cfg = PlanarBabblingConfig { count: 6, seed: 1, ..Default::default() };
    let held_cfg = PlanarBabblingConfig { first_index: 100, ..trained_cfg.clone() };
    let trained = babbling::random_babbling(&trained_cfg).unwrap();
    let held_out = babbling::random_babbling(&held_cfg).unwrap();
    let t = SmtrnnTraining { iterations: 1500, optimiser: adam(3e-3), ..Default::default() };
    let (model, curve) = train_smtrnn(fresh_smtrnn(&trained, &t).unwrap(), &trained, &t).unwrap();
    assert!(curve.last().unwrap().1 < curve[0].1, "likelihood did not improve: {curve:?}");
    let inference = InferenceConfig { iterations: 200, ..InferenceConfig::default() };
    let v_trained = mean(&sequence_means(&trained_variance(&model, &trained, Unit::Deg2).unwrap()));
    let v_held = mean(&sequence_means(&unseen_variance(&model, &held_out, &inference, Unit::Deg2).unwrap()));
    assert!(v_held > v_trained, "held-out {v_held:.3} deg^2 vs trained {v_trained:.3} deg^2");
}

#[test]
fn exploratory_noise_is_larger_where_the_predicted_variance_is_larger() {
    let cfg = PlanarBabblingConfig { count: 6, seed: 2, ..Default::default() };
    let plans = babbling::random_plans(&cfg).unwrap();
    let set = babbling::execute_plans(&cfg, &plans).unwrap();
    let t = SmtrnnTraining { iterations: 300, optimiser: adam(3e-3), ..Default::default() };
    let (model, _) = train_smtrnn(fresh_smtrnn(&set, &t).unwrap(), &set, &t).unwrap();
    let v = sequence_means(&trained_variance(&model, &set, Unit::Scaled).unwrap());
    let limits = (vec![-100.0; 3], vec![100.0; 3]); // no clamping: the noise itself is compared
    // Many noise draws per motion (400 desired angles of 3 joints).
    let long: Vec<_> = plans
        .iter()
        .map(|p| babbling::MotionPlan { start: p.start, targets: vec![p.targets[0]; 400] })
        .collect();
    let config = ExplorationConfig::default();
    let new = exploratory_plans(&config, &long, &v, &limits).unwrap();
    // The `uniform` control draws the same noise at amplitude 1: the ratio of the changes is a_i.
    let uniform = noisy_plans(&config, &long, &uniform_amplitudes(long.len()), &limits);
    let change: Vec<f64> = new.iter().zip(&long).map(|(n, o)| plan_change_deg(n, o)).collect();
    let change_u: Vec<f64> = uniform.iter().zip(&long).map(|(n, o)| plan_change_deg(n, o)).collect();
    let (hi, lo) = (
        (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap(),
        (0..v.len()).min_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap(),
    );
    let a = |i: usize| noise_amplitude(VarianceUnits::Scaled, mean(&v), v[i]).unwrap();
    assert!(a(hi) > a(lo), "amplitudes {:?} from variances {v:?}", (a(hi), a(lo)));
    for i in 0..v.len() {
        assert!(change[i] > 0.0, "motion {i} unchanged: {change:?}");
        assert!((change[i] / change_u[i] - a(i)).abs() < 1e-9, "motion {i}: {change:?} / {change_u:?}");
    }
    assert!(change[hi] / change_u[hi] > change[lo] / change_u[lo], "{change:?} / {change_u:?} for {v:?}");
}
