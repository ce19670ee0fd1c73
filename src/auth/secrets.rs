//! Hashing and random tokens. Passwords and PINs are hashed with argon2 (slow on purpose);
//! session and API tokens are long random values, so a fast SHA-256 is enough to store them.

use argon2::Argon2;
use argon2::password_hash::{PasswordHash, PasswordHasher, PasswordVerifier, SaltString};
use rand_core::{OsRng, RngCore};
use sha2::{Digest, Sha256};

pub fn hash_secret(secret: &str) -> Result<String, argon2::password_hash::Error> {
    let salt = SaltString::generate(&mut OsRng);
    Ok(Argon2::default()
        .hash_password(secret.as_bytes(), &salt)?
        .to_string())
}

/// False for a wrong secret and for an unreadable stored hash alike.
pub fn verify_secret(hash: &str, secret: &str) -> bool {
    PasswordHash::new(hash)
        .map(|parsed| {
            Argon2::default()
                .verify_password(secret.as_bytes(), &parsed)
                .is_ok()
        })
        .unwrap_or(false)
}

/// Why a secret could not be hashed.
#[derive(Debug, thiserror::Error)]
pub enum HashError {
    #[error("{0}")]
    Argon2(argon2::password_hash::Error),
    #[error("{0}")]
    Task(#[from] tokio::task::JoinError),
}

/// [`hash_secret`] off the async runtime (argon2 takes tens of milliseconds of CPU).
pub async fn hash_secret_async(secret: String) -> Result<String, HashError> {
    tokio::task::spawn_blocking(move || hash_secret(&secret))
        .await?
        .map_err(HashError::Argon2)
}

/// 32 random bytes, hex encoded.
pub fn random_token() -> String {
    let mut bytes = [0u8; 32];
    OsRng.fill_bytes(&mut bytes);
    hex::encode(bytes)
}

pub fn token_hash(token: &str) -> String {
    hex::encode(Sha256::digest(token.as_bytes()))
}

/// Operators' PINs: 4 to 8 digits.
pub fn is_valid_pin(pin: &str) -> bool {
    (4..=8).contains(&pin.len()) && pin.bytes().all(|b| b.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hash_verifies_only_its_secret() {
        let hash = hash_secret("1234").unwrap();
        assert!(verify_secret(&hash, "1234"));
        assert!(!verify_secret(&hash, "1235"));
        assert!(!verify_secret("not a hash", "1234"));
    }

    #[test]
    fn pins_are_four_to_eight_digits() {
        assert!(is_valid_pin("1234") && is_valid_pin("12345678"));
        assert!(!is_valid_pin("123") && !is_valid_pin("123456789") && !is_valid_pin("12a4"));
    }
}
