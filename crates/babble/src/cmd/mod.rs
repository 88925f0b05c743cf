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
