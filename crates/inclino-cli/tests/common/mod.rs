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

/// The position of each named column in a CSV text's header (a missing one fails the test,
/// naming it).
// (Each test binary that includes this module uses what it needs: `hil` reads no header.)
#[allow(dead_code)]
pub fn csv_columns<const N: usize>(text: &str, names: [&str; N]) -> [usize; N] {
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    names.map(|n| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column `{n}` in `{}`", header.join(",")))
    })
}
