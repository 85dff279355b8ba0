//! The recording's clock. The simulator counts time from the start of the
//! run; the file puts that on the calendar at the run's start time
//! (`sim --start-time`, RFC 3339), so a viewer's time bar shows a date and
//! not 1970. Every log time and message stamp is start + time since start;
//! the start is kept in `run.start_time`, and the reader subtracts it, so
//! the stages after the recording see time since start as before.

use jiff::Timestamp;

/// The default start: fixed, so the same scene and seed give the same bytes.
pub const DEFAULT_START: &str = "2000-01-01T00:00:00Z";

/// Latest start accepted: stamps are u32 seconds (they end in 2106), and a
/// run needs room after its start.
const LATEST: &str = "2100-01-01T00:00:00Z";

/// When a run started, ns since 1970-01-01T00:00:00Z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StartTime {
    ns: u64,
}

impl StartTime {
    /// Recordings from before `run.start_time` counted from 1970.
    pub const UNIX_EPOCH: StartTime = StartTime { ns: 0 };

    /// An RFC 3339 time with its offset (`2026-12-15T09:30:00+01:00`), or
    /// `now` for the wall clock.
    pub fn parse(s: &str) -> Result<StartTime, String> {
        let t: Timestamp = if s == "now" {
            Timestamp::now()
        } else {
            s.parse()
                .map_err(|e| format!("`{s}`: not an RFC 3339 time such as {DEFAULT_START} ({e})"))?
        };
        let latest: Timestamp = LATEST.parse().expect("constant");
        if t.as_nanosecond() < 0 || t > latest {
            return Err(format!(
                "`{s}`: the start must lie between 1970-01-01T00:00:00Z and {LATEST} (MCAP stamps count seconds from 1970 in 32 bits)"
            ));
        }
        Ok(StartTime {
            ns: t.as_nanosecond() as u64,
        })
    }

    /// The start a recording's `run` metadata states (`start_time`), 1970
    /// for files from before it.
    pub fn of_run(run: &std::collections::BTreeMap<String, String>) -> Result<StartTime, String> {
        run.get("start_time")
            .map_or(Ok(StartTime::UNIX_EPOCH), |s| {
                StartTime::parse(s).map_err(|e| format!("`run.start_time`: {e}"))
            })
    }

    pub fn from_ns(ns: u64) -> StartTime {
        StartTime { ns }
    }

    /// ns since 1970.
    pub fn ns(self) -> u64 {
        self.ns
    }

    /// The stamp of a moment `since_start_ns` into the run.
    pub fn at(self, since_start_ns: u64) -> u64 {
        self.ns.saturating_add(since_start_ns)
    }

    /// RFC 3339 in UTC, as written to `run.start_time`.
    pub fn rfc3339(self) -> String {
        Timestamp::from_nanosecond(self.ns as i128)
            .expect("within jiff's range: checked on parse")
            .to_string()
    }
}

impl Default for StartTime {
    fn default() -> StartTime {
        StartTime::parse(DEFAULT_START).expect("constant")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_normalises_to_utc() {
        let t = StartTime::parse("2026-12-15T09:30:00.25+01:00").unwrap();
        assert_eq!(t.rfc3339(), "2026-12-15T08:30:00.25Z");
        assert_eq!(StartTime::parse(&t.rfc3339()).unwrap(), t);
        assert_eq!(StartTime::default().ns(), 946_684_800_000_000_000);
        assert_eq!(StartTime::default().at(5), 946_684_800_000_000_005);
    }

    #[test]
    fn refuses_what_a_stamp_cannot_hold() {
        for bad in [
            "2026-12-15",
            "2026-12-15T09:30:00",
            "1969-12-31T23:59:59Z",
            "2101-01-01T00:00:00Z",
            "tomorrow",
        ] {
            let e = StartTime::parse(bad).unwrap_err();
            assert!(e.starts_with(&format!("`{bad}`")), "{e}");
        }
        assert!(StartTime::parse("now").unwrap().ns() > StartTime::default().ns());
    }
}
