//! The `stockbridge` command line: the same operations as the HTTP API, on
//! files or stdin (`-`). JSON answers go to stdout; problems go to stderr
//! with their field paths and a non-zero exit code.
//!
//! `--catalog FILE` (any command, repeatable) adds user conductors and
//! dampers, checked and installed before the command runs.

use clap::{Parser, Subcommand, ValueEnum};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;
use stockbridge::operations::catalog::{catalog_json, catalog_text, CatalogKind};
use stockbridge::operations::line::PreparedLine;
use stockbridge::operations::{
    self, OperationError, Prepare, PreparedIdentify, PreparedImpedance, PreparedModes,
    PreparedOptimisation, PreparedResponse, ResponseOutputs,
};
use stockbridge::optimise::control::{CancelToken, Progress};

#[derive(Parser)]
#[command(
    name = "stockbridge",
    version,
    about = "Stockbridge damper design from a coupled conductor–damper FE model"
)]
struct Cli {
    /// A user catalogue (JSON with `conductors` and/or `dampers` arrays, the schema
    /// of data/*.json) whose entries every command may name by id; repeatable.
    /// `serve` also reads the files of STOCKBRIDGE_CATALOG (`:`-separated).
    #[arg(long, global = true, value_name = "FILE")]
    catalog: Vec<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies of the coupled span (CASE.json or - for stdin).
    Modes { case: String },
    /// Aeolian response over the wind band: amplitude, strain and ratio at every clamp.
    Response {
        case: String,
        /// `json`: the full answer; `text`: one screen for a person (the case, the
        /// verdict, the worst clamp, the governing frequencies).
        #[arg(long, value_enum, default_value_t = AnswerFormat::Json)]
        format: AnswerFormat,
        /// Also write the strain-ratio plot (bare span and with the dampers) to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Also write the amplitude envelope along the span at the worst resonance to this SVG file.
        #[arg(long)]
        envelope_svg: Option<PathBuf>,
    },
    /// Best damper count, positions and masses over the band and the scenarios,
    /// beside the rules of thumb; progress on stderr.
    Optimise {
        case: String,
        /// `json`: the full answer; `text`: one screen for a person (the verdict,
        /// the design per end, the worst with where and when, the alternatives).
        #[arg(long, value_enum, default_value_t = AnswerFormat::Json)]
        format: AnswerFormat,
        /// Also write the bar chart of worst ratios per design to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// A whole line: LINE.json (shared settings and `spans`) or LINE.csv (a span
    /// table, with --settings for the shared settings); one optimisation per
    /// distinct span, a row per span and the line's summary; progress on stderr.
    Line {
        line: String,
        /// The shared settings of a CSV line (an optimisation request without `span`).
        #[arg(long, value_name = "SHARED.json")]
        settings: Option<PathBuf>,
        /// `json`: the full answer; `csv`: one row per span; `text`: the table and summary.
        #[arg(long, value_enum, default_value_t = LineFormat::Json)]
        format: LineFormat,
    },
    /// Laboratory impedance curve of a damper: a catalogue id, DAMPER.json, a request file, or -.
    Impedance {
        damper: String,
        /// Also write the impedance plot (magnitude, phase, power) to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// A damper record fitted to a measured lab curve (MEASURED.json: `{"measured": {…}}`
    /// and what the curve cannot tell, or -): the damper, the fit and its residual per point.
    Identify {
        measured: String,
        /// Also write the measured and the identified curves (magnitude, phase, power) to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// The catalogue's conductors or dampers, built-in and user: id, name, key
    /// fields, origin and source.
    Catalog {
        #[arg(value_enum)]
        kind: CatalogWhat,
        /// `text`: a table; `json`: the records with their origin, as
        /// GET /v1/catalog/conductors|dampers answers.
        #[arg(long, value_enum, default_value_t = AnswerFormat::Text)]
        format: AnswerFormat,
    },
    /// Run the HTTP API (contract: api/openapi.yaml); STOCKBRIDGE_TOKEN set = bearer auth.
    Serve(stockbridge::service::ServeArgs),
    /// Exit 0 if the server at --addr answers GET /healthz (container HEALTHCHECK).
    Healthcheck(stockbridge::service::HealthcheckArgs),
}

/// Which half of the catalogue `catalog` lists.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CatalogWhat {
    Conductors,
    Dampers,
}

/// How an answer is printed on stdout.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum AnswerFormat {
    Json,
    Text,
}

/// How `line` prints its answer.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LineFormat {
    Json,
    Csv,
    Text,
}

/// Reads a file, or stdin for `-`.
fn read_source(path: &str) -> Result<String, String> {
    if path == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| format!("reading stdin: {e}"))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path).map_err(|e| format!("reading {path}: {e}"))
    }
}

fn print_json<T: serde::Serialize>(value: &T) -> Result<(), String> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| format!("serialising the answer: {e}"))?;
    print_text(&format!("{text}\n"))
}

/// Write `text` to stdout as it is.
fn print_text(text: &str) -> Result<(), String> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()) {
        // A closed pipe (`| head`) is the reader's choice, not a failure.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("writing the answer: {e}"))
        }
        _ => Ok(()),
    }
}

fn report(e: &OperationError) -> String {
    match e {
        OperationError::Input(input) if !input.field_errors().is_empty() => {
            let lines: Vec<String> = input
                .field_errors()
                .iter()
                .map(|f| format!("  {}: {}", f.path, f.reason))
                .collect();
            format!("invalid input:\n{}", lines.join("\n"))
        }
        other => other.to_string(),
    }
}

fn run(cli: Cli) -> Result<(), String> {
    let Cli { catalog, command } = cli;
    // The service adds STOCKBRIDGE_CATALOG and installs both with its config.
    if !matches!(command, Command::Serve(_)) {
        stockbridge::input::install_user_catalogues(&catalog).map_err(|e| e.to_string())?;
    }
    match command {
        Command::Serve(mut args) => {
            args.catalog = catalog;
            stockbridge::service::serve_blocking(args)
        }
        Command::Healthcheck(args) => stockbridge::service::healthcheck(&args),
        Command::Modes { case } => {
            let text = read_source(&case)?;
            let prepared = PreparedModes::from_json(&text).map_err(|e| report(&e))?;
            print_json(&prepared.compute().map_err(|e| report(&e))?)
        }
        Command::Response {
            case,
            format,
            svg,
            envelope_svg,
        } => response(&case, format, svg, envelope_svg),
        Command::Optimise { case, format, svg } => optimise(&case, format, svg),
        Command::Line {
            line,
            settings,
            format,
        } => line_command(&line, settings, format),
        Command::Impedance { damper, svg } => impedance(damper, svg),
        Command::Identify { measured, svg } => {
            let text = read_source(&measured)?;
            let out = PreparedIdentify::from_json(&text)
                .and_then(PreparedIdentify::compute)
                .map_err(|e| report(&e))?;
            print_json(&out)?;
            write_svg(svg, || Some(operations::identify_svg(&out)))
        }
        Command::Catalog { kind, format } => {
            let kind = match kind {
                CatalogWhat::Conductors => CatalogKind::Conductors,
                CatalogWhat::Dampers => CatalogKind::Dampers,
            };
            match format {
                AnswerFormat::Json => print_json(&catalog_json(kind)),
                AnswerFormat::Text => print_text(&catalog_text(kind)),
            }
        }
    }
}

/// `response`: the case is prepared and computed once; the answer (JSON or
/// text) and both plots come from that one run.
fn response(
    case: &str,
    format: AnswerFormat,
    svg: Option<PathBuf>,
    envelope_svg: Option<PathBuf>,
) -> Result<(), String> {
    let text = read_source(case)?;
    let wanted = ResponseOutputs {
        strain_svg: svg.is_some(),
        envelope_svg: envelope_svg.is_some(),
    };
    let run = PreparedResponse::from_json(&text)
        .and_then(|p| p.compute(wanted))
        .map_err(|e| report(&e))?;
    match format {
        AnswerFormat::Json => print_json(run.answer())?,
        AnswerFormat::Text => print_text(&operations::text::response_text(run.answer()))?,
    }
    write_svg(svg, || run.strain_svg())?;
    write_svg(envelope_svg, || run.envelope_svg())
}

/// `optimise`, with a progress bar on stderr (phase, best verified ratio, ETA).
fn optimise(case: &str, format: AnswerFormat, svg: Option<PathBuf>) -> Result<(), String> {
    let text = read_source(case)?;
    let prepared = PreparedOptimisation::from_json(&text).map_err(|e| report(&e))?;
    let bar = progress_bar();
    let on_progress = |p: Progress| {
        bar.set_position((p.fraction * 1000.0) as u64);
        let best = p
            .best_ratio
            .map_or(String::new(), |b| format!(", best verified {b:.3}"));
        let eta = p
            .eta_s
            .map_or(String::new(), |s| format!(", about {s:.0} s left"));
        bar.set_message(format!("{}{best}{eta}", p.phase));
    };
    let out = prepared.run(&on_progress, &CancelToken::new());
    bar.finish_and_clear();
    let out = out.map_err(|e| report(&e))?;
    match format {
        AnswerFormat::Json => print_json(&out)?,
        AnswerFormat::Text => {
            let value = serde_json::to_value(&out).map_err(|e| format!("serialising: {e}"))?;
            let text = operations::text::optimisation_text(&value)
                .ok_or("the answer could not be summarised")?;
            print_text(&text)?
        }
    }
    write_svg(svg, || Some(operations::optimisation_svg(&out)))
}

/// `line`: a `.csv` file (or one whose first character is not `{`) is a
/// span table; anything else a JSON line request.
fn line_command(line: &str, settings: Option<PathBuf>, format: LineFormat) -> Result<(), String> {
    let text = read_source(line)?;
    let settings = match settings {
        Some(path) => Some(read_source(&path.to_string_lossy())?),
        None => None,
    };
    let is_csv = line.to_lowercase().ends_with(".csv")
        || !text
            .trim_start_matches('\u{feff}')
            .trim_start()
            .starts_with('{');
    let prepared = if is_csv {
        PreparedLine::from_csv(&text, settings.as_deref())
    } else if settings.is_some() {
        return Err("--settings is for a CSV line; a JSON line carries its settings".into());
    } else {
        PreparedLine::from_json(&text)
    }
    .map_err(|e| report(&e))?;
    let bar = progress_bar();
    let on_progress = |p: Progress| {
        bar.set_position((p.fraction * 1000.0) as u64);
        let spans = p
            .spans
            .as_ref()
            .map_or(String::new(), |s| format!("spans {}/{}, ", s.done, s.total));
        let eta = p
            .eta_s
            .map_or(String::new(), |s| format!(", about {s:.0} s left"));
        bar.set_message(format!("{spans}{}{eta}", p.phase));
    };
    let out = prepared.run(&on_progress, &CancelToken::new());
    bar.finish_and_clear();
    let out = out.map_err(|e| report(&e))?;
    match format {
        LineFormat::Json => print_json(&out),
        LineFormat::Csv => print_text(&out.to_csv()),
        LineFormat::Text => print_text(&out.to_text()),
    }
}

/// The progress bar `optimise` and `line` draw on stderr.
fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// `impedance`: a bare catalogue id is not a file, so the input layer decides.
fn impedance(damper: String, svg: Option<PathBuf>) -> Result<(), String> {
    let text = if damper == "-" || std::path::Path::new(&damper).is_file() {
        read_source(&damper)?
    } else {
        damper
    };
    let out = PreparedImpedance::from_cli(&text)
        .and_then(PreparedImpedance::compute)
        .map_err(|e| report(&e))?;
    print_json(&out)?;
    write_svg(svg, || Some(operations::impedance_svg(&out)))
}

/// Draw a plot and write it to `path` when one was asked for.
fn write_svg(path: Option<PathBuf>, plot: impl FnOnce() -> Option<String>) -> Result<(), String> {
    let Some(path) = path else {
        return Ok(());
    };
    let svg = plot().ok_or_else(|| format!("{}: no plot was drawn", path.display()))?;
    std::fs::write(&path, svg).map_err(|e| format!("writing {}: {e}", path.display()))
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("stockbridge: {message}");
            ExitCode::FAILURE
        }
    }
}
