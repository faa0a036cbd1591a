//! The MQTT sink (rumqttc, synchronous client): the topic tree of
//! interfaces.md under `<prefix>/<device_id>/`, the Last Will, Home
//! Assistant discovery, TLS and login, and reconnection with backoff.
//!
//! Design: two threads. The sink thread (frames from the pipeline) only
//! ever calls `try_publish`, so a stalled or absent broker never blocks it:
//! what the client cannot take now is kept by `state` (the latest count and
//! status, a bounded event queue) or, for poses and stats, counted and let
//! go. The connection thread drives rumqttc's event loop, reconnects with
//! backoff, and on every connect flushes the retained state the broker is
//! owed. The state machine itself (`state`) has no I/O.

pub mod state;
mod tls;
pub mod topics;

use super::{Delivery, Output, Sink, SinkError};
use crate::config::{BrokerUrl, ConfigError, MqttSinkConfig};
use crate::error::Error;
use crate::pipeline::stats::Snapshot;
use rumqttc::{
    Client, ConnectReturnCode, ConnectionError, Event, LastWill, MqttOptions, NetworkOptions,
    Outgoing, Packet, QoS, RecvError,
};
use state::{Pending, PosesDecision, PublishState};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use topics::{Topics, OFFLINE, ONLINE};

/// Requests rumqttc holds between us and the socket.
const CHANNEL: usize = 64;
/// The socket's send buffer (the kernel doubles it): with a stalled broker
/// at most this much waits in the kernel, so the stall reaches `CHANNEL`
/// and is counted as undelivered within a second, instead of megabytes of
/// stale poses piling up and arriving late.
const SEND_BUFFER: u32 = 64 * 1024;
const BACKOFF_MIN: Duration = Duration::from_millis(500);
const BACKOFF_MAX: Duration = Duration::from_secs(30);
/// How long `finish` waits for `offline` and the disconnect to go out.
const FINISH_WAIT: Duration = Duration::from_secs(2);

struct Shared {
    state: Mutex<PublishState>,
    topics: Topics,
    stop: AtomicBool,
}

impl Shared {
    fn state(&self) -> MutexGuard<'_, PublishState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

pub struct MqttSink {
    client: Client,
    shared: Arc<Shared>,
    conn: Option<JoinHandle<()>>,
    started: Instant,
    broker: String,
}

fn config_problem(problem: String) -> Error {
    Error::Config(ConfigError::Invalid {
        path: "[sinks.mqtt]".into(),
        problems: vec![problem],
    })
}

impl MqttSink {
    /// Reads the credentials and TLS files and starts connecting in the
    /// background: an unreachable broker is retried, never fatal.
    pub fn open(cfg: &MqttSinkConfig) -> Result<MqttSink, Error> {
        let url = BrokerUrl::parse(&cfg.url)
            .map_err(|e| config_problem(format!("sinks.mqtt.url = {:?} {e}", cfg.url)))?;
        let device = cfg.device();
        let topics = Topics::new(
            &cfg.prefix,
            &device,
            cfg.ha_discovery.then_some(cfg.ha_prefix.as_str()),
        );
        let mut opts = MqttOptions::new(format!("mocapd-{device}"), url.host.clone(), url.port);
        opts.set_keep_alive(Duration::from_secs_f64(cfg.keep_alive_s))
            .set_clean_session(true)
            .set_max_packet_size(1 << 20, 1 << 20)
            .set_last_will(LastWill::new(
                topics.status.clone(),
                OFFLINE,
                QoS::AtLeastOnce,
                true,
            ));
        if let Some(user) = &cfg.username {
            let password = match &cfg.password_file {
                Some(p) => read_password(p)?,
                None => String::new(),
            };
            opts.set_credentials(user.clone(), password);
        }
        if url.tls {
            opts.set_transport(tls::transport(cfg)?);
        }
        let (client, mut conn) = Client::new(opts, CHANNEL);
        let mut net = NetworkOptions::new();
        net.set_tcp_send_buffer_size(SEND_BUFFER);
        // Poses are small and periodic: send each at once.
        net.set_tcp_nodelay(true);
        conn.eventloop.set_network_options(net);
        let shared = Arc::new(Shared {
            state: Mutex::new(PublishState::new(
                cfg.poses_max_hz,
                cfg.count_hold_s,
                cfg.events_queue,
                topics.discovery.len(),
            )),
            topics,
            stop: AtomicBool::new(false),
        });
        let broker = url.to_string();
        let (c2, s2, b2) = (client.clone(), shared.clone(), broker.clone());
        let conn = std::thread::Builder::new()
            .name("mqtt-connection".into())
            .spawn(move || connection_loop(conn, &c2, &s2, &b2))
            .map_err(|e| Error::io("sinks.mqtt: cannot start its connection thread", e))?;
        Ok(MqttSink {
            client,
            shared,
            conn: Some(conn),
            started: Instant::now(),
            broker,
        })
    }
}

fn read_password(path: &str) -> Result<String, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        config_problem(format!(
            "sinks.mqtt.password_file = {path:?} cannot be read: {e}"
        ))
    })?;
    // One line; a trailing newline (as editors write) is not part of it.
    Ok(text.trim_end_matches(['\n', '\r']).to_string())
}

/// Hands the client every message the state owes, in order, until the
/// client's queue is full (the rest waits for the next call).
fn flush(client: &Client, shared: &Shared, st: &mut PublishState) {
    while let Some(p) = st.pending() {
        let t = &shared.topics;
        let r = match p {
            Pending::Online => client.try_publish(&t.status, QoS::AtLeastOnce, true, ONLINE),
            Pending::Discovery(i) => {
                let (topic, payload) = &t.discovery[i];
                client.try_publish(topic, QoS::AtLeastOnce, true, payload.as_bytes())
            }
            Pending::Count(n) => {
                client.try_publish(&t.count, QoS::AtLeastOnce, true, n.to_string())
            }
            Pending::Event(e) => {
                let json = serde_json::to_vec(&e).expect("events serialise");
                client.try_publish(&t.events, QoS::AtLeastOnce, false, json)
            }
        };
        if r.is_err() {
            return;
        }
        st.sent(p);
    }
}

fn connection_loop(mut conn: rumqttc::Connection, client: &Client, shared: &Shared, broker: &str) {
    let mut backoff = BACKOFF_MIN;
    let mut failures = 0u32;
    let mut last_failure = String::new();
    let mut was_connected = false;
    loop {
        let stopping = shared.stop.load(Ordering::Relaxed);
        // Design: a blocking recv, not recv_timeout: a timeout cancels a
        // connect in progress, so a broker slower to answer than the
        // timeout could never be reached. `finish` ends this loop with a
        // disconnect (or leaves it to its connect timeout).
        match conn.recv() {
            Err(RecvError) => return,
            Ok(Ok(Event::Incoming(Packet::ConnAck(_)))) => {
                let again = if was_connected { "re" } else { "" };
                if failures > 0 {
                    tracing::info!(
                        "mqtt: {again}connected to {broker} after {failures} failed attempt(s)"
                    );
                } else {
                    tracing::info!("mqtt: {again}connected to {broker}");
                }
                (backoff, failures, was_connected) = (BACKOFF_MIN, 0, true);
                last_failure.clear();
                if let Some(ha) = &shared.topics.ha_status {
                    let _ = client.try_subscribe(ha, QoS::AtLeastOnce);
                }
                let mut st = shared.state();
                if st.events_dropped > 0 {
                    tracing::warn!(
                        "mqtt: {} entered/left event(s) were dropped while the broker was away \
                         (beyond sinks.mqtt.events_queue)",
                        st.events_dropped
                    );
                    st.events_dropped = 0;
                }
                st.on_connected();
                flush(client, shared, &mut st);
            }
            Ok(Ok(Event::Incoming(Packet::Publish(p)))) => {
                let ha = shared.topics.ha_status.as_deref();
                if Some(p.topic.as_str()) == ha && &p.payload[..] == ONLINE.as_bytes() {
                    tracing::info!("mqtt: Home Assistant is back; republishing discovery");
                    let mut st = shared.state();
                    st.on_ha_online();
                    flush(client, shared, &mut st);
                }
            }
            Ok(Ok(Event::Outgoing(Outgoing::Disconnect))) if stopping => return,
            Ok(Ok(_)) => {}
            Ok(Err(e)) => {
                shared.state().on_disconnected();
                if stopping {
                    return;
                }
                failures += 1;
                let why = describe(&e);
                let msg = format!(
                    "mqtt: {broker}: {why}; retrying in {:.1} s",
                    backoff.as_secs_f64()
                );
                // One line per kind of failure, not one per retry.
                if why != last_failure {
                    if was_connected && failures == 1 {
                        tracing::warn!("mqtt: connection to {broker} lost: {why}; reconnecting");
                    } else {
                        tracing::warn!("{msg}");
                    }
                    last_failure = why;
                } else {
                    tracing::debug!("{msg}");
                }
                sleep_unless(shared, backoff);
                backoff = (backoff * 2).min(BACKOFF_MAX);
            }
        }
    }
}

/// Sleeps `d`, waking early when the sink stops.
fn sleep_unless(shared: &Shared, d: Duration) {
    let end = Instant::now() + d;
    while Instant::now() < end && !shared.stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A connection failure in words an operator can act on.
fn describe(e: &ConnectionError) -> String {
    match e {
        ConnectionError::ConnectionRefused(code) => match code {
            ConnectReturnCode::BadUserNamePassword => {
                "the broker refused the login (bad user name or password: check sinks.mqtt.username and password_file)".into()
            }
            ConnectReturnCode::NotAuthorized => {
                "the broker refused the login (not authorised: check sinks.mqtt.username and password_file)".into()
            }
            other => format!("the broker refused the connection ({other:?})"),
        },
        ConnectionError::Io(io) => format!("cannot connect: {io}"),
        ConnectionError::Tls(t) => format!("TLS failed: {t}"),
        ConnectionError::NetworkTimeout => "connection timed out".into(),
        other => other.to_string(),
    }
}

impl Sink for MqttSink {
    fn name(&self) -> &'static str {
        "mqtt"
    }

    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError> {
        let now = self.started.elapsed().as_secs_f64();
        let decision = {
            let mut st = self.shared.state();
            st.on_frame(out.poses.t, out.poses.count, &out.events);
            flush(&self.client, &self.shared, &mut st);
            st.poses(now)
        };
        Ok(match decision {
            PosesDecision::RateLimited => Delivery::RateLimited,
            PosesDecision::Disconnected => Delivery::Undelivered,
            PosesDecision::Publish => {
                let json = serde_json::to_vec(&out.poses).expect("poses serialise");
                match self.client.try_publish(
                    &self.shared.topics.poses,
                    QoS::AtMostOnce,
                    false,
                    json,
                ) {
                    Ok(()) => Delivery::Sent,
                    Err(_) => Delivery::Undelivered,
                }
            }
        })
    }

    fn stats(&mut self, snap: &Snapshot) -> Result<(), SinkError> {
        if self.shared.state().is_connected() {
            let json = serde_json::to_vec(snap).expect("stats serialise");
            // QoS 0 and periodic: one the client cannot take now is let go.
            let _ =
                self.client
                    .try_publish(&self.shared.topics.stats, QoS::AtMostOnce, false, json);
        }
        Ok(())
    }

    /// Publishes `offline` (retained) and disconnects cleanly, so the
    /// broker does not fire the Last Will for a planned stop.
    fn finish(&mut self) -> Result<(), SinkError> {
        let connected = {
            let mut st = self.shared.state();
            flush(&self.client, &self.shared, &mut st);
            st.is_connected()
        };
        if connected {
            let t = &self.shared.topics.status;
            let _ = self.client.try_publish(t, QoS::AtLeastOnce, true, OFFLINE);
        }
        self.shared.stop.store(true, Ordering::Relaxed);
        let _ = self.client.try_disconnect();
        if let Some(h) = self.conn.take() {
            let end = Instant::now() + FINISH_WAIT;
            while !h.is_finished() && Instant::now() < end {
                std::thread::sleep(Duration::from_millis(10));
            }
            if h.is_finished() {
                let _ = h.join();
            } else {
                tracing::warn!(
                    "mqtt: {}: offline and the disconnect did not go out within {:?}",
                    self.broker,
                    FINISH_WAIT
                );
            }
        }
        Ok(())
    }
}
