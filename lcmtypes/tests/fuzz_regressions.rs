//! The fuzz target's checks (`fuzz/fuzz_targets/decode.rs`), run on every input kept in
//! `tests/fuzz_regressions/`: crashes the fuzzer found, a minimized corpus (`cargo fuzz cmin`)
//! and hand-written edge cases (`edge-<type>-<what>.<expected>`, whose expected error
//! variant is checked too). `docs/fuzzing.md` explains how inputs get there.
//!
//! The edge cases and the fuzzer's seed corpus (`fuzz/corpus/decode/`) are written by
//! `fuzz_check`'s generators; after a change to the `.lcm` files, rewrite them with
//! `LCM_FUZZ_REGENERATE=1 cargo test -p lcmtypes --test fuzz_regressions current` (the filter
//! keeps the tests that read the files from running while they are rewritten).

mod fuzz_check;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fuzz_check::EdgeCase;

// An allocation sized by an unchecked length aborts the test instead of exhausting memory.
#[global_allocator]
static ALLOC: fuzz_check::LimitedAlloc = fuzz_check::LimitedAlloc;

fn regressions_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions")
}

fn seed_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/decode")
}

/// Every file of `dir`, by name.
fn read_dir(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    entries
        .map(|e| {
            let e = e.unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            let name = e.file_name().to_string_lossy().into_owned();
            let bytes = std::fs::read(e.path())
                .unwrap_or_else(|err| panic!("{}: {err}", e.path().display()));
            (name, bytes)
        })
        .filter(|(name, _)| !name.starts_with('.'))
        .collect()
}

/// Checks that the files of `dir` selected by `ours` are exactly `want`, or, with
/// `LCM_FUZZ_REGENERATE=1`, makes them so.
fn check_generated(dir: &Path, ours: impl Fn(&str) -> bool, want: BTreeMap<String, Vec<u8>>) {
    let have: BTreeMap<_, _> = read_dir(dir)
        .into_iter()
        .filter(|(name, _)| ours(name))
        .collect();
    if have == want {
        return;
    }
    if std::env::var_os("LCM_FUZZ_REGENERATE").is_some_and(|v| v == "1") {
        for name in have.keys().filter(|n| !want.contains_key(*n)) {
            std::fs::remove_file(dir.join(name)).expect("remove a stale file");
        }
        for (name, bytes) in &want {
            std::fs::write(dir.join(name), bytes).expect("write a generated file");
        }
        return;
    }
    let stale: Vec<_> = have
        .keys()
        .filter(|n| want.get(*n) != have.get(*n))
        .chain(want.keys().filter(|n| !have.contains_key(*n)))
        .collect();
    panic!(
        "{}: generated files are stale: {stale:?}\nrewrite them with \
         LCM_FUZZ_REGENERATE=1 cargo test -p lcmtypes --test fuzz_regressions current",
        dir.display()
    );
}

#[test]
fn the_checked_types_are_all_the_generated_types_and_the_allocator_counts() {
    fuzz_check::check_setup();
}

#[test]
fn edge_case_files_are_current() {
    let want = fuzz_check::edge_cases()
        .into_iter()
        .map(|e| (e.file_name(), e.bytes))
        .collect();
    check_generated(&regressions_dir(), |n| n.starts_with("edge-"), want);
}

#[test]
fn seed_corpus_is_current() {
    let want = fuzz_check::seed_files().into_iter().collect();
    check_generated(&seed_dir(), |_| true, want);
}

#[test]
fn every_regression_input_passes_the_fuzz_checks() {
    let files = read_dir(&regressions_dir());
    assert!(!files.is_empty(), "no regression inputs");
    for (name, bytes) in &files {
        // A panic names the file in the test's output.
        eprintln!("{name}");
        fuzz_check::check_all(bytes);
    }
}

#[test]
fn every_seed_passes_the_fuzz_checks() {
    for (name, bytes) in fuzz_check::seed_files() {
        let t = fuzz_check::typed_by_name(&format!("grasp.{}", name.rsplit_once('-').unwrap().0))
            .expect("seeds are named by type");
        if let Err(e) = (t.check)(&bytes) {
            panic!("seed {name} does not decode: {e}");
        }
        fuzz_check::check_all(&bytes);
    }
}

#[test]
fn edge_cases_fail_with_the_expected_error() {
    let mut checked = 0;
    for (name, bytes) in read_dir(&regressions_dir()) {
        let Some((type_name, expected)) = EdgeCase::parse_file_name(&name) else {
            continue;
        };
        let t = fuzz_check::typed_by_name(&type_name)
            .unwrap_or_else(|| panic!("{name}: no type {type_name}"));
        let got = match (t.check)(&bytes) {
            Ok(()) => "Ok".to_string(),
            Err(e) => fuzz_check::variant(&e),
        };
        assert_eq!(got, expected, "{name}: decoded as {type_name}");
        checked += 1;
    }
    assert!(checked >= 50, "only {checked} edge cases");
}

#[test]
fn every_truncation_of_every_sample_fails() {
    for (type_name, bytes) in fuzz_check::samples() {
        let t = fuzz_check::typed_by_name(type_name).unwrap();
        for cut in 0..bytes.len() {
            match (t.check)(&bytes[..cut]) {
                Err(lcm::Error::Truncated { .. } | lcm::Error::LengthExceedsBuffer { .. }) => {}
                other => panic!("{type_name} cut to {cut} bytes: {other:?}"),
            }
        }
    }
}

#[test]
fn every_sample_with_an_extra_byte_fails() {
    for (type_name, mut bytes) in fuzz_check::samples() {
        let t = fuzz_check::typed_by_name(type_name).unwrap();
        bytes.push(0);
        assert!(
            matches!(
                (t.check)(&bytes),
                Err(lcm::Error::TrailingBytes { extra: 1, .. })
            ),
            "{type_name}"
        );
    }
}
