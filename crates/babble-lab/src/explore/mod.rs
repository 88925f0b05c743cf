//! Exploratory motor babbling from S-MTRNN variance predictions (thesis §2.5, Figures
//! 2.11-2.13): the planar three-joint arm ([`planar`]), random and exploratory babbling
//! ([`babbling`], eq. 2.17), S-MTRNN training and its predicted variance ([`variance`],
//! eq. 2.9-2.16) and the planar crank and door ([`tasks`]).
//!
//! The procedure of Figure 2.11: (1) N_r = 15 random motions; the S-MTRNN learns them and
//! their variance; (2) every random motion is replayed with noise on its joint angles scaled
//! by its predicted variance (N_e = 15), and the S-MTRNN goes on learning on the union of the
//! random and the exploratory motions. The experiment of Figure 2.12 lives in
//! `experiments::fig2_12`.

pub mod babbling;
pub mod map;
pub mod planar;
pub mod tasks;
pub mod variance;
