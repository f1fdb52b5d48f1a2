//! Live view (feature `live`): `sypka run --live` serves the run over the Foxglove SDK
//! WebSocket protocol; a scripted client on loopback sees the advertised topics, subscribes
//! to `/stats` and receives its messages.
#![cfg(feature = "live")]

use std::net::TcpListener;
use std::path::Path;
use std::process::{Command, Stdio};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

#[test]
fn a_scripted_client_receives_the_run() {
    let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("live.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sypka"))
        .args(["run", root.join("scenarios/rebound.ron").to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
        .args(["--set", "duration=1000.0", "--live", &format!("127.0.0.1:{port}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut ws = None;
    for _ in 0..100 {
        let mut req = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        if let Ok((s, _)) = tungstenite::connect(req) {
            ws = Some(s);
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let mut ws = ws.expect("the live server accepts a connection");
    let mut stats_id = None;
    let mut topics = Vec::new();
    let mut got = 0;
    for _ in 0..2000 {
        match ws.read().unwrap() {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["op"] == "advertise" {
                    for c in v["channels"].as_array().unwrap() {
                        let topic = c["topic"].as_str().unwrap().to_string();
                        if topic == "/stats" {
                            stats_id = c["id"].as_u64();
                        }
                        topics.push(topic);
                    }
                    if let Some(id) = stats_id {
                        let sub = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": id}]});
                        ws.send(Message::Text(sub.to_string().into())).unwrap();
                    }
                }
            }
            // opcode 1 = message data: subscription id (u32), log time (u64), payload.
            Message::Binary(b) if b[0] == 1 && b.len() > 13 => {
                let v: serde_json::Value = serde_json::from_slice(&b[13..]).unwrap();
                assert!(v["kinetic_energy"].is_number(), "{v}");
                got += 1;
                if got >= 3 {
                    break;
                }
            }
            _ => {}
        }
    }
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let status = child.wait().unwrap();
    assert!(topics.iter().any(|t| t == "/particles") && topics.iter().any(|t| t == "/geometry"), "{topics:?}");
    assert!(got >= 3, "received {got} /stats messages");
    assert_eq!(status.code(), Some(130));
}
