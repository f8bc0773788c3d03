//! GPS time from calendar dates: GPS week and seconds of week, and the reader's time line.
//!
//! GPS time (GPST) counts SI seconds from its epoch, 1980-01-06 00:00:00 UTC, without leap
//! seconds; UTC has since fallen behind by the leap seconds inserted after 1980, so
//! `GPST = UTC + leap_seconds` (18 s since 2017-01-01, IS-GPS-200 `Delta t_LS`). A GPS week
//! starts on Sunday 00:00:00 GPST and lasts 604800 s:
//!
//! `s = 86400 * (days from 1980-01-06 to the date) + seconds of day + shift`,
//! `week = floor(s / 604800)`, `sow = s - 604800 * week`,
//!
//! where `shift` is 0 for GPST, `leap_seconds` for UTC, and `leap_seconds - 32400` for JST
//! (UTC + 9 h, an RTKLIB option). Whole seconds are summed as integers and the fraction of the
//! second is added last, so the seconds of week keep the resolution of the file.
//!
//! The readers give times on one line: `t = 604800 * (week - reference_week) + sow`, with the
//! reference week either configured or taken from the first fix. Within the reference week `t`
//! is the GPS seconds of week (the IMU clock of KF-GINS-style data sets); a log crossing into
//! the next week goes on past 604800 instead of jumping back to 0.

use chrono::NaiveDate;

/// Seconds in a GPS week.
pub const SECONDS_PER_WEEK: i64 = 604_800;

/// Seconds in a day.
pub const SECONDS_PER_DAY: i64 = 86_400;

/// GPS minus UTC in seconds since 2017-01-01 (the leap second at the end of 2016 was the
/// 18th since the GPS epoch; none has been announced since).
pub const DEFAULT_LEAP_SECONDS: i32 = 18;

/// JST minus UTC (s), for RTKLIB solutions written in Japan Standard Time.
pub const JST_MINUS_UTC_S: i64 = 9 * 3600;

/// The GPS epoch, 1980-01-06 (a Sunday).
pub fn gps_epoch_date() -> NaiveDate {
    NaiveDate::from_ymd_opt(1980, 1, 6).expect("1980-01-06 is a date")
}

/// A GPS time as week number and seconds of week.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsTime {
    /// GPS week (weeks since 1980-01-06, not wrapped at 1024).
    pub week: i64,
    /// Seconds of the week, in `[0, 604800)`.
    pub sow: f64,
}

impl GpsTime {
    /// The GPS time `whole + frac` seconds after the GPS epoch (`0 <= frac < 1`).
    pub fn from_seconds(whole: i64, frac: f64) -> Self {
        Self {
            week: whole.div_euclid(SECONDS_PER_WEEK),
            sow: whole.rem_euclid(SECONDS_PER_WEEK) as f64 + frac,
        }
    }

    /// The GPS time of a calendar date and time of day: `whole_s + frac_s` seconds after
    /// midnight of `date` in a time scale that is `shift_s` seconds behind GPST (0 for GPST,
    /// the leap seconds for UTC). `None` before the GPS epoch.
    pub fn from_calendar(date: NaiveDate, whole_s: i64, frac_s: f64, shift_s: i64) -> Option<Self> {
        let days = date.signed_duration_since(gps_epoch_date()).num_days();
        let whole = days * SECONDS_PER_DAY + whole_s + shift_s;
        (whole >= 0).then(|| Self::from_seconds(whole, frac_s))
    }

    /// The GPS time of a week and seconds of week in a scale `shift_s` behind GPST.
    /// `None` before the GPS epoch.
    pub fn from_week_sow(week: i64, sow: f64, shift_s: i64) -> Option<Self> {
        let floor = sow.floor();
        let whole = week * SECONDS_PER_WEEK + floor as i64 + shift_s;
        (whole >= 0).then(|| Self::from_seconds(whole, sow - floor))
    }
}

/// The reader's time line: GPS times as seconds since the start of the reference week.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WeekBase {
    /// The reference week (configured, or set by the first time seen).
    pub reference_week: Option<i64>,
}

impl WeekBase {
    /// `604800 (week - reference) + sow`; the first call fixes the reference if none is set.
    pub fn seconds(&mut self, t: GpsTime) -> f64 {
        let r = *self.reference_week.get_or_insert(t.week);
        (t.week - r) as f64 * SECONDS_PER_WEEK as f64 + t.sow
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epoch_is_week_zero() {
        let g = GpsTime::from_calendar(gps_epoch_date(), 0, 0.0, 0).unwrap();
        assert_eq!((g.week, g.sow), (0, 0.0));
        // One second before the epoch is not a GPS time.
        assert!(GpsTime::from_calendar(gps_epoch_date(), 0, 0.0, -1).is_none());
    }

    #[test]
    fn week_rollover_and_reference() {
        // Saturday 23:59:59 plus a 1 s shift is the start of the next week.
        let sat = NaiveDate::from_ymd_opt(1980, 1, 12).unwrap();
        let g = GpsTime::from_calendar(sat, 86_399, 0.0, 1).unwrap();
        assert_eq!((g.week, g.sow), (1, 0.0));
        let mut base = WeekBase::default();
        assert_eq!(
            base.seconds(GpsTime {
                week: 5,
                sow: 604_799.5
            }),
            604_799.5
        );
        assert_eq!(base.seconds(GpsTime { week: 6, sow: 0.25 }), 604_800.25);
    }

    #[test]
    fn week_sow_split_keeps_fraction() {
        let g = GpsTime::from_week_sow(2012, 376_505.125, 0).unwrap();
        assert_eq!((g.week, g.sow), (2012, 376_505.125));
        let g = GpsTime::from_week_sow(2012, 604_799.5, 18).unwrap();
        assert_eq!((g.week, g.sow), (2013, 17.5));
    }
}
