//! Simulated worlds: the Baxter kitting world ([`baxter`]) and the
//! differential-drive base shared by the mobile worlds ([`diff_drive`]), and the
//! MS2L world ([`ms2l`]).

pub mod baxter;
pub mod diff_drive;
#[cfg(feature = "ms2l")]
pub mod ms2l;
pub mod scitos;
