//! The one time type of uframe. The database keeps instants as TEXT in RFC 3339 UTC with
//! milliseconds and `Z` (`2026-12-15T14:00:00.123Z`): that form sorts as text, so SQL compares,
//! orders and pages on it, and existing databases keep their rows. sqlx's own chrono encoding
//! writes another form, hence this newtype with its own encoding; JSON carries the same text.

use std::fmt;
use std::ops::{Add, Sub};
use std::str::FromStr;

use chrono::{DateTime, SecondsFormat, SubsecRound, TimeDelta, Utc};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use sqlx::encode::IsNull;
use sqlx::error::BoxDynError;
use sqlx::sqlite::{Sqlite, SqliteArgumentValue, SqliteTypeInfo, SqliteValueRef};

/// An instant in UTC, to the millisecond (what is stored is what is kept in memory).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Timestamp(DateTime<Utc>);

/// A text that is not an RFC 3339 time.
#[derive(Debug, thiserror::Error)]
#[error("{text:?} is not an RFC 3339 time: {source}")]
pub struct TimestampError {
    text: String,
    source: chrono::ParseError,
}

impl Timestamp {
    pub fn now() -> Self {
        Self::from(Utc::now())
    }

    pub fn as_utc(self) -> DateTime<Utc> {
        self.0
    }

    /// The day, as pages and file names show it: `2026-12-15`.
    pub fn date(self) -> impl fmt::Display {
        self.0.format("%Y-%m-%d")
    }

    /// The minute of the day, for what happened moments ago: `14:00 UTC`.
    pub fn time(self) -> impl fmt::Display {
        self.0.format("%H:%M UTC")
    }

    /// Day and minute, as the supervisor pages show it: `2026-12-15 14:00 UTC`.
    pub fn date_time(self) -> impl fmt::Display {
        self.0.format("%Y-%m-%d %H:%M UTC")
    }
}

/// Cut to the millisecond, the precision that is stored.
impl From<DateTime<Utc>> for Timestamp {
    fn from(at: DateTime<Utc>) -> Self {
        Self(at.trunc_subsecs(3))
    }
}

impl Add<TimeDelta> for Timestamp {
    type Output = Timestamp;
    fn add(self, delta: TimeDelta) -> Timestamp {
        Self::from(self.0 + delta)
    }
}

impl Sub<TimeDelta> for Timestamp {
    type Output = Timestamp;
    fn sub(self, delta: TimeDelta) -> Timestamp {
        Self::from(self.0 - delta)
    }
}

/// How long from `earlier` to `self` (negative when `earlier` is later).
impl Sub for Timestamp {
    type Output = TimeDelta;
    fn sub(self, earlier: Timestamp) -> TimeDelta {
        self.0 - earlier.0
    }
}

/// The stored form: `2026-12-15T14:00:00.123Z`.
impl fmt::Display for Timestamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.to_rfc3339_opts(SecondsFormat::Millis, true))
    }
}

/// Any RFC 3339 time, whatever its offset.
impl FromStr for Timestamp {
    type Err = TimestampError;
    fn from_str(text: &str) -> Result<Self, TimestampError> {
        DateTime::parse_from_rfc3339(text)
            .map(|at| Self::from(at.with_timezone(&Utc)))
            .map_err(|source| TimestampError {
                text: text.to_owned(),
                source,
            })
    }
}

impl Serialize for Timestamp {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Timestamp {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

impl sqlx::Type<Sqlite> for Timestamp {
    fn type_info() -> SqliteTypeInfo {
        <str as sqlx::Type<Sqlite>>::type_info()
    }

    fn compatible(ty: &SqliteTypeInfo) -> bool {
        <str as sqlx::Type<Sqlite>>::compatible(ty)
    }
}

impl<'q> sqlx::Encode<'q, Sqlite> for Timestamp {
    fn encode_by_ref(&self, buf: &mut Vec<SqliteArgumentValue<'q>>) -> Result<IsNull, BoxDynError> {
        <String as sqlx::Encode<'q, Sqlite>>::encode(self.to_string(), buf)
    }
}

impl<'r> sqlx::Decode<'r, Sqlite> for Timestamp {
    fn decode(value: SqliteValueRef<'r>) -> Result<Self, BoxDynError> {
        Ok(<&str as sqlx::Decode<'r, Sqlite>>::decode(value)?.parse()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_reads_and_writes_the_stored_form() {
        let at: Timestamp = "2026-12-15T14:00:00.123Z".parse().unwrap();
        assert_eq!(at.to_string(), "2026-12-15T14:00:00.123Z");
        assert_eq!(at.date().to_string(), "2026-12-15");
        assert_eq!(at.date_time().to_string(), "2026-12-15 14:00 UTC");
        let shifted: Timestamp = "2026-12-15T15:00:00.123456+01:00".parse().unwrap();
        assert_eq!(shifted, at);
        assert!("yesterday".parse::<Timestamp>().is_err());
    }

    #[test]
    fn json_carries_the_stored_text() {
        let at: Timestamp = "2026-12-15T14:00:00Z".parse().unwrap();
        let json = serde_json::to_string(&at).unwrap();
        assert_eq!(json, "\"2026-12-15T14:00:00.000Z\"");
        assert_eq!(serde_json::from_str::<Timestamp>(&json).unwrap(), at);
    }

    /// What is written is the text stored before this type existed, and rows written then
    /// (plain text) decode.
    #[tokio::test]
    async fn it_round_trips_through_sqlite_as_the_old_text() {
        let pool = sqlx::SqlitePool::connect("sqlite::memory:").await.unwrap();
        sqlx::query("CREATE TABLE t (id INTEGER PRIMARY KEY, at TEXT NOT NULL)")
            .execute(&pool)
            .await
            .unwrap();
        let at: Timestamp = "2026-12-15T14:00:00.123Z".parse().unwrap();
        sqlx::query("INSERT INTO t (id, at) VALUES (1, ?)")
            .bind(at)
            .execute(&pool)
            .await
            .unwrap();
        sqlx::query("INSERT INTO t (id, at) VALUES (2, '2025-01-31T09:15:02.007Z')")
            .execute(&pool)
            .await
            .unwrap();
        let (text,): (String,) = sqlx::query_as("SELECT at FROM t WHERE id = 1")
            .fetch_one(&pool)
            .await
            .unwrap();
        assert_eq!(text, "2026-12-15T14:00:00.123Z");
        let rows: Vec<(Timestamp,)> = sqlx::query_as("SELECT at FROM t ORDER BY id")
            .fetch_all(&pool)
            .await
            .unwrap();
        assert_eq!(rows[0].0, at);
        assert_eq!(rows[1].0.to_string(), "2025-01-31T09:15:02.007Z");
        let (earlier,): (i64,) = sqlx::query_as("SELECT COUNT(*) FROM t WHERE at < ?")
            .bind(at)
            .fetch_one(&pool)
            .await
            .unwrap();
        assert_eq!(earlier, 1);
    }
}
