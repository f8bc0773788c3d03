//! The `[ipc]` table (`IpcSettings::from_toml_str`): accepted settings name valid services.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::ipc::settings::{IpcSettings, Topic};

fuzz_target!(|data: &[u8]| {
    let Some(text) = navd_fuzz::text(data) else {
        return;
    };
    let Ok(s) = IpcSettings::from_toml_str(text, navd_fuzz::FILE) else {
        return;
    };
    assert!(s.validate().is_ok());
    for t in Topic::ALL {
        let name = s.service_name(t);
        assert!(name.starts_with(&s.prefix) && name.ends_with(t.suffix()));
        let p = s.topic(t);
        assert!(p.subscriber_buffer >= 1 && p.history <= p.subscriber_buffer);
    }
    // Loading a named iceoryx2 file is a file read (not fuzzed); the built-in default is not.
    if s.iceoryx2_config.is_none() {
        assert!(s.iceoryx2_config().is_ok());
    }
});
