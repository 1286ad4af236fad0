//! `phrod`: the command-line front end. TOML scenarios in; CSV, JSON and plots out.

mod commands;
mod export;
mod heatmap;
mod interrupt;
mod output;
mod plot;
mod ui;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Port-Hamiltonian simulation of elastic rods and piezo-actuated optical fibers.
#[derive(Parser)]
#[command(
    name = "phrod",
    version,
    about,
    after_help = "Examples:\n  phrod reproduce --out out\n  phrod run examples/fiber_release.toml --out out/fiber\n  phrod modes examples/paper/fig03_steel_release.toml --json\n  phrod statics examples/paper/fig03_steel_release.toml --json\n  phrod bench"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No status lines or progress (warnings and errors are still printed, on stderr).
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scenario: trajectory.csv, shapes.csv, summary.json and plots in --out.
    #[command(
        after_help = "Example:\n  phrod run examples/paper/fig03_steel_release.toml --out out/fig03"
    )]
    Run {
        /// The scenario file (TOML; see docs/scenarios.md).
        scenario: PathBuf,
        /// Output folder (created if missing).
        #[arg(long, short = 'o', default_value = "out/run")]
        out: PathBuf,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable):
        /// `--set rod.length_m=0.04 --set control.k_tilde=3000`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Natural frequencies, damping ratios and mode shapes of the linearized rod.
    #[command(after_help = "Example:\n  phrod modes examples/fiber_release.toml --json --count 6")]
    Modes {
        /// The scenario file.
        scenario: PathBuf,
        /// Print JSON: {"frequencies_hz": [...], "damping_ratios": [...], "kinds": [...]}.
        #[arg(long)]
        json: bool,
        /// Number of modes to report.
        #[arg(long, default_value_t = 10)]
        count: usize,
        /// Linearize about the preloaded static state of [initial] instead of the rest state.
        #[arg(long)]
        preloaded: bool,
        /// Also write the mode shapes as CSV to this file.
        #[arg(long)]
        shapes: Option<PathBuf>,
        /// Also give the frequency each mode has at this time step (s) under the implicit
        /// midpoint rule and the 2-stage Gauss method, and the coupled modes' under the
        /// scenario's method.
        #[arg(long)]
        dt: Option<f64>,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable):
        /// `--set rod.length_m=0.04 --set control.k_tilde=3000`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The drive for a circular tip motion at one frequency, with each axis' gain and phase
    /// undone (virtual electrodes: corrects the whirl of an asymmetric scanner).
    Drive {
        /// The scenario file (with [piezo]).
        scenario: PathBuf,
        /// Drive frequency, Hz.
        #[arg(long)]
        frequency: f64,
        /// Tip radius of the circle, m.
        #[arg(long)]
        radius: f64,
        /// Also the shortest closed Lissajous pair around the frequency whose ideal figure
        /// visits this share of a --pixels grid.
        #[arg(long)]
        lissajous_fill: Option<f64>,
        /// Grid side for --lissajous-fill, pixels.
        #[arg(long, default_value_t = 128)]
        pixels: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable):
        /// `--set rod.length_m=0.04 --set control.k_tilde=3000`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Static equilibrium under the [initial] loads (large deflection).
    #[command(
        after_help = "Example:\n  phrod statics examples/paper/fig03_steel_release.toml --json"
    )]
    Statics {
        /// The scenario file.
        scenario: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable):
        /// `--set rod.length_m=0.04 --set control.k_tilde=3000`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run every paper scenario and write one folder per figure plus report.html (the main job).
    #[command(after_help = "Example:\n  phrod reproduce --out out")]
    Reproduce {
        /// Output folder.
        #[arg(long, short = 'o', default_value = "out")]
        out: PathBuf,
        /// Override a key of every figure's scenario by its dotted path (repeatable), e.g.
        /// `--set discretization.order=4` to reproduce every figure on the mixed elements.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Frequency response (Bode) of tip and piezo per volt, and the coupled modes.
    #[command(
        after_help = "Example:\n  phrod bode examples/paper/fig05_release_60V.toml --out out/bode"
    )]
    Bode {
        /// A scenario with a [piezo] table.
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, short = 'o', default_value = "out/bode")]
        out: PathBuf,
        /// Lowest frequency, Hz.
        #[arg(long, default_value_t = 1.0)]
        from: f64,
        /// Highest frequency, Hz.
        #[arg(long, default_value_t = 5000.0)]
        to: f64,
        /// Number of frequencies (log-spaced).
        #[arg(long, default_value_t = 400)]
        points: usize,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable):
        /// `--set rod.length_m=0.04 --set control.k_tilde=3000`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// A scenario as FMI 2.0 / 3.0 Co-Simulation FMUs for Simulink, OpenModelica, FMPy and
    /// other importers: NAME-fmi2.fmu and NAME-fmi3.fmu in --out (docs/fmu.md).
    #[command(
        after_help = "Example:\n  phrod fmu examples/paper/fig05_release_60V.toml --open-loop --out out/fmu"
    )]
    Fmu {
        /// The scenario file.
        scenario: PathBuf,
        /// Output folder: NAME-fmi2.fmu and NAME-fmi3.fmu.
        #[arg(long, short = 'o', default_value = "out/fmu")]
        out: PathBuf,
        /// FMI version: 2, 3 or both.
        #[arg(long, default_value = "both", value_parser = ["2", "3", "both"])]
        fmi: String,
        /// Export the plant alone: the importer sets the commanded voltages and the scenario's
        /// [control] law, if any, is not run.
        #[arg(long)]
        open_loop: bool,
        /// The FMU's shared library (default: PHROD_FMU_LIBRARY, else libphrod_fmu next to
        /// this executable).
        #[arg(long)]
        binary: Option<PathBuf>,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The plant linearized for control design: pH matrices J, R, Q, G and the input-output
    /// form A, B, C, D with named states, inputs and outputs (.npz, .mat, .json).
    #[command(
        after_help = "Example:\n  phrod linearize examples/paper/fig05_release_60V.toml --out out/linear"
    )]
    Linearize {
        /// The scenario file.
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, short = 'o', default_value = "out/linear")]
        out: PathBuf,
        /// Linearize about the static equilibrium of [initial] (a rod alone) instead of rest.
        #[arg(long)]
        preloaded: bool,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The sampled control loop linearized: closed-loop eigenvalues, gain and phase margins,
    /// sensitivity peak, the K~ where the loop loses stability, and the eigenvalues against K~.
    #[command(
        after_help = "Example:\n  phrod margins examples/paper/fig14_ktilde_2000.toml --out out/margins"
    )]
    Margins {
        /// A scenario with [piezo] and [control].
        scenario: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Also write margins.json and the locus plots into this folder.
        #[arg(long, short = 'o')]
        out: Option<PathBuf>,
        /// Also check the loop over the model errors of [control.uncertainty]: the spectral
        /// radius at the box's vertices and seeded random points, the worst named, and the
        /// stable region over the stiffness and force-factor errors (with --out).
        #[arg(long)]
        uncertainty: bool,
        /// Override a scenario key by its dotted path, as if it stood in the file (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Animate a run's centerline (two side views, exaggerated) and tip path as a GIF.
    #[command(
        after_help = "Example:\n  phrod run examples/lissajous_scan.toml --out out/scan --set output.shape_snapshots=150\n  phrod animate out/scan"
    )]
    Animate {
        /// A folder written by `phrod run` (shapes.csv, trajectory.csv).
        run_dir: PathBuf,
        /// The GIF to write (default: RUN_DIR/animation.gif).
        #[arg(long, short = 'o')]
        out: Option<PathBuf>,
        /// Lateral exaggeration of the side views (default: the largest deflection shows as a
        /// tenth of the length).
        #[arg(long)]
        exaggeration: Option<f64>,
        /// Milliseconds per frame.
        #[arg(long, default_value_t = 60)]
        delay_ms: u32,
    },
    /// Fit damping and actuator parameters to measured data (Levenberg-Marquardt).
    #[command(
        after_help = "Example:\n  phrod identify examples/identify/fiber_damping.toml --out out/identify"
    )]
    Identify {
        /// The identification config (experiments, data, parameters; see docs/identify.md).
        config: PathBuf,
        /// Output folder.
        #[arg(long, short = 'o', default_value = "out/identify")]
        out: PathBuf,
    },
    /// Simulate a scenario and write noisy synthetic measurements (CSV) for identification.
    #[command(
        after_help = "Example:\n  phrod synthesize examples/fiber_release.toml --out data.csv --signals tip_x,tip_y --noise 0.01"
    )]
    Synthesize {
        /// The scenario file.
        scenario: PathBuf,
        /// The CSV to write.
        #[arg(long, short = 'o')]
        out: PathBuf,
        /// Signals: tip_x, tip_y, piezo_x, piezo_y (comma separated).
        #[arg(long, default_value = "tip_x")]
        signals: String,
        /// Noise standard deviation relative to each signal's spread.
        #[arg(long, default_value_t = 0.01)]
        noise: f64,
        /// Seed of the noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Unit of the written values: m, mm or um.
        #[arg(long, default_value = "um")]
        unit: String,
    },
    /// Run a parameter sweep or Monte Carlo study (see docs/sweep.md); `sweep merge` joins
    /// the folders of shards.
    #[command(
        args_conflicts_with_subcommands = true,
        subcommand_negates_reqs = true,
        after_help = "Examples:\n  phrod sweep examples/sweep/fig14_ktilde.toml --out out/sweep/fig14\n  phrod sweep SPEC --out out/s/shard-2 --shard 2/3\n  phrod sweep merge out/s/shard-1 out/s/shard-2 out/s/shard-3 --out out/s/all"
    )]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// The sweep file (TOML).
        #[arg(required = true)]
        spec: Option<PathBuf>,
        /// Output folder; a rerun into the same folder skips the points already done.
        #[arg(long, short = 'o', default_value = "out/sweep")]
        out: PathBuf,
        /// Worker threads (default: every core).
        #[arg(long)]
        threads: Option<usize>,
        /// Run shard K of N (points with index % N == K - 1). Without a value: the Slurm
        /// job-array task (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "K/N", num_args = 0..=1, default_missing_value = "slurm")]
        shard: Option<String>,
        /// Write every point's full outputs (trajectory.csv, summary.json) under points/.
        #[arg(long)]
        save_points: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Measure microseconds per step, Newton iterations per step and real-time factors.
    #[command(after_help = "Example:\n  phrod bench --json")]
    Bench {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Fewer steps (a quick look, noisier).
        #[arg(long)]
        quick: bool,
        /// Only the work-precision table (both schemes, both integrators).
        #[arg(long)]
        precision: bool,
    },
}

#[derive(Subcommand)]
enum SweepAction {
    /// Join the folders of shards (or separate runs of one sweep) into one.
    Merge {
        /// The folders to join.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged folder.
        #[arg(long, short = 'o')]
        out: PathBuf,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
}

/// The command line, with negative numbers taken as values (`--radius -1e-5`) by every
/// subcommand.
fn parse() -> Cli {
    use clap::{CommandFactory, FromArgMatches};
    let command = Cli::command().mut_subcommands(|c| {
        c.allow_negative_numbers(true)
            .mut_subcommands(|c| c.allow_negative_numbers(true))
    });
    Cli::from_arg_matches(&command.get_matches()).unwrap_or_else(|e| e.exit())
}

fn main() -> ExitCode {
    let cli = parse();
    ui::set_quiet(cli.quiet);
    interrupt::install();
    let result = dispatch(cli.command);
    match result {
        // (the warning said so: the results did not all reach stdout)
        Ok(()) if ui::stdout_failed() => ExitCode::FAILURE,
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            crate::ui::write_err_line(format_args!("error: {}", message(&e)));
            match interrupt::requested() {
                Some(sig) => ExitCode::from((128 + sig) as u8),
                None => ExitCode::FAILURE,
            }
        }
    }
}

/// `phrod sweep SPEC`.
fn sweep(
    spec: Option<PathBuf>,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<String>,
    save_points: bool,
    no_plots: bool,
) -> anyhow::Result<()> {
    use commands::sweep::Shard;
    let spec = spec.ok_or_else(|| anyhow::anyhow!("sweep: name the sweep file"))?;
    let shard = match shard.as_deref() {
        None => None,
        Some("slurm") => Some(Shard::from_slurm(|k| std::env::var(k).ok())?),
        Some(text) => Some(Shard::parse(text)?),
    };
    commands::sweep::run(
        &spec,
        &commands::sweep::Options {
            out,
            threads,
            shard,
            save_points,
            plots: !no_plots,
        },
    )
}

/// A scenario file with the `--set` overrides applied.
/// Run one subcommand.
fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run {
            scenario,
            out,
            no_plots,
            set,
        } => load(&scenario, &set).and_then(|s| commands::run::run(&s, &out, !no_plots)),
        Command::Modes {
            scenario,
            json,
            count,
            preloaded,
            shapes,
            dt,
            set,
        } => load(&scenario, &set)
            .and_then(|s| commands::modes::run(&s, json, count, preloaded, shapes.as_deref(), dt)),
        Command::Drive {
            scenario,
            frequency,
            radius,
            lissajous_fill,
            pixels,
            json,
            set,
        } => load(&scenario, &set).and_then(|s| {
            commands::drive::run(
                &s,
                frequency,
                radius,
                lissajous_fill.map(|f| (f, pixels)),
                json,
            )
        }),
        Command::Statics {
            scenario,
            json,
            set,
        } => load(&scenario, &set).and_then(|s| commands::statics::run(&s, json)),
        Command::Bode {
            scenario,
            out,
            from,
            to,
            points,
            set,
        } => load(&scenario, &set).and_then(|s| commands::bode::run(&s, &out, from, to, points)),
        Command::Fmu {
            scenario,
            out,
            fmi,
            open_loop,
            binary,
            set,
        } => fmu(&scenario, &set, open_loop)
            .and_then(|unit| commands::fmu::run(&unit, &out, &fmi, binary.as_deref()).map(|_| ())),
        Command::Linearize {
            scenario,
            out,
            preloaded,
            set,
        } => load(&scenario, &set).and_then(|s| commands::linearize::run(&s, &out, preloaded)),
        Command::Margins {
            scenario,
            json,
            out,
            uncertainty,
            set,
        } => design_check(&scenario, &set, uncertainty).and_then(|(s, check)| {
            commands::margins::run(&s, json, out.as_deref(), check.as_ref())
        }),
        Command::Animate {
            run_dir,
            out,
            exaggeration,
            delay_ms,
        } => {
            let out = out.unwrap_or_else(|| run_dir.join("animation.gif"));
            commands::animate::run(&run_dir, &out, exaggeration, delay_ms)
        }
        Command::Identify { config, out } => {
            commands::identify::run(&config, &out, true).map(|_| ())
        }
        Command::Synthesize {
            scenario,
            out,
            signals,
            noise,
            seed,
            unit,
        } => commands::identify::synthesize(&scenario, &out, &signals, noise, seed, &unit),
        Command::Reproduce { out, set } => commands::reproduce::run(&out, &overrides(&set)?),
        Command::Bench {
            json,
            quick,
            precision,
        } => commands::bench::run(json, quick, precision),
        Command::Sweep {
            action:
                Some(SweepAction::Merge {
                    dirs,
                    out,
                    no_plots,
                }),
            ..
        } => commands::sweep::merge(&dirs, &out, !no_plots),
        Command::Sweep {
            action: None,
            spec,
            out,
            threads,
            shard,
            save_points,
            no_plots,
        } => sweep(spec, out, threads, shard, save_points, no_plots),
    }
}

/// The `--set` overrides, parsed.
fn overrides(set: &[String]) -> anyhow::Result<Vec<phrod::scenario::overrides::Override>> {
    Ok(set.iter().map(|s| s.parse()).collect::<Result<_, _>>()?)
}

fn load(path: &std::path::Path, set: &[String]) -> anyhow::Result<phrod::scenario::Scenario> {
    let overrides = overrides(set)?;
    Ok(phrod::scenario::Scenario::load_with(path, &overrides)?)
}

/// The scenario at `path` with `set`, and with `uncertainty` its design check (built from the
/// same text).
fn design_check(
    path: &std::path::Path,
    set: &[String],
    uncertainty: bool,
) -> anyhow::Result<(
    phrod::scenario::Scenario,
    Option<phrod::robustness::DesignCheck>,
)> {
    let overrides = overrides(set)?;
    let (scenario, text) = phrod::scenario::Scenario::load_with_text(path, &overrides)?;
    let dir = path.parent().unwrap_or_else(|| std::path::Path::new("."));
    let check = uncertainty
        .then(|| phrod::robustness::DesignCheck::new(&text, dir, &scenario))
        .transpose()?;
    Ok((scenario, check))
}

fn fmu(
    path: &std::path::Path,
    set: &[String],
    open_loop: bool,
) -> anyhow::Result<phrod::fmu::Unit> {
    let overrides = overrides(set)?;
    Ok(phrod::fmu::Unit::from_file(path, &overrides, open_loop)?)
}

/// The error and its causes on one line, each cause once (a cause whose text its context
/// already holds is not repeated).
fn message(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !parts.iter().any(|p| p.contains(text.as_str())) {
            parts.push(text);
        }
    }
    phrod::message::compact_numbers(&parts.join(": ").replace('\n', " "))
}
