//! Hashing and random tokens. Passwords and PINs are hashed with argon2 (slow on purpose);
//! session and API tokens are long random values, so a fast SHA-256 is enough to store them.

use std::cell::RefCell;

use argon2::password_hash::{Output, PasswordHash, PasswordHasher, SaltString};
use argon2::{Algorithm, Argon2, Block, Params, Version};
use rand_core::{OsRng, RngCore};
use sha2::{Digest, Sha256};

use super::argon2_threads::{NoArgon2Thread, on_argon2_thread};

pub fn hash_secret(secret: &str) -> Result<String, argon2::password_hash::Error> {
    let salt = SaltString::generate(&mut OsRng);
    Ok(Argon2::default()
        .hash_password(secret.as_bytes(), &salt)?
        .to_string())
}

thread_local! {
    /// The memory argon2 works in (19 MiB with the default parameters), kept per thread and
    /// reused: allocated afresh for every check, the allocator kept about ten of them per
    /// thread after a burst of sign-ins (20 checks took a server from 28 MB to 390 MB).
    static WORK_MEMORY: RefCell<Vec<Block>> = const { RefCell::new(Vec::new()) };
}

/// False for a wrong secret and for an unreadable stored hash alike. What argon2's own
/// `verify_password` does (the stored hash's algorithm, version, parameters and salt; a
/// constant-time comparison), in this thread's reused memory.
pub fn verify_secret(hash: &str, secret: &str) -> bool {
    matches_hash(hash, secret).unwrap_or(false)
}

fn matches_hash(hash: &str, secret: &str) -> Result<bool, argon2::password_hash::Error> {
    let stored = PasswordHash::new(hash)?;
    let (Some(salt), Some(expected)) = (stored.salt, stored.hash) else {
        return Ok(false);
    };
    let version = stored.version.map(Version::try_from).transpose()?;
    let params = Params::try_from(&stored)?;
    let argon2 = Argon2::new(
        Algorithm::try_from(stored.algorithm)?,
        version.unwrap_or_default(),
        params.clone(),
    );
    let mut salt_bytes = [0u8; 64];
    let salt = salt.decode_b64(&mut salt_bytes)?;
    let computed = Output::init_with(expected.len(), |out| {
        WORK_MEMORY.with_borrow_mut(|memory| {
            memory.resize(params.block_count(), Block::default());
            let hashed = argon2.hash_password_into_with_memory(
                secret.as_bytes(),
                salt,
                out,
                &mut memory[..],
            );
            // What is left there derives from the secret.
            memory.fill(Block::default());
            hashed
        })?;
        Ok(())
    })?;
    // `Output`'s equality is constant-time.
    Ok(computed == expected)
}

/// Why a secret could not be hashed.
#[derive(Debug, thiserror::Error)]
pub enum HashError {
    #[error("{0}")]
    Argon2(argon2::password_hash::Error),
    #[error("{0}")]
    Threads(#[from] NoArgon2Thread),
}

/// [`hash_secret`] on an argon2 thread (it takes tens of milliseconds of CPU and 19 MiB).
pub async fn hash_secret_async(secret: String) -> Result<String, HashError> {
    on_argon2_thread(move || hash_secret(&secret))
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
    fn the_check_agrees_with_argon2_for_other_algorithms_and_parameters() {
        for algorithm in [Algorithm::Argon2id, Algorithm::Argon2i, Algorithm::Argon2d] {
            let params = Params::new(8 * 1024, 1, 2, Some(24)).unwrap();
            let argon2 = Argon2::new(algorithm, Version::V0x10, params);
            let salt = SaltString::generate(&mut OsRng);
            let hash = argon2.hash_password(b"s3cret", &salt).unwrap().to_string();
            assert!(verify_secret(&hash, "s3cret"), "{hash}");
            assert!(!verify_secret(&hash, "s3cres"), "{hash}");
        }
    }

    #[test]
    fn every_check_on_a_thread_works_in_the_same_memory() {
        let hash = hash_secret("1234").unwrap();
        let blocks = Params::try_from(&PasswordHash::new(&hash).unwrap())
            .unwrap()
            .block_count();
        for _ in 0..3 {
            assert!(!verify_secret(&hash, "4321"));
            let (len, capacity) = WORK_MEMORY.with_borrow(|m| (m.len(), m.capacity()));
            assert_eq!((len, capacity), (blocks, blocks));
        }
    }

    #[test]
    fn pins_are_four_to_eight_digits() {
        assert!(is_valid_pin("1234") && is_valid_pin("12345678"));
        assert!(!is_valid_pin("123") && !is_valid_pin("123456789") && !is_valid_pin("12a4"));
    }
}
