//! Checking a sign-in's secret so that its cost does not tell which names exist: a name that
//! does not exist (or has no PIN) is checked against a hash of a random secret in its place,
//! so every sign-in with the same kind of secret runs the same number of argon2 checks.

use std::sync::OnceLock;

use super::argon2_threads::on_argon2_thread;
use super::secrets::{hash_secret, is_valid_pin, random_token, verify_secret};
use crate::store::User;

/// Whether `secret` is the PIN (when it looks like one) or the password of `user`; false for
/// an unknown user, after the same work as for a known one.
pub async fn check_sign_in(user: Option<&User>, secret: String) -> bool {
    let stored = StoredHashes::of(user);
    on_argon2_thread(move || stored.verify(&secret))
        .await
        .unwrap_or(false)
}

/// The hash an absent one is replaced with, made once with the same parameters as every
/// stored hash (so it costs what they cost). Empty only if argon2 cannot hash at all, in
/// which case no stored hash verifies either.
fn stand_in_hash() -> &'static str {
    static HASH: OnceLock<String> = OnceLock::new();
    HASH.get_or_init(|| hash_secret(&random_token()).unwrap_or_default())
}

/// A user's hashes as read, before the check (which runs off the async runtime).
struct StoredHashes {
    known: bool,
    pin: Option<String>,
    password: Option<String>,
}

impl StoredHashes {
    fn of(user: Option<&User>) -> Self {
        Self {
            known: user.is_some(),
            pin: user.and_then(|u| u.pin_hash.clone()),
            password: user.map(|u| u.password_hash.clone()),
        }
    }

    /// What `secret` is checked against, in order: the PIN's hash when the secret is shaped
    /// like a PIN, then the password's; a stand-in for each one that is absent.
    fn to_check(&self, secret: &str) -> Vec<&str> {
        let pin = is_valid_pin(secret).then(|| or_stand_in(&self.pin));
        pin.into_iter()
            .chain([or_stand_in(&self.password)])
            .collect()
    }

    fn verify(&self, secret: &str) -> bool {
        let matched = self
            .to_check(secret)
            .into_iter()
            .any(|hash| verify_secret(hash, secret));
        self.known && matched
    }
}

fn or_stand_in(hash: &Option<String>) -> &str {
    match hash {
        Some(hash) => hash,
        None => stand_in_hash(),
    }
}

#[cfg(test)]
mod tests {
    use argon2::password_hash::PasswordHash;

    use super::*;
    use crate::kinds::Role;

    fn user(pin: Option<&str>) -> User {
        User {
            id: 1,
            name: "anna".into(),
            role: Role::Operator,
            password_hash: hash_secret("correct horse").unwrap(),
            pin_hash: pin.map(|p| hash_secret(p).unwrap()),
        }
    }

    #[test]
    fn an_unknown_name_runs_as_many_argon2_checks_as_a_known_one() {
        let unknown = StoredHashes::of(None);
        let known = user(Some("4711"));
        let known = StoredHashes::of(Some(&known));
        for secret in ["1234", "a password"] {
            assert_eq!(
                unknown.to_check(secret).len(),
                known.to_check(secret).len(),
                "{secret}"
            );
            assert!(
                unknown
                    .to_check(secret)
                    .iter()
                    .all(|h| *h == stand_in_hash())
            );
        }
        assert_eq!(unknown.to_check("1234").len(), 2);
    }

    #[test]
    fn the_stand_in_costs_what_a_stored_hash_costs() {
        let stored = hash_secret("x").unwrap();
        let stored = PasswordHash::new(&stored).unwrap();
        let stand_in = PasswordHash::new(stand_in_hash()).unwrap();
        assert_eq!(stand_in.algorithm, stored.algorithm);
        assert_eq!(stand_in.params, stored.params);
    }

    #[test]
    fn a_secret_verifies_only_for_its_user() {
        let anna = user(Some("4711"));
        let anna = StoredHashes::of(Some(&anna));
        assert!(anna.verify("4711") && anna.verify("correct horse"));
        assert!(!anna.verify("4712"));
        let without_pin = user(None);
        assert!(!StoredHashes::of(Some(&without_pin)).verify("4711"));
        assert!(!StoredHashes::of(None).verify("correct horse"));
    }
}
