//! Simulated worlds: the Baxter kitting world ([`baxter`]).

pub mod baxter;
