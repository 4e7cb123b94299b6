//! Offline studies on top of the pure model: the parameter sweep of thesis §3.2 ([`sweep`],
//! [`grid`], [`regions`], [`table`]) and the hybrid optimisation of chapter 4.

pub mod genetic;
pub mod grid;
pub mod neldermead;
pub mod optimize;
pub mod regions;
pub mod report;
pub mod sweep;
pub mod table;
