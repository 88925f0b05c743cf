//! Raw npy entries for tests that need headers no writer would make (overflowing or lying
//! shapes): shared by `babble-lab/tests/fuzz_inputs.rs` and `babble/tests/cli_bad_input.rs`.

/// An npy (format 1.0) entry: `descr`, a shape literal and raw data bytes.
pub fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(data);
    out
}
