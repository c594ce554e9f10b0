#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ditsmpc_fuzz::closed_loop(data);
});
