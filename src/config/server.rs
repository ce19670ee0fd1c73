//! `[server]`: how the line reaches uframe. TLS in the server itself (a certificate and its
//! key), and the reverse proxies trusted to say, in `X-Forwarded-Proto` and
//! `X-Forwarded-For`, how and from where a request came.

use std::net::IpAddr;
use std::path::PathBuf;
use std::str::FromStr;

use serde::Deserialize;

use super::{ConfigError, invalid};

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServerSettings {
    /// The certificate chain (PEM) the server presents; with `tls_key`, the server speaks
    /// HTTPS only. Neither: plain HTTP.
    pub tls_cert: Option<PathBuf>,
    /// The certificate's private key (PEM: PKCS #8, PKCS #1 or SEC1).
    pub tls_key: Option<PathBuf>,
    /// Peers (addresses or CIDR ranges) whose forwarding headers are believed; from any other
    /// peer they are ignored.
    pub trusted_proxies: Vec<AddressRange>,
}

impl ServerSettings {
    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        match (&self.tls_cert, &self.tls_key) {
            (Some(_), None) => Err(invalid(
                "server.tls_key",
                "tls_cert is set without tls_key: set both (the certificate and its private \
                 key) or neither",
            )),
            (None, Some(_)) => Err(invalid(
                "server.tls_cert",
                "tls_key is set without tls_cert: set both (the certificate and its private \
                 key) or neither",
            )),
            _ => Ok(()),
        }
    }

    /// Both files, when the server is to speak TLS.
    pub fn tls_files(&self) -> Option<(&PathBuf, &PathBuf)> {
        self.tls_cert.as_ref().zip(self.tls_key.as_ref())
    }

    pub fn is_trusted_proxy(&self, peer: IpAddr) -> bool {
        self.trusted_proxies
            .iter()
            .any(|range| range.contains(peer))
    }
}

/// One address (`10.0.0.5`, `::1`) or a CIDR range (`10.0.0.0/24`, `fd00::/8`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct AddressRange {
    network: IpAddr,
    prefix_bits: u8,
}

impl AddressRange {
    pub fn contains(&self, ip: IpAddr) -> bool {
        let ip = ip.to_canonical();
        match (self.network, ip) {
            (IpAddr::V4(net), IpAddr::V4(ip)) => same_prefix(
                net.to_bits().into(),
                ip.to_bits().into(),
                32,
                self.prefix_bits,
            ),
            (IpAddr::V6(net), IpAddr::V6(ip)) => {
                same_prefix(net.to_bits(), ip.to_bits(), 128, self.prefix_bits)
            }
            _ => false,
        }
    }
}

/// Whether the first `prefix_bits` of two `width`-bit addresses agree.
fn same_prefix(a: u128, b: u128, width: u8, prefix_bits: u8) -> bool {
    let host_bits = u32::from(width - prefix_bits);
    a.checked_shr(host_bits).unwrap_or(0) == b.checked_shr(host_bits).unwrap_or(0)
}

impl FromStr for AddressRange {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (address, prefix) = match text.split_once('/') {
            Some((address, prefix)) => (address, Some(prefix)),
            None => (text, None),
        };
        let network = IpAddr::from_str(address)
            .map_err(|_| format!("`{text}` is not an IP address or a CIDR range"))?
            .to_canonical();
        let width = if network.is_ipv4() { 32 } else { 128 };
        let prefix_bits = match prefix {
            None => width,
            Some(bits) => bits
                .parse::<u8>()
                .ok()
                .filter(|bits| *bits <= width)
                .ok_or_else(|| {
                    format!("`{text}`: the prefix after `/` must be 0 to {width} bits")
                })?,
        };
        Ok(Self {
            network,
            prefix_bits,
        })
    }
}

impl TryFrom<String> for AddressRange {
    type Error = String;

    fn try_from(text: String) -> Result<Self, Self::Error> {
        text.parse()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(text: &str) -> AddressRange {
        text.parse().unwrap()
    }

    fn ip(text: &str) -> IpAddr {
        text.parse().unwrap()
    }

    #[test]
    fn an_address_matches_itself_only() {
        assert!(range("127.0.0.1").contains(ip("127.0.0.1")));
        assert!(!range("127.0.0.1").contains(ip("127.0.0.2")));
        assert!(range("::1").contains(ip("::1")));
        assert!(!range("::1").contains(ip("127.0.0.1")));
    }

    #[test]
    fn a_range_matches_its_prefix_and_mapped_v4_addresses() {
        assert!(range("10.1.0.0/16").contains(ip("10.1.255.7")));
        assert!(!range("10.1.0.0/16").contains(ip("10.2.0.1")));
        assert!(range("10.1.0.0/16").contains(ip("::ffff:10.1.2.3")));
        assert!(range("0.0.0.0/0").contains(ip("192.168.1.1")));
        assert!(range("fd00::/8").contains(ip("fd12::1")));
        assert!(!range("fd00::/8").contains(ip("fe80::1")));
    }

    #[test]
    fn a_bad_range_is_refused_with_the_text() {
        for bad in ["10.0.0.0/33", "::/129", "proxy.local", "10.0.0.0/x", ""] {
            let err = bad.parse::<AddressRange>().unwrap_err();
            assert!(err.contains(&format!("`{bad}`")), "{bad}: {err}");
        }
    }

    #[test]
    fn tls_takes_both_files_or_neither() {
        let cert_only = ServerSettings {
            tls_cert: Some("cert.pem".into()),
            ..ServerSettings::default()
        };
        let err = cert_only.validate().unwrap_err().to_string();
        assert!(err.contains("server.tls_key"), "{err}");
        let key_only = ServerSettings {
            tls_key: Some("key.pem".into()),
            ..ServerSettings::default()
        };
        let err = key_only.validate().unwrap_err().to_string();
        assert!(err.contains("server.tls_cert"), "{err}");
        assert!(ServerSettings::default().validate().is_ok());
    }
}
