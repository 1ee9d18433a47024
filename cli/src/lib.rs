//! The `fretting` program's parts, a shell over the library: the progress line, the
//! PNG plots of a run folder (and the one chart behind them, which the examples'
//! studies draw too), and the side-by-side comparison of runs. Its own crate, so that
//! the library, the C ABI and the FMU build without the plotting crates.
pub mod compare;
pub mod plot;
pub mod progress;
