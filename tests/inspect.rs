//! `sypka inspect` verifies a run's MCAP, and `--repair` can never cost the only copy
//! (issue: nothing lost).
//!
//! - A whole file passes (exit 0). Every single-bit flip fails (exit 1) wherever it lands —
//!   in a chunk's compressed data (its CRC or decompression), a chunk or message-index
//!   header (the data section's CRC), the summary (its CRC) — 40 spread over the file;
//!   before, `inspect` checked neither CRCs nor zstd and passed 15 of 15 flips.
//! - `--repair` keeps only the messages of chunks that verified, and its copy passes.
//! - `--repair X` onto X itself, a hard link or a symlink to it is refused (exit 2) and X
//!   is untouched (before, the output was created first: a crashed run's only copy became
//!   a 172-byte file that `inspect` called complete).

use std::path::{Path, PathBuf};

mod common;
use common::{sypka, tmp};

/// A short rebound run's MCAP, written once per test under `name`.
fn run_file(name: &str) -> PathBuf {
    let out = tmp(name);
    let scn = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/rebound.ron");
    let o = sypka()
        .args([
            "run",
            scn.to_str().unwrap(),
            "-q",
            "-o",
            out.to_str().unwrap(),
            "--set",
            "duration=0.3",
            "--set",
            "output.frame_rate=200.0",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn inspect(path: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let o = sypka().arg("inspect").arg(path).args(extra).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
}

fn readable(text: &str) -> u64 {
    let line = text.lines().find(|l| l.starts_with("readable:")).expect("a readable: line");
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[test]
fn every_bit_flip_is_found_and_repair_keeps_only_verified_chunks() {
    let file = run_file("whole.mcap");
    let (code, text) = inspect(&file, &[]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("complete: yes"), "{text}");
    let all = readable(&text);
    let bytes = std::fs::read(&file).unwrap();
    // Offsets spread over the file (after the magic), and the last 150 bytes (summary,
    // footer) densely.
    let n = bytes.len();
    let mut offsets: Vec<usize> = (1..30).map(|k| 8 + (n - 16) * k / 30).collect();
    offsets.extend((0..10).map(|k| n - 150 + 13 * k));
    offsets.push(n - 9); // in the closing magic's neighbour, the footer's CRC
    let mut repaired_one = false;
    for (k, &o) in offsets.iter().enumerate() {
        let mut b = bytes.clone();
        b[o] ^= 1 << (k % 8);
        let flipped = tmp(&format!("flip{k}.mcap"));
        std::fs::write(&flipped, &b).unwrap();
        let (code, text) = inspect(&flipped, &[]);
        assert_ne!(code, Some(0), "a flip at byte {o} of {n} passed:\n{text}");
        if !repaired_one && text.contains("chunk refused") {
            repaired_one = true;
            let kept = readable(&text);
            assert!(kept < all, "{text}");
            let copy = tmp("repaired.mcap");
            let (code, text) = inspect(&flipped, &["--repair", copy.to_str().unwrap()]);
            assert_eq!(code, Some(0), "{text}");
            let (code, text) = inspect(&copy, &[]);
            assert_eq!(code, Some(0), "the repaired copy: {text}");
            assert_eq!(readable(&text), kept, "{text}");
        }
    }
    assert!(repaired_one, "no flip landed in a chunk");
}

#[test]
fn repair_never_writes_over_its_own_input() {
    let file = run_file("only_copy.mcap");
    let before = std::fs::read(&file).unwrap();
    let hard = tmp("only_copy_hard.mcap");
    let soft = tmp("only_copy_soft.mcap");
    let _ = std::fs::remove_file(&hard);
    let _ = std::fs::remove_file(&soft);
    std::fs::hard_link(&file, &hard).unwrap();
    std::os::unix::fs::symlink(&file, &soft).unwrap();
    for to in [&file, &hard, &soft] {
        let (code, text) = inspect(&file, &["--repair", to.to_str().unwrap()]);
        assert_eq!(code, Some(2), "--repair onto {}: {text}", to.display());
        assert!(text.contains("that is the file being repaired"), "{text}");
        assert_eq!(std::fs::read(&file).unwrap(), before, "the input changed");
    }
    // No temporary file of these targets is left beside them (other tests write theirs in
    // the same folder meanwhile).
    let dir = file.parent().unwrap();
    let ours = |n: &str| n.starts_with(".only_copy") && n.contains(".part-");
    assert!(!std::fs::read_dir(dir).unwrap().any(|e| ours(&e.unwrap().file_name().to_string_lossy())));
}
