//! Paper-style tables, each built once as a [`table::Table`] and written as Markdown, CSV
//! and LaTeX, and the `report.md` that gathers them.

pub mod accuracy;
pub mod document;
pub mod figures;
pub mod html;
pub mod references;
pub mod setting;
pub mod summary;
pub mod table;
pub mod table1;
pub mod table2;
pub mod table3;
pub mod table_i;
