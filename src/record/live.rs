//! Live view: the same messages as the MCAP file, streamed to Foxglove over the Foxglove
//! SDK's WebSocket server (cargo feature `live`; subprotocol `foxglove.sdk.v1`).

/// A running WebSocket server and its channels (one per topic).
#[cfg(feature = "live")]
pub struct Live {
    ctx: std::sync::Arc<foxglove::Context>,
    _server: foxglove::WebSocketServerHandle,
    channels: std::collections::BTreeMap<u16, std::sync::Arc<foxglove::RawChannel>>,
}

#[cfg(feature = "live")]
impl Live {
    /// Starts a server on `addr` (`HOST:PORT`; default port 8765).
    pub fn start(addr: &str) -> Result<Self, String> {
        let (host, port) = match addr.rsplit_once(':') {
            Some((h, p)) => (h.to_string(), p.parse::<u16>().map_err(|_| format!("--live {addr}: bad port"))?),
            None => (addr.to_string(), 8765),
        };
        let ctx = foxglove::Context::new();
        let server = foxglove::WebSocketServer::new()
            .name("sypka")
            .bind(host, port)
            .context(&ctx)
            .start_blocking()
            .map_err(|e| format!("--live {addr}: cannot start the WebSocket server: {e}"))?;
        Ok(Live { ctx, _server: server, channels: Default::default() })
    }

    /// Advertises a channel under the id the MCAP file uses for it.
    pub fn add_channel(&mut self, id: u16, topic: &str, schema: &str, schema_encoding: &str, schema_data: &[u8], encoding: &str) {
        let built = self
            .ctx
            .channel_builder(topic)
            .message_encoding(encoding)
            .schema(foxglove::Schema::new(schema, schema_encoding, schema_data.to_vec()))
            .build_raw();
        if let Ok(c) = built {
            self.channels.insert(id, c);
        }
    }

    /// Publishes one encoded message stamped with simulated time `t` (ns).
    pub fn publish(&self, id: u16, t: u64, data: &[u8]) {
        if let Some(c) = self.channels.get(&id) {
            c.log_with_meta(data, foxglove::PartialMetadata::with_log_time(t));
        }
    }
}

/// Without the `live` feature there is no server; asking for one is an input error.
#[cfg(not(feature = "live"))]
pub struct Live;

#[cfg(not(feature = "live"))]
impl Live {
    /// Always fails: this build has no live view.
    pub fn start(addr: &str) -> Result<Self, String> {
        Err(format!("--live {addr}: this sypka was built without the `live` feature (cargo build --release --features live)"))
    }
    /// Never called.
    pub fn add_channel(&mut self, _: u16, _: &str, _: &str, _: &str, _: &[u8], _: &str) {}
    /// Never called.
    pub fn publish(&self, _: u16, _: u64, _: &[u8]) {}
}
