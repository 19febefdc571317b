//! The command line, declared once: every subcommand, flag, default and
//! check of a flag's value on its own (finite, positive, a count). What
//! depends on the spec or on several flags at once is checked by the
//! command itself.

use clap::{Args, Parser, Subcommand, ValueEnum};

/// ARC: adaptive robust controllers from a plant spec (Xu & Yao 2006).
///
/// Every command takes the spec file (TOML) as its first positional argument.
/// Exit status: 0 done, 1 the spec, the data or the design is refused, 2 a
/// bad command line.
#[derive(Debug, Parser)]
#[command(name = "arc", version, propagate_version = true, max_term_width = 100)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate SPEC and print its dimensions, θ table, observer and Theorem 1's
    /// condition; with --sample-time, Theorem 1's bounds (57) and the sampled-loop
    /// check; with --suggest, synthesise gains for that sample time.
    Check(CheckArgs),
    /// Evaluate the control law at the states in STATE (one JSON object, or JSON
    /// Lines; `-` reads standard input), one JSON line out per state.
    Eval(EvalArgs),
    /// Simulate SPEC's controller against its plant (true θ from [simulation]
    /// theta_true or --theta-true) and write metrics.json, trace.csv and SVG figures.
    Sim(SimArgs),
    /// Least-squares θ from a recorded run (CSV columns t,u,y) through the
    /// controller's K-filters; prints θ̂, σ and a TOML [adaptation] fragment.
    Identify(IdentifyArgs),
    /// Generate the controller as a no_std Rust module (NAME.rs) or C99 (NAME.h,
    /// NAME.c).
    Gen(GenArgs),
}

/// The reference of `arc sim`, and the envelope of `arc check --sample-time`.
#[derive(Debug, Args, Clone)]
pub struct ReferenceArgs {
    /// The reference: a faded sine, or back-and-forth point-to-point moves.
    #[arg(long, value_enum, default_value_t = ReferenceKind::Sine)]
    pub reference: ReferenceKind,
    /// Sine amplitude (output unit).
    #[arg(long, value_name = "A", default_value_t = 0.05, value_parser = finite, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Sine frequency (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 1.0, value_parser = finite, allow_hyphen_values = true)]
    pub frequency: f64,
    /// Sine fade-in time (s).
    #[arg(long, value_name = "S", default_value_t = 0.5, value_parser = finite, allow_hyphen_values = true)]
    pub fade: f64,
    /// Point-to-point move distance (output unit).
    #[arg(long, value_name = "D", default_value_t = 0.4, value_parser = finite, allow_hyphen_values = true)]
    pub distance: f64,
    /// Point-to-point velocity limit (output unit/s).
    #[arg(long, value_name = "V", default_value_t = 1.0, value_parser = finite, allow_hyphen_values = true)]
    pub v_max: f64,
    /// Point-to-point acceleration limit (output unit/s²).
    #[arg(long, value_name = "A", default_value_t = 12.0, value_parser = finite, allow_hyphen_values = true)]
    pub a_max: f64,
    /// Point-to-point jerk limit (output unit/s³).
    #[arg(long, value_name = "J", default_value_t = 600.0, value_parser = finite, allow_hyphen_values = true)]
    pub jerk: f64,
    /// Point-to-point dwell at each end (s).
    #[arg(long, value_name = "S", default_value_t = 0.5, value_parser = finite, allow_hyphen_values = true)]
    pub dwell: f64,
}

/// The kinds of reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReferenceKind {
    /// `amplitude · sin 2π f t`, faded in.
    Sine,
    /// Point-to-point moves with dwells.
    P2p,
}

/// `arc check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The spec file.
    pub spec: String,
    /// A failing Theorem 1 condition, a plant that is not minimum phase at
    /// theta_init or theta_true (and, with --sample-time, a failing
    /// sampled-loop check) is an error, not a warning.
    #[arg(long)]
    pub strict: bool,
    /// Sample time (s): adds Theorem 1's bounds and the sampled-loop check.
    #[arg(long, value_name = "TS", value_parser = positive, allow_hyphen_values = true)]
    pub sample_time: Option<f64>,
    /// Bound δ̄ of the lumped disturbance |Δ̄_1| (units of ẏ) for the bounds (57).
    #[arg(long, value_name = "D", default_value_t = 0.0, value_parser = non_negative, allow_hyphen_values = true, requires = "sample_time")]
    pub delta_bar: f64,
    /// Duration of each nominal closed-loop run (s).
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = positive, allow_hyphen_values = true, requires = "sample_time")]
    pub duration: f64,
    /// Sensor quantum of the nominal runs (output unit; 0: exact).
    #[arg(long, value_name = "Q", default_value_t = 0.0, value_parser = non_negative, allow_hyphen_values = true, requires = "sample_time")]
    pub quantum: f64,
    /// Height of the envelope's step (output unit; default the sine's
    /// amplitude, none with p2p; 0: no step).
    #[arg(long, value_name = "H", value_parser = finite, allow_hyphen_values = true, requires = "sample_time")]
    pub step: Option<f64>,
    /// Rise time of the step (s; default a quarter of the sine's period).
    #[arg(long, value_name = "S", value_parser = finite, allow_hyphen_values = true, requires = "sample_time")]
    pub step_time: Option<f64>,
    /// Write the spec with gains synthesised for --sample-time to OUT.toml.
    #[arg(long, value_name = "OUT.toml", requires = "sample_time")]
    pub suggest: Option<String>,
    /// The envelope's reference.
    #[command(flatten)]
    pub reference: ReferenceArgs,
}

/// `arc eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The spec file.
    pub spec: String,
    /// The state(s): a JSON object or JSON Lines file, `-` for standard input.
    pub state: String,
}

/// `arc sim`'s plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantKind {
    /// The plant of the class with the true θ.
    Class,
    /// The realistic linear motor (friction, cogging harmonics, encoder).
    Motor,
}

/// `arc sim`'s excitations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExciteKind {
    /// A linear chirp from f0 to f1 over the run.
    Chirp,
    /// A pseudo-random binary sequence with bit time 1/(2·f1).
    Prbs,
}

/// `arc sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// The spec file.
    pub spec: String,
    /// A failing Theorem 1 condition or a plant that is not minimum phase at
    /// theta_init or theta_true is an error, not a warning.
    #[arg(long)]
    pub strict: bool,
    /// Duration (s).
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = finite, allow_hyphen_values = true)]
    pub duration: f64,
    /// Start of the window the errors are measured over (s).
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = finite, allow_hyphen_values = true)]
    pub eval_from: f64,
    /// Sample time (s; default [controller] sample_time).
    #[arg(long, value_name = "TS", value_parser = positive, allow_hyphen_values = true)]
    pub sample_time: Option<f64>,
    /// RK4 sub-steps per sample.
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = count, allow_hyphen_values = true)]
    pub substeps: usize,
    /// Sensor quantum (output unit; 0: exact).
    #[arg(long, value_name = "Q", default_value_t = 0.0, value_parser = finite, allow_hyphen_values = true)]
    pub quantum: f64,
    /// The true θ of the class plant, comma-separated (overrides [simulation] theta_true).
    #[arg(long, value_name = "a,b,...", value_parser = finite_list, allow_hyphen_values = true)]
    pub theta_true: Option<FiniteList>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "target/arc_sim")]
    pub out: String,
    /// The plant.
    #[arg(long, value_enum, default_value_t = PlantKind::Class)]
    pub plant: PlantKind,
    /// Add an excitation to u.
    #[arg(long, value_enum)]
    pub excite: Option<ExciteKind>,
    /// Excitation amplitude (input unit).
    #[arg(long, value_name = "A", default_value_t = 1.0, value_parser = non_negative, allow_hyphen_values = true)]
    pub excite_amplitude: f64,
    /// Chirp start frequency (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 1.0, value_parser = non_negative, allow_hyphen_values = true)]
    pub excite_f0: f64,
    /// Chirp end frequency, or the PRBS's bit rate / 2 (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 50.0, value_parser = positive, allow_hyphen_values = true)]
    pub excite_f1: f64,
    /// Write t,u,y (applied u, measured y) of every sample to FILE.csv, for `arc identify`.
    #[arg(long, value_name = "FILE.csv")]
    pub record: Option<String>,
    /// Run the direct law alone, without the spec's [estimator].
    #[arg(long)]
    pub no_estimator: bool,
    /// The reference.
    #[command(flatten)]
    pub reference: ReferenceArgs,
}

/// `arc identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The spec file.
    pub spec: String,
    /// The recorded run (CSV with columns t,u,y).
    pub data: String,
    /// Samples to skip at the start (s; default 10 observer time constants).
    #[arg(long, value_name = "S", value_parser = finite, allow_hyphen_values = true)]
    pub skip: Option<f64>,
    /// y between samples: `linear` (4 sub-steps), `linear:M`, or `zoh` (held, as the controller does).
    #[arg(long, value_name = "HOLD", default_value = "linear")]
    pub hold: String,
    /// Bounds θ̂ ± max(Kσ, F|θ̂|, F·max|θ̂ of its group|): K.
    #[arg(long, value_name = "K", default_value_t = 5.0, value_parser = finite, allow_hyphen_values = true)]
    pub sigmas: f64,
    /// The margin F of the bounds.
    #[arg(long, value_name = "F", default_value_t = 0.25, value_parser = finite, allow_hyphen_values = true)]
    pub margin: f64,
    /// Also write the TOML fragment to FILE.toml.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<String>,
}

/// `arc gen`'s languages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LangKind {
    /// A no_std Rust module.
    Rust,
    /// C99 (a header and a source file).
    C,
}

/// `arc gen`'s tuning inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TuningKind {
    /// Gains and bounds baked into the code.
    Baked,
    /// Gains and bounds a run-time `Tuning` (Rust).
    Runtime,
}

/// `arc gen`.
#[derive(Debug, Args)]
pub struct GenArgs {
    /// The spec file.
    pub spec: String,
    /// The language.
    #[arg(long, value_enum)]
    pub lang: LangKind,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: String,
    /// Sample time (s; default [controller] sample_time).
    #[arg(long, value_name = "TS", value_parser = positive, allow_hyphen_values = true)]
    pub sample_time: Option<f64>,
    /// Base name of the files and symbols (default the spec file's stem).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Gains baked in, or a run-time `Tuning` (Rust).
    #[arg(long, value_enum, default_value_t = TuningKind::Baked)]
    pub tuning: TuningKind,
    /// A failing Theorem 1 condition or a plant that is not minimum phase at
    /// theta_init or theta_true is an error, not a warning.
    #[arg(long)]
    pub strict: bool,
}

/// A comma-separated list of finite numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteList(pub Vec<f64>);

/// A finite number.
pub fn finite(v: &str) -> Result<f64, String> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("`{v}` is not a finite number"))
}

/// A finite number > 0.
pub fn positive(v: &str) -> Result<f64, String> {
    finite(v).and_then(|x| {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(format!("{x} must be > 0"))
        }
    })
}

/// A finite number ≥ 0.
pub fn non_negative(v: &str) -> Result<f64, String> {
    finite(v).and_then(|x| {
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(format!("{x} must be ≥ 0"))
        }
    })
}

/// A count ≥ 1.
pub fn count(v: &str) -> Result<usize, String> {
    v.parse::<usize>()
        .ok()
        .filter(|&m| m >= 1)
        .ok_or_else(|| format!("`{v}` is not a count ≥ 1"))
}

/// A comma-separated list of finite numbers.
pub fn finite_list(v: &str) -> Result<FiniteList, String> {
    v.split(',')
        .enumerate()
        .map(|(i, x)| finite(x).map_err(|e| format!("θ[{i}] (entry {} of the list): {e}", i + 1)))
        .collect::<Result<Vec<_>, _>>()
        .map(FiniteList)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn values_are_checked_with_a_reason() {
        assert_eq!(finite(" 2.5"), Ok(2.5));
        assert!(finite("inf").unwrap_err().contains("not a finite number"));
        assert!(positive("0").unwrap_err().contains("must be > 0"));
        assert!(non_negative("-1").unwrap_err().contains("≥ 0"));
        assert!(count("0").unwrap_err().contains("count ≥ 1"));
        assert_eq!(finite_list("-1, 2").unwrap().0, vec![-1.0, 2.0]);
        assert!(finite_list("1,x")
            .unwrap_err()
            .contains("θ[1] (entry 2 of the list)"));
    }
}
