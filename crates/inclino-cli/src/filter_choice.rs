//! The filter options of the commands (`--filter NAME` and its settings: the runner's
//! [`FilterChoice`], whose fields are the options).
//!
//! Every filter has named numeric parameters in human units (seconds, °/s); they are set with
//! `--param NAME=VALUE` (repeatable), with the shortcuts `--k`, `--tau`, `--beta`, or from a
//! `--filter-config FILE.toml` (`filter = "NAME"` and a `[params]` table, which is what
//! `inclino tune` prints).
pub use inclino_runner::filter_choice::{
    filter_names, filters_markdown, filters_text, FilterChoice,
};
