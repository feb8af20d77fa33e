//! Fuzz the URDF loader (pre-scan, urdf-rs, validation, chain building).
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::robot::RobotModel;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(m) = RobotModel::from_urdf_str(text, "fuzz.urdf") {
        // Walk every link to the root, as the kinematics code does.
        for i in 0..m.links().len() {
            let _ = m.joints_to_root(i);
        }
    }
});
