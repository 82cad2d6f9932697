//! The monitor's command line: `monitor [--session S] …` watches a live loop;
//! `monitor export`, `monitor plot` and `monitor seed-figures` work on recordings.

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "monitor",
    about = "hilo monitor: watches a running loop (read only); exports and plots recordings",
    long_about = "hilo monitor: subscribes to the state, torque, telemetry, plant_info and stats of --session \
        and shows the live terminal view (on a terminal; --headless or no TTY: a status line per interval), \
        optionally recording everything to MCAP (--record) and logging latency histograms (--hlog). It never \
        slows the loop: its queues overflow safely and it counts (and records) what it missed. Monitors may \
        attach and detach at any time, several at once.\n\nSubcommands work on recordings: `info` (what was run, message counts), `export` (CSV), \
        `plot` (PNG figures), `seed-figures` (the seed's Figures 2.1-2.11).",
    args_conflicts_with_subcommands = true
)]
pub struct MonitorCli {
    #[command(subcommand)]
    pub command: Option<Cmd>,
    #[command(flatten)]
    pub args: crate::app::MonitorArgs,
}

#[derive(Subcommand, Debug)]
pub enum Cmd {
    /// Export a recording as CSV: one file per channel (state.csv, torque.csv, …).
    Export {
        #[arg(value_name = "FILE.mcap")]
        file: PathBuf,
        /// Directory for the CSV files (created if missing).
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
    },
    /// Print a recording's description (scenario, robot, mode, rate, controller,
    /// hilo version and commit) and its message counts per channel.
    Info {
        #[arg(value_name = "FILE.mcap")]
        file: PathBuf,
    },
    /// Plot a recording: task path, joint tracking, estimates, manipulability, … (PNG),
    /// and the arm drawn: arm_filmstrip.png (poses over the run) and arm.gif (animated).
    Plot {
        #[arg(value_name = "FILE.mcap")]
        file: PathBuf,
        /// Directory for the PNG and GIF files (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// A second recording of the same experiment without the sub-task (Ψ = 0):
        /// the manipulability figure then compares both.
        #[arg(long, value_name = "FILE.mcap")]
        compare: Option<PathBuf>,
    },
    /// Draw the seed's Figures 2.1-2.11 from recordings named after the seed scenarios
    /// (`<scenario>.mcap` in --runs; see scripts/seed-figures.sh, which makes them).
    SeedFigures {
        /// Directory holding adaptive-task-type1.mcap, …, fl-pd.mcap.
        #[arg(long, value_name = "DIR")]
        runs: PathBuf,
        #[arg(long, value_name = "DIR", default_value = "docs/figures")]
        out: PathBuf,
    },
}

pub fn main_from_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    hilo_cli::run_cli("monitor", args, |cli: MonitorCli| match &cli.command {
        None => crate::app::run(&cli.args),
        Some(Cmd::Export { file, csv }) => crate::export::export_csv(file, csv).map(|files| {
            for f in files {
                shared::say!("monitor: wrote {}", f.display());
            }
        }),
        Some(Cmd::Info { file }) => crate::meta::info(file).map(|s| print!("{s}")),
        Some(Cmd::Plot { file, out, compare }) => {
            crate::plot::plot_recording(file, out, compare.as_deref()).map(|files| {
                for f in files {
                    shared::say!("monitor: wrote {}", f.display());
                }
            })
        }
        Some(Cmd::SeedFigures { runs, out }) => crate::seed_figures::run(runs, out),
    })
}
