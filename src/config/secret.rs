//! A secret setting (the first admin's password, a webhook's signing key): read like a
//! string, never printed, so `Debug` of the settings can go into a log.

use std::fmt;

use serde::Deserialize;

#[derive(Clone, Deserialize, PartialEq, Eq)]
#[serde(transparent)]
pub struct Secret(String);

impl Secret {
    pub fn new(value: impl Into<String>) -> Self {
        Self(value.into())
    }

    /// The secret itself, for the one place that uses it.
    pub fn expose(&self) -> &str {
        &self.0
    }
}

impl From<&str> for Secret {
    fn from(value: &str) -> Self {
        Self::new(value)
    }
}

impl From<String> for Secret {
    fn from(value: String) -> Self {
        Self(value)
    }
}

impl fmt::Debug for Secret {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Secret([redacted])")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn debug_never_shows_the_secret() {
        let settings = crate::config::Settings {
            admin_password: Some("hunter2-admin".into()),
            webhooks: vec![crate::config::WebhookSettings {
                url: "http://127.0.0.1:9/hook".into(),
                secret: "sixteen-characters-key".into(),
            }],
            ..Default::default()
        };
        let printed = format!("{settings:?}");
        assert!(!printed.contains("hunter2-admin"), "{printed}");
        assert!(!printed.contains("sixteen-characters-key"), "{printed}");
        assert!(printed.contains("[redacted]"));
    }
}
