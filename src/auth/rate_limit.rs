//! Login attempts are limited per (user name, client IP), so guessing a PIN is slow while one
//! operator's typos never lock out another tablet.

use std::net::IpAddr;
use std::num::NonZeroU32;

use governor::{DefaultKeyedRateLimiter, Quota, RateLimiter};

pub struct LoginLimiter {
    limiter: DefaultKeyedRateLimiter<(String, IpAddr)>,
}

impl LoginLimiter {
    /// `burst` attempts at once, then one more every `per_attempt`.
    pub fn new(burst: NonZeroU32, per_attempt: std::time::Duration) -> Self {
        let quota = Quota::with_period(per_attempt)
            .unwrap_or_else(|| Quota::per_minute(NonZeroU32::MIN))
            .allow_burst(burst);
        Self {
            limiter: RateLimiter::keyed(quota),
        }
    }

    /// Counts an attempt; false when the limit is reached.
    pub fn allow(&self, user_name: &str, ip: IpAddr) -> bool {
        self.limiter
            .check_key(&(user_name.to_lowercase(), ip))
            .is_ok()
    }
}

impl Default for LoginLimiter {
    /// Five attempts, then one every 12 s (five a minute).
    fn default() -> Self {
        Self::new(
            NonZeroU32::new(5).unwrap_or(NonZeroU32::MIN),
            std::time::Duration::from_secs(12),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_is_per_user_and_ip() {
        let limiter = LoginLimiter::default();
        let ip: IpAddr = [127, 0, 0, 1].into();
        for _ in 0..5 {
            assert!(limiter.allow("anna", ip));
        }
        assert!(!limiter.allow("Anna", ip));
        assert!(limiter.allow("bert", ip));
        assert!(limiter.allow("anna", [127, 0, 0, 2].into()));
    }
}
