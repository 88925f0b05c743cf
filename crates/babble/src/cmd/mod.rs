//! One module per subcommand.

pub mod config;
pub mod reproduce;
pub mod table;
