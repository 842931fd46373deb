//! `octolink`: the Octolink command-line entry point (contract in `docs/design.md`, "CLI contract").
//!
//! - `octolink` (no arguments) = `octolink sitl`.
//! - `octolink sitl [--airframe NAME|FILE] [--instance N] [--speed-factor F] [--home LAT,LON,ALT]
//!   [--signing-key FILE] [--data-dir DIR] [--no-tlog]`
//! - `octolink run SCENARIO.toml [--out DIR]`: headless run; writes DIR/summary.json,
//!   DIR/timeseries.csv, DIR/flight.ulg (docs/logging.md) and DIR/*.png, prints the summary JSON. Default DIR: out/<file stem>.
//! - `octolink airframe NAME|FILE`: prints the airframe JSON.
//! - `octolink params [--data-dir DIR [--instance N]]`: the parameter table, or the parameters
//!   stored in DIR/<N>/params (docs/storage.md).
//! - `octolink sweep [--scenario FILE] [--out DIR] [--orders ..] [--poles ..]`: the wrench
//!   estimator's r x p sweep (docs/estimator.md).
//! - `octolink compare [--out DIR]`: the three controllers side by side
//!   (docs/controller-comparison.md).
//! - `octolink batch SPEC.toml [--out DIR]` and `batch plan|run|merge|replay`: Monte Carlo
//!   campaigns, sharded for cluster engines (docs/batch.md; `sitl::headless::batch::cli`).
//! - `octolink bench [--scenario FILE] [--runs N]`: real-time factors with recording on and off,
//!   controller (+ allocation) step time (docs/performance.md).
//!
//! Exit codes: 0 success; 1 the run or writing results failed; 2 bad input (bad scenario or
//! airframe file, bad arguments).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
mod studies;
use sitl::headless::output::OutputError;
use sitl::headless::scenario::Scenario;
use sitl::mavlink::geo::GeoOrigin;
use sitl::mavlink::signing::store::load_key_file;
use sitl::realtime::cli::{
    parse_core, parse_home, parse_port, parse_speed_factor, parse_swarm, parse_vehicles,
};
use sitl::realtime::spec::VehicleDescription;
use studies::{cmd_airframe, cmd_bench, cmd_compare, cmd_sweep};

/// Octolink: a MAVLink-compatible multirotor flight-controller emulator.
#[derive(Debug, Parser)]
#[command(name = "octolink", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Fly a simulated vehicle in real time behind MAVLink (PX4 SITL ports). The default.
    Sitl(SitlArgs),
    /// Run a scenario file headless and write summary.json, timeseries.csv and PNG plots.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory [default: out/<scenario file stem>].
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Print the parameter table (name, type, unit, range, default, description) as Markdown;
    /// with --data-dir, the parameters stored in DIR/<instance>/params instead.
    Params {
        /// Root of the per-instance data directories (as `octolink sitl --data-dir`).
        #[arg(long, value_name = "DIR")]
        data_dir: Option<PathBuf>,
        /// Instance whose stored parameters to print.
        #[arg(long, default_value_t = 0, requires = "data_dir")]
        instance: u16,
    },
    /// Sweep the wrench estimator's order r and pole p on the Ex. 4 scenario (seed Figs. 3-9):
    /// writes DIR/sweep.md (table), sweep.csv and overlay PNGs.
    Sweep {
        /// Base scenario [default: scenarios/seed/ex4-estimator.toml].
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, short, default_value = "out/sweep")]
        out: PathBuf,
        /// Orders r, comma separated.
        #[arg(long, value_delimiter = ',', default_values_t = sitl::headless::sweep::ORDERS)]
        orders: Vec<u32>,
        /// Poles p (rad/s), comma separated.
        #[arg(long, value_delimiter = ',', default_values_t = sitl::headless::sweep::POLES)]
        poles: Vec<f64>,
    },
    /// Compare the geometric, hierarchical and passivity-based controllers (seed Ex. 2) on the
    /// Ex. 5 line, a fast circle and a large initial attitude error, with and without the Ex. 4
    /// disturbances and their compensation: writes DIR/comparison.md (table), .csv and PNGs.
    Compare {
        /// Output directory.
        #[arg(long, short, default_value = "out/compare")]
        out: PathBuf,
    },
    /// Monte Carlo campaign over a base scenario (docs/batch.md): `batch SPEC.toml --out DIR`,
    /// or `batch plan|run --shard i/n|merge|replay`.
    Batch(sitl::headless::batch::cli::BatchArgs),
    /// Print the headless loop's figures: real-time factor of a scenario with recording on and
    /// off, controller and controller + allocation step time (docs/performance.md).
    Bench {
        /// Scenario [default: scenarios/seed/ex5-geometric.toml, built in].
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Runs of each kind.
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        runs: u32,
    },
    /// Print an airframe's geometry and effectiveness matrix as JSON.
    Airframe {
        /// Preset name (quad-x, quad-plus, hexa-x, octo-x) or airframe TOML file.
        airframe: String,
    },
}

/// Options of `octolink sitl` (mapped onto `sitl::realtime::SitlOptions`).
#[derive(Clone, Debug, Args)]
struct SitlArgs {
    /// Airframe preset name or airframe TOML file (flown with the preset's mass and inertia).
    #[arg(long, default_value = "quad-x")]
    airframe: String,
    /// Vehicle file: the [vehicle], [plant] and [environment] tables of a scenario file (nominal
    /// model, true model and its errors, motor lag, ground/ceiling/boxes). Wins over --airframe.
    #[arg(long, value_name = "FILE.toml")]
    vehicle: Option<PathBuf>,
    /// Instance i: ports 18570+i / 14580+i, MAVLink system id 1+i.
    #[arg(long, default_value_t = 0)]
    instance: u16,
    /// Simulated seconds per wall-clock second (1.0 = real time).
    #[arg(long, default_value_t = 1.0, value_parser = parse_speed_factor)]
    speed_factor: f64,
    /// Home position LAT,LON,ALT (deg, deg, m AMSL) [default: 47.397742,8.545594,488.0].
    #[arg(long, value_parser = parse_home, allow_hyphen_values = true)]
    home: Option<GeoOrigin>,
    /// Number of vehicles in this process (instances i..i+N-1, system ids 1+i..; at most 254).
    #[arg(long, default_value_t = 1, value_parser = parse_vehicles)]
    vehicles: u16,
    /// Physics and control rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// Bind the GCS link on this UDP port instead of 18570+i (with --vehicles: the first; vehicle
    /// k adds k). 0: an ephemeral port for every vehicle, which answers whoever speaks first.
    #[arg(long, value_parser = parse_port)]
    gcs_port: Option<u16>,
    /// Bind the API link on this UDP port instead of 14580+i (with --vehicles: the first; vehicle
    /// k adds k). 0: an ephemeral port for every vehicle, which answers whoever speaks first.
    #[arg(long, value_parser = parse_port)]
    api_port: Option<u16>,
    /// Send GCS telemetry to HOST:PORT before any peer speaks (default 127.0.0.1:14550).
    #[arg(long)]
    gcs_remote: Option<std::net::SocketAddr>,
    /// Send API telemetry to HOST:PORT before any peer speaks (default 127.0.0.1:14540+i).
    #[arg(long)]
    api_remote: Option<std::net::SocketAddr>,
    /// Stop after this many simulated seconds (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
    /// Print loop-period and link statistics every 10 s and at the end.
    #[arg(long)]
    stats: bool,
    /// MAVLink 2 signing key: FILE holds 32 raw bytes or 64 hex characters (docs/security-signing.md).
    #[arg(long, value_name = "FILE")]
    signing_key: Option<PathBuf>,
    /// Root of the per-instance state (parameters, ULogs in log/, tlogs in tlog/, signing key
    /// and timestamp): instance i uses DIR/<i> (docs/storage.md).
    #[arg(long, value_name = "DIR", default_value = "octolink-data")]
    data_dir: PathBuf,
    /// Do not write the tlog (every MAVLink frame in and out) to DIR/<i>/tlog/.
    #[arg(long)]
    no_tlog: bool,
    /// Write JSON (pid, ports, URLs, sysids, data dirs) to FILE atomically once every vehicle
    /// accepts commands (docs/sitl.md, "Ready file"); removed at a clean exit.
    #[arg(long, value_name = "FILE")]
    ready_file: Option<PathBuf>,
    /// Serve all vehicles on one UDP endpoint, as a MAVLink router (sysids 1+i.., frames routed
    /// by target system, every vehicle's telemetry to every peer); port 0: ephemeral.
    #[arg(long, value_name = "udp:HOST:PORT", value_parser = parse_swarm,
          conflicts_with_all = ["gcs_port", "api_port", "gcs_remote", "api_remote", "signing_key"])]
    swarm: Option<std::net::SocketAddr>,
    /// Controller core: f64 (default) or f32, the same flight software built with single-precision
    /// arithmetic, as a Cortex-M4F flies it (docs/scalar.md).
    #[arg(long, default_value = "f64", value_parser = parse_core)]
    core: sitl::physics::core::Scalar,
}

impl Default for SitlArgs {
    fn default() -> Self {
        Self {
            airframe: "quad-x".to_string(),
            vehicle: None,
            instance: 0,
            speed_factor: 1.0,
            home: None,
            vehicles: 1,
            rate_hz: 1000.0,
            gcs_port: None,
            api_port: None,
            gcs_remote: None,
            api_remote: None,
            duration: None,
            stats: false,
            signing_key: None,
            data_dir: PathBuf::from("octolink-data"),
            no_tlog: false,
            ready_file: None,
            swarm: None,
            core: sitl::physics::core::Scalar::F64,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        None => cmd_sitl(&SitlArgs::default()),
        Some(Command::Sitl(args)) => cmd_sitl(&args),
        Some(Command::Run { scenario, out }) => cmd_run(&scenario, out.as_deref()),
        Some(Command::Airframe { airframe }) => cmd_airframe(&airframe),
        Some(Command::Sweep {
            scenario,
            out,
            orders,
            poles,
        }) => cmd_sweep(scenario.as_deref(), &out, &orders, &poles),
        Some(Command::Compare { out }) => cmd_compare(&out),
        Some(Command::Batch(args)) => sitl::headless::batch::cli::run(&args),
        Some(Command::Params {
            data_dir: Some(dir),
            instance,
        }) => cmd_stored_params(&dir, instance),
        Some(Command::Bench { scenario, runs }) => cmd_bench(scenario.as_deref(), runs),
        Some(Command::Params { data_dir: None, .. }) => {
            let mut md = String::new();
            // Writing into a String cannot fail.
            let _ = firmware::params::write_markdown(&mut md);
            print!("{md}");
            ExitCode::SUCCESS
        }
    }
}

fn cmd_sitl(args: &SitlArgs) -> ExitCode {
    let home = args.home.unwrap_or(GeoOrigin::PX4_DEFAULT);
    let vehicle = match VehicleDescription::load(args.vehicle.as_deref(), &args.airframe) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            return ExitCode::from(2);
        }
    };
    vehicle
        .warnings()
        .for_each(|w| eprintln!("octolink: warning: {w}"));
    if !(args.rate_hz.is_finite() && (50.0..=10_000.0).contains(&args.rate_hz)) {
        eprintln!(
            "octolink: error: --rate-hz must be in [50, 10000], got {}",
            args.rate_hz
        );
        return ExitCode::from(2);
    }
    let signing_key = match args.signing_key.as_deref().map(load_key_file).transpose() {
        Ok(k) => k,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            return ExitCode::from(2);
        }
    };
    let opts = sitl::realtime::SitlOptions {
        vehicle,
        instance: args.instance,
        vehicles: args.vehicles,
        speed_factor: args.speed_factor,
        home,
        rate_hz: args.rate_hz,
        gcs_port: args.gcs_port,
        api_port: args.api_port,
        gcs_remote: args.gcs_remote,
        api_remote: args.api_remote,
        duration_s: args.duration,
        stats: args.stats,
        params: sitl::storage::params::sitl_defaults(),
        signing_key,
        data_dir: args.data_dir.clone(),
        tlog: !args.no_tlog,
        ready_file: args.ready_file.clone(),
        swarm: args.swarm,
        core: args.core,
    };
    match sitl::realtime::run_sitl(&opts) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            let usage = matches!(e, sitl::realtime::SitlError::Usage(_));
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

/// `octolink params --data-dir DIR`: the stored parameters of instance `instance`
/// (docs/storage.md). Exit 0 (also with no file), 1 unreadable, 2 corrupt (set aside).
fn cmd_stored_params(root: &Path, instance: u16) -> ExitCode {
    let data = sitl::storage::DataDir::for_instance(root, instance);
    match sitl::storage::params::listing(&data.params_path()) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("octolink: error: {e}");
            match e {
                sitl::storage::params::ParamFileError::Io(..) => ExitCode::from(1),
                sitl::storage::params::ParamFileError::Corrupt { .. } => ExitCode::from(2),
            }
        }
    }
}

fn default_out_dir(scenario: &Path) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".to_string());
    Path::new("out").join(stem)
}

fn cmd_run(path: &Path, out: Option<&Path>) -> ExitCode {
    // Validate everything before touching the file system.
    let scenario = match Scenario::from_file(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(w) = sitl::headless::stability::torque_warning(&scenario) {
        eprintln!("octolink: warning: {w}");
    }
    let out_dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out_dir(path));
    let started = Instant::now();
    let result = match sitl::headless::runner::run_scenario(&scenario) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("octolink: error: run {}: {e}", path.display());
            return ExitCode::from(1);
        }
    };
    if let Some(f) = &result.failure {
        eprintln!("octolink: warning: run stopped early: {f}");
    }
    let mut summary = result.summary;
    if summary.scenario.is_empty() {
        summary.scenario = scenario.display_name().to_string();
    }
    if summary.wall_time_s <= 0.0 {
        summary.wall_time_s = started.elapsed().as_secs_f64();
        summary.real_time_factor =
            (summary.wall_time_s > 0.0).then(|| summary.sim_time_s / summary.wall_time_s);
    }
    let write = || -> Result<(), OutputError> {
        std::fs::create_dir_all(&out_dir).map_err(|source| OutputError::Io {
            path: out_dir.clone(),
            source,
        })?;
        summary.write(out_dir.join("summary.json"))?;
        result.recorder.write_csv(out_dir.join("timeseries.csv"))?;
        result.recorder.write_plots(&out_dir)?;
        let ulg = out_dir.join("flight.ulg");
        sitl::headless::output::ulog::write_ulog(
            &result.recorder,
            &ulg,
            scenario.display_name(),
            scenario.estimator.active(),
        )
        .map_err(|source| OutputError::Io { path: ulg, source })?;
        Ok(())
    };
    if let Err(e) = write() {
        eprintln!("octolink: error: writing results: {e}");
        return ExitCode::from(1);
    }
    println!("{}", summary.to_json_pretty());
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn home_parses_and_checks() {
        let h = parse_home("47.397742,8.545594,488.0").unwrap();
        assert_eq!(h, GeoOrigin::PX4_DEFAULT);
        assert!(parse_home("-33.9, 151.2, -5").is_ok());
        assert!(parse_home("91,0,0").is_err());
        assert!(parse_home("1,2").is_err());
        assert!(parse_home("a,b,c").is_err());
    }

    #[test]
    fn sitl_options_parse() {
        let cli = Cli::try_parse_from([
            "octolink",
            "sitl",
            "--airframe",
            "hexa-x",
            "--instance",
            "2",
            "--speed-factor",
            "4",
            "--home",
            "-33.9,151.2,10",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Sitl(a)) => {
                assert_eq!(a.airframe, "hexa-x");
                assert_eq!(a.instance, 2);
                assert_eq!(a.speed_factor, 4.0);
                assert_eq!(a.home.unwrap().lat_deg, -33.9);
            }
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["octolink", "sitl", "--speed-factor", "0"]).is_err());
        assert!(Cli::try_parse_from(["octolink"]).unwrap().command.is_none());
    }
}
