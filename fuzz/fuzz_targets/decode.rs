//! Fuzzes every generated type's decoder: for arbitrary bytes, as they are and with each
//! type's fingerprint in front, decoding must fail with an error or give a value that
//! re-encodes to the same bytes (the checks are in `lcmtypes/tests/fuzz_check/mod.rs`, shared
//! with the regression test `lcmtypes/tests/fuzz_regressions.rs`).

#![no_main]

#[path = "../../lcmtypes/tests/fuzz_check/mod.rs"]
mod fuzz_check;

// Any single allocation over 64 MiB aborts, sanitizer or not.
#[global_allocator]
static ALLOC: fuzz_check::LimitedAlloc = fuzz_check::LimitedAlloc;

libfuzzer_sys::fuzz_target!(
    init: {
        fuzz_check::check_setup();
    },
    |data: &[u8]| {
        fuzz_check::check_all(data);
    }
);
