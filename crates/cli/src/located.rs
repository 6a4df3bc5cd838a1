//! Errors at one data point, told by the file line the point was read from:
//! the library names rows of the data it was given ("data row 17", "sample 4
//! of demonstration 2"), the command line knows which line each came from.

use riepbd::io::{Demonstrations, Table};
use riepbd::stats::StatsError;
use riepbd::tpgmm::TpGmmError;

/// Where in the data an error is: a row of everything given, or a sample of
/// one demonstration.
enum At {
    Row(usize),
    Sample(usize, usize),
}

/// The innermost-first place an error names, searching its causes.
fn place(e: &anyhow::Error) -> Option<At> {
    e.chain().find_map(|cause| {
        let tp = cause
            .downcast_ref::<TpGmmError>()
            .or_else(|| cause.downcast_ref::<Box<TpGmmError>>().map(|b| &**b));
        if let Some(TpGmmError::Sample { demo, sample, .. }) = tp {
            return Some(At::Sample(*demo, *sample));
        }
        let stats = cause
            .downcast_ref::<StatsError>()
            .or_else(|| cause.downcast_ref::<Box<StatsError>>().map(|b| &**b));
        stats.and_then(StatsError::data_row).map(At::Row)
    })
}

/// `e`, headed by the file line of the data point it is at (rows counted
/// as in [`Demonstrations::all_points`]), when it is at one.
pub(crate) fn in_demonstrations(e: anyhow::Error, demos: &Demonstrations) -> anyhow::Error {
    let found = match place(&e) {
        Some(At::Row(row)) => demos.locate(row),
        Some(At::Sample(d, s)) => Some((d, s)),
        None => None,
    };
    let Some(demo) = found.and_then(|(d, s)| Some((demos.demos.get(d)?, s))) else {
        return e;
    };
    let (demo, sample) = demo;
    match demo.lines.get(sample) {
        Some(line) => e.context(format!(
            "{}:{line}: at this data point (sample {sample} of demonstration `{}`)",
            demos.path.display(),
            demo.id
        )),
        None => e,
    }
}

/// `e`, headed by the file line of the row of `table` it is at, when it is
/// at one.
pub(crate) fn in_table(e: anyhow::Error, table: &Table) -> anyhow::Error {
    match place(&e) {
        Some(At::Row(row)) if row < table.len() => e.context(format!(
            "{}:{}: at this query",
            table.path().display(),
            table.line(row)
        )),
        _ => e,
    }
}
