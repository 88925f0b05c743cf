//! One module per subcommand.

pub mod babble;
pub mod bench;
pub mod config;
pub mod dynamics;
pub mod features;
pub mod render;
pub mod reproduce;
pub mod sim;
pub mod table;
pub mod train;

/// `--joint-model` on the command line: the named readings of [`babble_sim::JointModel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum JointModelArg {
    /// c and d of §2.3.1 in N cm and N cm s/rad: the arm moves passively (default).
    PassiveRich,
    /// c and d of §2.3.1 in N m and N m s/rad, as printed.
    Literal,
}

impl From<JointModelArg> for babble_sim::JointModel {
    fn from(a: JointModelArg) -> Self {
        match a {
            JointModelArg::PassiveRich => Self::PassiveRich,
            JointModelArg::Literal => Self::Literal,
        }
    }
}
