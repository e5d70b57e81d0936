//! The `apex` binary: parses arguments and calls the library.

use apex::cli::{self, CarArgs};
use clap::{Args, Parser, Subcommand};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "apex", version, about = "Quasi-steady lap simulator and race-car setup trainer", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Args, Clone, Default)]
struct CarOpts {
    /// Car file (TOML); default: the embedded Generic GT3
    #[arg(long, value_name = "FILE")]
    car: Option<PathBuf>,
    /// Setup file(s) (TOML with a [setup] table), applied in order
    #[arg(long, value_name = "FILE")]
    setup: Vec<PathBuf>,
    /// Override any car key: --set section.key=value (repeatable)
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl CarOpts {
    fn to_args(&self) -> CarArgs {
        CarArgs {
            car: self.car.clone(),
            setup: self.setup.clone(),
            set: self.set.clone(),
        }
    }
}

/// How logged-data (OpenLAP) tracks give curvature.
#[derive(Clone, Copy, Default, clap::ValueEnum)]
enum CurvatureFrom {
    /// yaw rate / speed
    #[default]
    YawRate,
    /// lateral acceleration / speed^2
    LateralAccel,
}

#[derive(Args, Clone, Copy, Default)]
struct LogOpts {
    /// For logged-data (OpenLAP) tracks: derive curvature from the yaw rate or the lateral acceleration
    #[arg(long, value_enum, value_name = "FROM", default_value_t = CurvatureFrom::YawRate)]
    curvature_from: CurvatureFrom,
}

impl LogOpts {
    fn source(self) -> apex::track::CurvatureSource {
        match self.curvature_from {
            CurvatureFrom::YawRate => apex::track::CurvatureSource::YawRate,
            CurvatureFrom::LateralAccel => apex::track::CurvatureSource::LateralAccel,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one lap and print a summary (or JSON)
    Sim {
        #[command(flatten)]
        car: CarOpts,
        /// Track file (apex TOML, TUM centreline or racing-line CSV, OpenLAP CSV); default: the embedded circuit
        #[arg(long, value_name = "FILE")]
        track: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
        /// Station spacing in metres
        #[arg(long, value_name = "M", default_value_t = 5.0)]
        step_m: f64,
        /// Print one JSON object instead of the summary
        #[arg(long)]
        json: bool,
        /// Also write the per-station channels to this CSV file
        #[arg(long, value_name = "FILE")]
        channels: Option<PathBuf>,
        /// Overwrite the --channels file if it exists
        #[arg(long)]
        force: bool,
        /// Evaluate the full model at every station instead of the g-g-V envelope (slower)
        #[arg(long)]
        exact: bool,
    },
    /// Simulate several setups and rank them by lap time
    Score {
        /// Car file (TOML); default: the embedded Generic GT3
        #[arg(long, value_name = "FILE")]
        car: Option<PathBuf>,
        /// Track file; default: the embedded circuit
        #[arg(long, value_name = "FILE")]
        track: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
        /// Setup files to compare (repeat: --setup A.toml --setup B.toml)
        #[arg(long, value_name = "FILE", required = true)]
        setup: Vec<PathBuf>,
        /// Overrides applied to every setup
        #[arg(long, value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long, value_name = "M", default_value_t = 5.0)]
        step_m: f64,
        #[arg(long)]
        json: bool,
    },
    /// Open the terminal trainer (g-g diagram, slip angles, map, traces, setup editing)
    Tui {
        #[command(flatten)]
        car: CarOpts,
        /// Track file; default: the embedded circuit
        #[arg(long, value_name = "FILE")]
        track: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
        /// Render frames to a test backend and print the last one instead of opening the terminal
        #[arg(long)]
        headless: bool,
        /// Frames to render in --headless mode (one 33 ms frame of playback each)
        #[arg(long, value_name = "N", default_value_t = 1, requires = "headless")]
        frames: u32,
        /// Screen size in --headless mode
        #[arg(
            long,
            value_name = "WxH",
            default_value = "120x40",
            requires = "headless"
        )]
        size: String,
        /// Print render and re-simulation time histograms (p50/p99/max) on exit
        #[arg(long)]
        stats: bool,
    },
    /// Linear steady-state (single-track) analysis at the static loads
    Steady {
        #[command(flatten)]
        car: CarOpts,
        /// Speed for the yaw natural frequency and damping
        #[arg(long, value_name = "KPH", default_value_t = 100.0)]
        speed_kph: f64,
        /// Lateral acceleration for the steer table
        #[arg(long, value_name = "MPS2", conflicts_with = "radius_m")]
        lat_accel_mps2: Option<f64>,
        /// Corner radius for the steer table
        #[arg(long, value_name = "M")]
        radius_m: Option<f64>,
        #[arg(long)]
        json: bool,
    },
    /// Track tools: summary and export of any track file
    Track {
        #[command(subcommand)]
        command: TrackCommand,
    },
    /// Troubleshoot a handling complaint: the chart's causes, each remedy simulated and ranked
    Doctor {
        /// The complaint: an id (see --list) or the driver's words, e.g. "won't turn in"
        complaint: Option<String>,
        #[command(flatten)]
        car: CarOpts,
        /// Track file; default: the embedded circuit
        #[arg(long, value_name = "FILE")]
        track: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
        /// List every complaint with its id and phase
        #[arg(long, conflicts_with_all = ["complaint", "detect"])]
        list: bool,
        /// Name the complaints the simulated lap shows and diagnose the worst
        #[arg(long, conflicts_with = "complaint")]
        detect: bool,
        /// Station spacing in metres
        #[arg(long, value_name = "M", default_value_t = 5.0)]
        step_m: f64,
        /// Print one JSON object instead of the text report
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum TrackCommand {
    /// Name, length, corners, tightest radius, sectors and (for a centreline) the racing line
    Info {
        /// Track file (apex TOML, TUM centreline or racing-line CSV, OpenLAP CSV) or a shipped name (club, skidpad, acceleration, autocross)
        file: PathBuf,
        /// Car file whose width bounds the racing line; default: the embedded car
        #[arg(long, value_name = "FILE")]
        car: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Write the driven line as CSV (`# x_m,y_m`, with widths where known)
    Export {
        /// Track file or shipped name
        file: PathBuf,
        /// Output CSV file
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Overwrite the output file if it exists
        #[arg(long)]
        force: bool,
        /// Car file whose width bounds the racing line; default: the embedded car
        #[arg(long, value_name = "FILE")]
        car: Option<PathBuf>,
        #[command(flatten)]
        log: LogOpts,
    },
}

fn run(cli: Cli) -> Result<(), apex::Error> {
    match cli.command {
        None => {
            if std::io::stdout().is_terminal() {
                let out = apex::tui::run(&apex::tui::TuiOptions::default())?;
                if !out.is_empty() {
                    emit(&out);
                }
            } else {
                emit(&cli::sim(&cli::SimCommand::default())?);
            }
            Ok(())
        }
        Some(Command::Tui {
            car,
            track,
            log,
            headless,
            frames,
            size,
            stats,
        }) => {
            let out = apex::tui::run(&apex::tui::TuiOptions {
                car: car.to_args(),
                track,
                curvature_from: log.source(),
                headless_frames: headless.then_some(frames),
                size: apex::tui::parse_size(&size)?,
                stats,
            })?;
            if !out.is_empty() {
                emit(&out);
            }
            Ok(())
        }
        Some(Command::Sim {
            car,
            track,
            log,
            step_m,
            json,
            channels,
            force,
            exact,
        }) => {
            let out = cli::sim(&cli::SimCommand {
                car: car.to_args(),
                track,
                step_m,
                json,
                channels,
                force,
                exact,
                curvature_from: log.source(),
            })?;
            emit(&out);
            Ok(())
        }
        Some(Command::Score {
            car,
            track,
            log,
            setup,
            set,
            step_m,
            json,
        }) => {
            let out = cli::score(&cli::ScoreCommand {
                car,
                track,
                setups: setup,
                set,
                step_m,
                json,
                curvature_from: log.source(),
            })?;
            emit(&out);
            Ok(())
        }
        Some(Command::Steady {
            car,
            speed_kph,
            lat_accel_mps2,
            radius_m,
            json,
        }) => {
            let out = cli::steady(&cli::SteadyCommand {
                car: car.to_args(),
                speed_kph,
                lat_accel_mps2,
                radius_m,
                json,
            })?;
            emit(&out);
            Ok(())
        }
        Some(Command::Track { command }) => {
            let out = match command {
                TrackCommand::Info {
                    file,
                    car,
                    log,
                    json,
                } => apex::track::cmd::info(&file, car.as_deref(), json, log.source())?,
                TrackCommand::Export {
                    file,
                    out,
                    force,
                    car,
                    log,
                } => apex::track::cmd::export(&file, &out, force, car.as_deref(), log.source())?,
            };
            emit(&out);
            Ok(())
        }
        Some(Command::Doctor {
            complaint,
            car,
            track,
            log,
            list,
            detect,
            step_m,
            json,
        }) => {
            let out = apex::doctor::cmd::doctor(&apex::doctor::cmd::DoctorCommand {
                car: car.to_args(),
                track,
                curvature_from: log.source(),
                complaint,
                list,
                detect,
                json,
                step_m,
            })?;
            emit(&out);
            Ok(())
        }
    }
}

/// Print a command's output; a closed pipe (`apex sim | head`) ends the
/// program quietly instead of panicking.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{text}").and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("apex: error: writing the output: {e}");
        std::process::exit(1);
    }
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("apex: error: {e}");
        std::process::exit(e.exit_code());
    }
}
