//! Paper-style tables.

pub mod accuracy;
pub mod table1;
pub mod table3;
