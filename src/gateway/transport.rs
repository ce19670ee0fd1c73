//! How a request reached the server: over TLS or not, and from which client address. The
//! connection says it ([`Peer`]); a configured trusted proxy may say it instead, in
//! `X-Forwarded-Proto` and `X-Forwarded-For`. From any other peer those headers are ignored,
//! so a client cannot make itself look secure or hide its address from the login limiter.

use std::net::{IpAddr, SocketAddr};

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::HeaderMap;
use axum::http::request::Parts;

use super::{AppState, WebError};
use crate::config::ServerSettings;

/// The connection a request came on, as the listener accepted it.
#[derive(Clone, Copy, Debug)]
pub struct Peer {
    pub addr: SocketAddr,
    /// The listener spoke TLS on it.
    pub tls: bool,
}

/// What a handler needs to know of the transport.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transport {
    /// The browser reached uframe over TLS (directly, or through a trusted TLS proxy), so
    /// cookies get `Secure`.
    pub secure: bool,
    /// The client's address: the peer's, or the one a trusted proxy forwarded for.
    pub client: IpAddr,
}

impl Transport {
    pub fn of(peer: Peer, headers: &HeaderMap, server: &ServerSettings) -> Self {
        let direct = Self {
            secure: peer.tls,
            client: peer.addr.ip(),
        };
        if !server.is_trusted_proxy(peer.addr.ip()) {
            return direct;
        }
        Self {
            secure: peer.tls || forwarded_proto_is_https(headers),
            client: forwarded_client(headers, server).unwrap_or(direct.client),
        }
    }
}

/// The last `X-Forwarded-Proto` entry: the one the proxy next to uframe wrote.
fn forwarded_proto_is_https(headers: &HeaderMap) -> bool {
    last_entries(headers, "x-forwarded-proto")
        .next()
        .is_some_and(|proto| proto.eq_ignore_ascii_case("https"))
}

/// The client in `X-Forwarded-For`, read from the right (each proxy appends the peer it
/// saw): the first entry that is not itself a trusted proxy. An entry that is no address
/// ends the walk, so a client cannot get past it.
fn forwarded_client(headers: &HeaderMap, server: &ServerSettings) -> Option<IpAddr> {
    let mut client = None;
    for entry in last_entries(headers, "x-forwarded-for") {
        let Ok(ip) = entry.parse::<IpAddr>() else {
            break;
        };
        client = Some(ip);
        if !server.is_trusted_proxy(ip) {
            break;
        }
    }
    client
}

/// The comma-separated entries of every `name` header, last first.
fn last_entries<'h>(headers: &'h HeaderMap, name: &str) -> impl Iterator<Item = &'h str> {
    let values: Vec<&str> = headers
        .get_all(name)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .map(str::trim)
        .collect();
    values.into_iter().rev()
}

impl FromRequestParts<AppState> for Transport {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, WebError> {
        let ConnectInfo(peer) = parts
            .extensions
            .get::<ConnectInfo<Peer>>()
            .copied()
            .ok_or_else(|| WebError::internal("the listener did not say who the peer is"))?;
        Ok(Self::of(peer, &parts.headers, &state.settings.server))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn server(trusted: &[&str]) -> ServerSettings {
        ServerSettings {
            trusted_proxies: trusted.iter().map(|t| t.parse().unwrap()).collect(),
            ..ServerSettings::default()
        }
    }

    fn peer(addr: &str, tls: bool) -> Peer {
        Peer {
            addr: SocketAddr::new(addr.parse().unwrap(), 40000),
            tls,
        }
    }

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut map = HeaderMap::new();
        for (name, value) in pairs {
            map.append(*name, value.parse().unwrap());
        }
        map
    }

    fn ip(text: &str) -> IpAddr {
        text.parse().unwrap()
    }

    #[test]
    fn an_untrusted_peer_is_taken_as_it_is() {
        let sent = headers(&[
            ("x-forwarded-proto", "https"),
            ("x-forwarded-for", "10.9.9.9"),
        ]);
        let seen = Transport::of(peer("192.168.1.20", false), &sent, &server(&["127.0.0.1"]));
        assert_eq!(
            seen,
            Transport {
                secure: false,
                client: ip("192.168.1.20")
            }
        );
        let direct_tls = Transport::of(peer("192.168.1.20", true), &sent, &server(&[]));
        assert!(direct_tls.secure);
    }

    #[test]
    fn a_trusted_proxy_says_the_scheme_and_the_client() {
        let sent = headers(&[
            ("x-forwarded-proto", "https"),
            ("x-forwarded-for", "192.168.1.20"),
        ]);
        let seen = Transport::of(peer("127.0.0.1", false), &sent, &server(&["127.0.0.1"]));
        assert_eq!(
            seen,
            Transport {
                secure: true,
                client: ip("192.168.1.20")
            }
        );
        let plain = headers(&[("x-forwarded-proto", "http")]);
        let seen = Transport::of(peer("127.0.0.1", false), &plain, &server(&["127.0.0.0/8"]));
        assert_eq!(
            seen,
            Transport {
                secure: false,
                client: ip("127.0.0.1")
            }
        );
    }

    #[test]
    fn the_client_is_the_rightmost_address_that_is_not_a_trusted_proxy() {
        // The client wrote 6.6.6.6 itself; the outer proxy 10.0.0.2 saw 192.168.1.20.
        let sent = headers(&[("x-forwarded-for", "6.6.6.6, 192.168.1.20, 10.0.0.2")]);
        let seen = Transport::of(
            peer("127.0.0.1", false),
            &sent,
            &server(&["127.0.0.1", "10.0.0.0/24"]),
        );
        assert_eq!(seen.client, ip("192.168.1.20"));
        let split = headers(&[
            ("x-forwarded-for", "6.6.6.6"),
            ("x-forwarded-for", "192.168.1.21"),
        ]);
        let seen = Transport::of(peer("127.0.0.1", false), &split, &server(&["127.0.0.1"]));
        assert_eq!(seen.client, ip("192.168.1.21"));
    }

    #[test]
    fn an_entry_that_is_no_address_stops_the_walk() {
        let sent = headers(&[("x-forwarded-for", "6.6.6.6, junk, 10.0.0.2")]);
        let seen = Transport::of(
            peer("127.0.0.1", false),
            &sent,
            &server(&["127.0.0.1", "10.0.0.0/24"]),
        );
        assert_eq!(seen.client, ip("10.0.0.2"));
        let only_junk = headers(&[("x-forwarded-for", "junk")]);
        let seen = Transport::of(
            peer("127.0.0.1", false),
            &only_junk,
            &server(&["127.0.0.1"]),
        );
        assert_eq!(seen.client, ip("127.0.0.1"));
    }
}
