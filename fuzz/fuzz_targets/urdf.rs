//! Any bytes as a URDF arm description: a one-line error naming the file,
//! or an arm whose forward and inverse kinematics run at its home pose.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match robots::Arm::from_urdf_str(text, "fuzz.urdf", None, None) {
        Err(e) => {
            let m = e.to_string();
            assert!(m.starts_with("fuzz.urdf"), "{m}");
            assert!(!m.contains('\n'), "{m}");
        }
        Ok(arm) => {
            if let Ok(pose) = arm.fk(arm.home()) {
                let settings = robots::IkConfig {
                    restarts: 1,
                    max_iterations: 20,
                    ..robots::IkConfig::default()
                };
                let _ = arm.ik(&pose, arm.home(), &settings);
            }
        }
    }
});
