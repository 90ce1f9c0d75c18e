//! Helpers shared by the command-line test binaries.

/// The numeric rows of a CSV text, header skipped (every field parsed as f64; the tests write
/// and read only numeric tables).
pub fn csv_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.parse()
                        .unwrap_or_else(|_| panic!("`{v}` is not a number in `{l}`"))
                })
                .collect()
        })
        .collect()
}
