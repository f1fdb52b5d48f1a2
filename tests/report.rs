//! `sypka report` writes one page a client can be sent (issue: results where engineers
//! look): self-contained (no script, stylesheet, font or image fetched: CI opens it in
//! headless Chromium and fails on any request, `tools/shoot_report.js`), with the mass
//! balance, a section per sensor, and means that are those of `inspect --csv`.
//!
//! - The page of `tests/scenarios/good/drop_through_sensor.ron` (1 kg/s poured through a
//!   flow sensor) refers to nothing outside itself, has the mass balance and the sensor's
//!   section, and its mean flow over the last half of the run equals the mean of
//!   `inspect --csv`'s rows over that span (within 1e-12 relative: the same f64 values,
//!   summed in the same order), and the factory's 1 kg/s within 2 %.
//! - The rebound run's page draws the plate's liner map (the second sphere lands on it).

use std::path::{Path, PathBuf};

mod common;
use common::{sypka, tmp};

fn run(scenario: &str, name: &str) -> PathBuf {
    let out = tmp(name);
    let scn = Path::new(env!("CARGO_MANIFEST_DIR")).join(scenario);
    let o = sypka().args(["run", scn.to_str().unwrap(), "-q", "-o", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn report(mcap: &Path) -> String {
    let html = mcap.with_extension("html");
    let o = sypka().arg("report").arg(mcap).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(html).unwrap()
}

/// The `data-mean` of `topic`'s `field` in the page.
fn mean_in(page: &str, topic: &str, field: &str) -> f64 {
    let key = format!("data-topic=\"{topic}\" data-field=\"{field}\" data-mean=\"");
    let at = page.find(&key).unwrap_or_else(|| panic!("no mean of {topic} {field}")) + key.len();
    page[at..at + page[at..].find('"').unwrap()].parse().unwrap()
}

#[test]
fn the_page_stands_alone_and_its_means_are_the_csv_means() {
    let mcap = run("tests/scenarios/good/drop_through_sensor.ron", "report_drop.mcap");
    let page = report(&mcap);
    for outside in ["http:", "https:", "<script", "<link", "<img", "url(", "@import", "src="] {
        assert!(!page.contains(outside), "the page holds '{outside}'");
    }
    assert!(page.contains("<section id=\"/sensors/through\">"), "a section per sensor");
    assert!(page.contains("id=\"mass\"") && page.contains("inserted <b>"), "the mass balance");

    let dir = tmp("report_drop_csv");
    let o = sypka().arg("inspect").arg(&mcap).arg("--csv").arg(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let csv = std::fs::read_to_string(dir.join("sensors_through.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (t, q) =
        (header.iter().position(|h| *h == "time [s]").unwrap(), header.iter().position(|h| *h == "mass_flow_rate [kg/s]").unwrap());
    let rows: Vec<(f64, f64)> =
        lines.map(|l| l.split(',').collect::<Vec<_>>()).map(|c| (c[t].parse().unwrap(), c[q].parse().unwrap())).collect();
    let end = rows.last().unwrap().0;
    let inside: Vec<f64> = rows.iter().filter(|r| r.0 >= 0.5 * end - 1e-9).map(|r| r.1).collect();
    let csv_mean = inside.iter().sum::<f64>() / inside.len() as f64;
    let page_mean = mean_in(&page, "/sensors/through", "mass_flow_rate");
    assert!((page_mean - csv_mean).abs() <= 1e-12 * csv_mean.abs(), "page {page_mean}, csv {csv_mean}");
    assert!((page_mean - 1.0).abs() < 0.02, "the factory's 1 kg/s: {page_mean}");
}

#[test]
fn a_liner_that_took_load_is_drawn() {
    let mcap = run("scenarios/rebound.ron", "report_rebound.mcap");
    let page = report(&mcap);
    let at = page.find("<section id=\"liner-plate\">").expect("the plate's liner section");
    let section = &page[at..at + page[at..].find("</section>").unwrap()];
    assert!(section.matches("<polygon").count() >= 2 * 128, "both maps of the plate's 128 triangles");
    assert!(section.contains("pressure: up to"), "{}", &section[..200.min(section.len())]);
}
