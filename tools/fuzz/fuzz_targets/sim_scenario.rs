//! The simulator scenario TOML (`navd-sim --scenario`), then the simulator built from an
//! accepted scenario and its first epochs: an accepted scenario must simulate finite numbers.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::sim::{Scenario, Simulator};

fuzz_target!(|data: &[u8]| {
    let Some(text) = navd_fuzz::text(data) else {
        return;
    };
    let Ok(scenario) = Scenario::from_toml(text, navd_fuzz::FILE, "fuzz") else {
        return;
    };
    let Ok(mut sim) = Simulator::new(&scenario) else {
        return;
    };
    for _ in 0..20 {
        let Some(e) = sim.next_epoch() else { break };
        assert!(
            navd_fuzz::state_finite(&e.truth.nav_state()),
            "{:?}",
            e.truth
        );
        let r = e.rates;
        assert!(
            r.t.is_finite() && r.gyro.iter().chain(r.accel.iter()).all(|x| x.is_finite()),
            "{r:?}"
        );
        if let Some(f) = e.gnss {
            assert!(f.t.is_finite(), "{f:?}");
        }
    }
});
