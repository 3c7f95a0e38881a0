//! What a run's files say about where they came from: this program's version, the scenario
//! exactly as run and its SHA-256 (what `sha256sum scenario.toml` prints), and when.

use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;
use sha2::{Digest, Sha256};

/// The provenance of one run, the same in `summary.json` and in every HDF5 file's root.
#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// `ecm-remodel` and its version.
    pub program: String,
    pub scenario_sha256: String,
    /// When the outputs were written, in UTC (RFC 3339).
    pub created: String,
    /// The scenario as run (`scenario.toml`): in the HDF5 files, not in the summary.
    #[serde(skip)]
    pub scenario: String,
}

impl Provenance {
    pub fn of(scenario_toml: String) -> Self {
        let hash = Sha256::digest(scenario_toml.as_bytes());
        Self {
            program: format!("ecm-remodel {}", env!("CARGO_PKG_VERSION")),
            scenario_sha256: hash.iter().map(|b| format!("{b:02x}")).collect(),
            created: rfc3339(SystemTime::now()),
            scenario: scenario_toml,
        }
    }

    /// As text attributes of an HDF5 root.
    pub fn attributes(&self) -> [(&str, &str); 4] {
        [
            ("program", &self.program),
            ("scenario", &self.scenario),
            ("scenario_sha256", &self.scenario_sha256),
            ("created", &self.created),
        ]
    }
}

/// `t` as `YYYY-MM-DDTHH:MM:SSZ`.
fn rfc3339(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

/// The proleptic Gregorian date of a day count from 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn dates_and_hashes_are_the_standard_ones() {
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_766_374_245);
        assert_eq!(rfc3339(t), "2025-12-22T03:30:45Z");
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        // SHA-256 of "abc" (FIPS 180-2's example).
        assert_eq!(
            Provenance::of("abc".into()).scenario_sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
