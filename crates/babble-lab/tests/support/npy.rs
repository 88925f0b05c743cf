//! Raw npy entries and npz archives for tests that need headers no writer would make (overflowing or lying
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

/// An npz archive of raw npy entries `(name, npy bytes)` (stored, as `numpy.savez`).
pub fn npz<N: AsRef<str>>(path: &std::path::Path, entries: &[(N, Vec<u8>)]) {
    use std::io::Write;
    let mut zip = npyz::zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let options =
        npyz::zip::write::FileOptions::default().compression_method(npyz::zip::CompressionMethod::Stored);
    for (name, bytes) in entries {
        zip.start_file(format!("{}.npy", name.as_ref()), options).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}
