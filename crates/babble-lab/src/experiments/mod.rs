//! One module per thesis figure or claim, each an [`Experiment`] of the reproduce runner.

pub mod features;

use crate::reproduce::Experiment;

/// Every experiment `babble reproduce` knows, in the thesis's order.
pub fn registry() -> Vec<&'static dyn Experiment> {
    vec![&features::Fig3_13, &features::SomBaseline]
}
