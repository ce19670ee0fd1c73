//! Login attempts are limited per (user name, client address), so guessing a PIN is slow while
//! one operator's typos never lock out another tablet, and per client address, so one client
//! cannot try name after name. Both tables are bounded: a name is kept as a 16-byte digest of
//! its first [`NAME_KEY_CHARS`] characters, whatever its length, and a full table first drops
//! the counters whose minute is over, then the oldest one. A flood of unique names costs a
//! fixed amount of memory.

use std::collections::HashMap;
use std::hash::Hash;
use std::net::IpAddr;
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use sha2::{Digest, Sha256};

/// Only this much of a name counts towards its key: longer names are not names anyone has.
const NAME_KEY_CHARS: usize = 128;
/// Counters kept per table; past this the oldest are dropped.
const CAPACITY: usize = 10_000;
const WINDOW: Duration = Duration::from_secs(60);
/// Attempts per minute for one name from one address.
const PER_NAME: u32 = 5;
/// Attempts per minute from one address, whatever the names.
const PER_ADDRESS: u32 = 20;

/// A refused attempt: why, and how long until the next one is counted.
#[derive(Clone, Debug, PartialEq)]
pub struct LoginRefusal {
    pub retry_after: Duration,
    /// For the operator, e.g. "Too many sign-in attempts from this device".
    pub reason: &'static str,
}

pub struct LoginLimiter {
    per_name: Mutex<Counters<([u8; 16], IpAddr)>>,
    per_address: Mutex<Counters<IpAddr>>,
}

impl LoginLimiter {
    /// `per_name` attempts a window for one name from one address, `per_address` for one
    /// address, at most `capacity` counters a table.
    fn new(per_name: u32, per_address: u32, capacity: usize) -> Self {
        Self {
            per_name: Mutex::new(Counters::new(per_name, capacity)),
            per_address: Mutex::new(Counters::new(per_address, capacity)),
        }
    }

    /// Counts an attempt, or tells why it is refused.
    pub fn allow(&self, user_name: &str, ip: IpAddr) -> Result<(), LoginRefusal> {
        self.allow_at(user_name, ip, Instant::now())
    }

    fn allow_at(&self, user_name: &str, ip: IpAddr, now: Instant) -> Result<(), LoginRefusal> {
        let refused = |reason| {
            move |retry_after| LoginRefusal {
                retry_after,
                reason,
            }
        };
        self.per_address
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .count(ip, now)
            .map_err(refused("Too many sign-in attempts from this device"))?;
        self.per_name
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .count((name_key(user_name), ip), now)
            .map_err(refused("Too many sign-in attempts for this name"))
    }

    /// Counters held, both tables together.
    #[cfg(test)]
    fn len(&self) -> usize {
        let names = self.per_name.lock().map_or(0, |c| c.windows.len());
        names + self.per_address.lock().map_or(0, |c| c.windows.len())
    }
}

impl Default for LoginLimiter {
    fn default() -> Self {
        Self::new(PER_NAME, PER_ADDRESS, CAPACITY)
    }
}

/// Case does not make another name.
fn name_key(user_name: &str) -> [u8; 16] {
    let capped: String = user_name.chars().take(NAME_KEY_CHARS).collect();
    let digest = Sha256::digest(capped.to_lowercase().as_bytes());
    let mut key = [0u8; 16];
    key.copy_from_slice(&digest[..16]);
    key
}

/// Attempts per key in a window of [`WINDOW`] that starts at the key's first attempt.
struct Counters<K> {
    limit: u32,
    capacity: usize,
    windows: HashMap<K, Window>,
}

struct Window {
    started: Instant,
    attempts: u32,
}

impl<K: Hash + Eq + Copy> Counters<K> {
    fn new(limit: u32, capacity: usize) -> Self {
        Self {
            limit,
            capacity,
            windows: HashMap::new(),
        }
    }

    /// Counts one attempt of `key`; refused, how long until its window ends.
    fn count(&mut self, key: K, now: Instant) -> Result<(), Duration> {
        if !self.windows.contains_key(&key) && self.windows.len() >= self.capacity {
            self.make_room(now);
        }
        let window = self.windows.entry(key).or_insert(Window {
            started: now,
            attempts: 0,
        });
        let age = now.saturating_duration_since(window.started);
        if age >= WINDOW {
            *window = Window {
                started: now,
                attempts: 0,
            };
        } else if window.attempts >= self.limit {
            return Err(WINDOW - age);
        }
        window.attempts += 1;
        Ok(())
    }

    /// Drops the windows that are over; if none is, the oldest one.
    fn make_room(&mut self, now: Instant) {
        self.windows
            .retain(|_, w| now.saturating_duration_since(w.started) < WINDOW);
        if self.windows.len() < self.capacity {
            return;
        }
        let oldest = self
            .windows
            .iter()
            .min_by_key(|(_, w)| w.started)
            .map(|(key, _)| *key);
        if let Some(oldest) = oldest {
            self.windows.remove(&oldest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLET: IpAddr = IpAddr::V4(std::net::Ipv4Addr::new(10, 0, 0, 7));

    #[test]
    fn the_limit_is_per_user_and_ip() {
        let limiter = LoginLimiter::default();
        let ip: IpAddr = [127, 0, 0, 1].into();
        for _ in 0..5 {
            assert!(limiter.allow("anna", ip).is_ok());
        }
        let refused = limiter.allow("Anna", ip).unwrap_err();
        assert_eq!(refused.reason, "Too many sign-in attempts for this name");
        assert!(refused.retry_after <= WINDOW && refused.retry_after > Duration::ZERO);
        assert!(limiter.allow("bert", ip).is_ok());
        assert!(limiter.allow("anna", [127, 0, 0, 2].into()).is_ok());
    }

    #[test]
    fn one_address_trying_name_after_name_is_refused_until_its_minute_is_over() {
        let limiter = LoginLimiter::default();
        let start = Instant::now();
        for n in 0..PER_ADDRESS {
            assert!(
                limiter
                    .allow_at(&format!("name-{n}"), TABLET, start)
                    .is_ok()
            );
        }
        let refused = limiter.allow_at("one-more", TABLET, start).unwrap_err();
        assert_eq!(refused.reason, "Too many sign-in attempts from this device");
        assert_eq!(refused.retry_after, WINDOW);
        let other: IpAddr = [10, 0, 0, 8].into();
        assert!(limiter.allow_at("one-more", other, start).is_ok());
        assert!(limiter.allow_at("one-more", TABLET, start + WINDOW).is_ok());
    }

    #[test]
    fn a_flood_of_unique_long_names_keeps_the_tables_bounded() {
        let limiter = LoginLimiter::new(PER_NAME, u32::MAX, 1_000);
        let long = "x".repeat(60 * 1024);
        let start = Instant::now();
        for n in 0..5_000u32 {
            let ip = IpAddr::from(n.to_be_bytes());
            let at = start + Duration::from_millis(u64::from(n));
            assert!(limiter.allow_at(&format!("{long}{n}"), ip, at).is_ok());
        }
        assert!(limiter.len() <= 2 * 1_000, "{} counters", limiter.len());
    }

    #[test]
    fn a_full_table_drops_the_oldest_counter_not_a_fresh_one() {
        let mut counters = Counters::new(1, 2);
        let start = Instant::now();
        counters.count(1, start).unwrap();
        counters.count(2, start + Duration::from_secs(1)).unwrap();
        counters.count(3, start + Duration::from_secs(2)).unwrap();
        assert!(!counters.windows.contains_key(&1));
        assert!(counters.count(2, start + Duration::from_secs(3)).is_err());
    }

    #[test]
    fn names_share_a_key_regardless_of_case_and_beyond_the_cap() {
        assert_eq!(name_key("Anna"), name_key("anna"));
        let long = "a".repeat(NAME_KEY_CHARS);
        assert_eq!(name_key(&format!("{long}1")), name_key(&format!("{long}2")));
        assert_ne!(name_key("anna"), name_key("anne"));
    }
}
