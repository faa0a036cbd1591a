//! TLS for `mqtts://`: a rustls client config (ring provider) from PEM
//! files: the CA that signed the broker's certificate (default: the
//! system's bundle) and, optionally, a client certificate and key. Every
//! file fault names its key.

use crate::config::{ConfigError, MqttSinkConfig};
use crate::error::Error;
use rumqttc::{TlsConfiguration, Transport};
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use std::sync::Arc;

/// Debian's (and most distributions') CA bundle.
pub const SYSTEM_CA_BUNDLE: &str = "/etc/ssl/certs/ca-certificates.crt";

fn problem(key: &str, path: &str, what: impl std::fmt::Display) -> Error {
    Error::Config(ConfigError::Invalid {
        path: "[sinks.mqtt]".into(),
        problems: vec![format!("sinks.mqtt.{key} = {path:?} {what}")],
    })
}

fn read(key: &str, path: &str) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| problem(key, path, format!("cannot be read: {e}")))
}

fn certs(key: &str, path: &str) -> Result<Vec<CertificateDer<'static>>, Error> {
    let pem = read(key, path)?;
    let certs: Vec<_> = rustls_pemfile::certs(&mut &pem[..])
        .collect::<Result<_, _>>()
        .map_err(|e| problem(key, path, format!("is not PEM: {e}")))?;
    if certs.is_empty() {
        return Err(problem(key, path, "holds no PEM certificate"));
    }
    Ok(certs)
}

fn private_key(path: &str) -> Result<PrivateKeyDer<'static>, Error> {
    let pem = read("key_file", path)?;
    rustls_pemfile::private_key(&mut &pem[..])
        .map_err(|e| problem("key_file", path, format!("is not PEM: {e}")))?
        .ok_or_else(|| problem("key_file", path, "holds no PEM private key"))
}

/// The transport of an `mqtts://` broker.
pub fn transport(cfg: &MqttSinkConfig) -> Result<Transport, Error> {
    let (ca_key, ca_path) = match &cfg.ca_file {
        Some(p) => ("ca_file", p.as_str()),
        None => ("ca_file (default)", SYSTEM_CA_BUNDLE),
    };
    let mut roots = rustls::RootCertStore::empty();
    for c in certs(ca_key, ca_path)? {
        roots
            .add(c)
            .map_err(|e| problem(ca_key, ca_path, format!("holds a bad CA certificate: {e}")))?;
    }
    // Design: ring, not aws-lc-rs (cmake, hard to cross-build for ARM).
    // rustls 0.23.48 marks ring's provider deprecated for its lack of
    // post-quantum key exchange; classic ECDHE is what MQTT brokers speak.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let builder = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| problem("url", &cfg.url, format!("TLS setup failed: {e}")))?
        .with_root_certificates(roots);
    let config = match (&cfg.cert_file, &cfg.key_file) {
        (Some(cert), Some(key)) => builder
            .with_client_auth_cert(certs("cert_file", cert)?, private_key(key)?)
            .map_err(|e| {
                problem(
                    "cert_file",
                    cert,
                    format!("does not go with sinks.mqtt.key_file {key:?}: {e}"),
                )
            })?,
        _ => builder.with_no_client_auth(),
    };
    Ok(Transport::tls_with_config(TlsConfiguration::Rustls(
        Arc::new(config),
    )))
}
