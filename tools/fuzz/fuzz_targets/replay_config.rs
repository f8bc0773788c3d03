//! The replay configuration TOML (`ReplayConfig`: `[init]`, `[mechanization]` and the filter
//! sections), then what `navd-replay` builds from an accepted file: the mechanization at the
//! initial state, or the aided navigator, each stepped a few IMU epochs at rest.
#![no_main]
use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;
use navd::config::ReplayConfig;
use navd::filter::navigator::AidedNavigator;
use navd::filter::nominal::NominalConfig;
use navd::imu::ImuIncrement;
use navd::mech::{AnyMech, Mechanization};

fuzz_target!(|data: &[u8]| {
    let Some(text) = navd_fuzz::text(data) else {
        return;
    };
    let Ok(cfg) = ReplayConfig::parse(text, navd_fuzz::FILE) else {
        return;
    };
    let at_rest = |t: f64, dt: f64| ImuIncrement {
        t,
        dt,
        dtheta_b: Vector3::zeros(),
        dv_b: Vector3::new(0.0, 0.0, -9.8 * dt),
    };
    if let Some(init) = cfg.init {
        let s = init.nav_state();
        assert!(navd_fuzz::state_finite(&s), "{s:?}");
        let mut mech = AnyMech::new(cfg.mechanization.frame, &s);
        for k in 1..=3 {
            mech.step(&at_rest(s.t + 0.01 * f64::from(k), 0.01));
        }
        assert!(navd_fuzz::state_finite(&mech.state()), "{:?}", mech.state());
    }
    let built = cfg
        .aiding(navd_fuzz::FILE)
        .expect("an accepted configuration builds its filter");
    if let Some(b) = built {
        let dt = b.cfg.imu_dt;
        assert!(dt.is_finite() && dt > 0.0);
        let nominal = NominalConfig {
            mech: cfg.mechanization.frame,
            ..NominalConfig::default()
        };
        let mut nav = AidedNavigator::new(b.cfg, b.states, nominal, true);
        let t0 = cfg.init.map_or(0.0, |i| i.t_s);
        for k in 1..=3 {
            nav.step(&at_rest(t0 + dt * f64::from(k), dt));
        }
        nav.finish();
        for e in nav.drain_epochs() {
            assert!(navd_fuzz::state_finite(&e.state), "{e:?}");
        }
    }
});
