//! Paper-style tables.

pub mod table1;
