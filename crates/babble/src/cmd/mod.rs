//! One module per subcommand.

pub mod config;
pub mod dynamics;
pub mod reproduce;
pub mod table;
