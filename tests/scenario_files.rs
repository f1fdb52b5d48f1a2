//! Scenario files: every file in `tests/scenarios/good` and `scenarios/` builds without a
//! hazard; every file in `tests/scenarios/bad` is refused (an input error, or a hazard:
//! what would fail the run at once) with each `// expect: …` text of the file appearing in
//! the report (which lists all problems at once).

use std::path::Path;
use sypka::scenario;

/// What `sypka check` refuses without `--force`: input errors, and the hazards of a
/// scenario that builds (what would fail the run at once).
fn report(path: &Path) -> Result<(), String> {
    let built = scenario::load(path).and_then(|(s, src)| scenario::build(&s, &src, path)).map_err(|e| e.to_string())?;
    match built.hazards.is_empty() {
        true => Ok(()),
        false => Err(built.hazards.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("\n")),
    }
}

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn good_scenarios_build() {
    let mut n = 0;
    for p in files("tests/scenarios/good").into_iter().chain(files("scenarios")) {
        if let Err(e) = report(&p) {
            panic!("{} should build:\n{e}", p.display());
        }
        n += 1;
    }
    assert!(n >= 3);
}

#[test]
fn bad_scenarios_are_refused_with_the_expected_errors() {
    let bad = files("tests/scenarios/bad");
    assert!(bad.len() >= 8);
    for p in bad {
        let src = std::fs::read_to_string(&p).unwrap();
        let expected: Vec<&str> = src.lines().filter_map(|l| l.trim().strip_prefix("// expect: ")).collect();
        assert!(!expected.is_empty(), "{} has no `// expect:` line", p.display());
        let err = match report(&p) {
            Ok(()) => panic!("{} should be refused", p.display()),
            Err(e) => e,
        };
        for x in expected {
            assert!(err.contains(x), "{}: expected `{x}` in:\n{err}", p.display());
        }
    }
}

#[test]
fn ron_locator_finds_nested_fields() {
    let src = "Scenario(\n  materials: {\n    \"a\": (density: 1.0),\n    \"b\": (\n      density: 2.0),\n  },\n  list: [ (x: 1), (x: 2),\n   (x: 3) ],\n)";
    assert_eq!(scenario::line_of(src, "materials.b.density"), Some(5));
    assert_eq!(scenario::line_of(src, "list[2].x"), Some(8));
    assert_eq!(scenario::line_of(src, "list[1]"), Some(7));
    assert_eq!(scenario::line_of(src, "nothing"), None);
}
