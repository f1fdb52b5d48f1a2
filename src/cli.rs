//! The command line (clap); no physics here.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Sypka: bulk cargo flowing over working surfaces, particle by particle.
#[derive(Parser, Debug)]
#[command(name = "sypka", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Sub-commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scenario and write its MCAP file.
    Run {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// Output MCAP file (default: the scenario's `output.file`, relative to the current folder).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// No progress output.
        #[arg(short, long)]
        quiet: bool,
        /// Override a scenario field: PATH=VALUE in RON (`duration=0.5`,
        /// `factories[0].rate=Mass(25.0)`, `materials.ore.density=2600`); repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Worker threads (default: all cores; results are identical for any count).
        #[arg(long)]
        threads: Option<usize>,
        /// Run even what would fail at once (particles or a factory region overlapping a
        /// surface) or needs more memory than is available.
        #[arg(long)]
        force: bool,
        /// Stream the run live to Foxglove on a WebSocket server (HOST:PORT, default
        /// 127.0.0.1:8765; cargo feature `live`).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
        live: Option<String>,
        /// Continue from a checkpoint of this scenario (written with `output.checkpoint_every`
        /// or on interrupt); writes a new MCAP (default `<name>_from_<t>s.mcap`).
        #[arg(long, value_name = "CHECKPOINT")]
        resume: Option<PathBuf>,
    },
    /// Validate a scenario and print the derived numbers (time step, contact durations).
    Check {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// Override a scenario field (as for `run`).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Do not refuse what would fail at once (particles or a factory region overlapping
        /// a surface) or needs more memory than is available.
        #[arg(long)]
        force: bool,
    },
    /// Run a parameter sweep: the cartesian product of the `--vary` lists, one MCAP per
    /// variant in the output folder, and a table (`sweep.csv`, `sweep.md`, printed) of each
    /// sensor's mean per variant. Run it again after an interrupt: finished variants are
    /// kept.
    Sweep {
        /// The scenario file (RON).
        scenario: PathBuf,
        /// A field and its values: PATH=v1,v2,… in RON (`factories[0].rate=Mass(60.0),Mass(120.0)`;
        /// commas inside brackets stay in a value); repeatable.
        #[arg(long, value_name = "PATH=V1,V2,...", required = true)]
        vary: Vec<sypka::sweep::Vary>,
        /// Override a field in every variant (as for `run`).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Variants run at once (each on cores / N threads).
        #[arg(short, long, default_value_t = 1)]
        jobs: usize,
        /// The span the means are taken over, s: FROM..TO (default: the last half of each run).
        #[arg(long, value_name = "FROM..TO", default_value = "..")]
        window: sypka::record::report::Window,
        /// The output folder (default `<scenario name>_sweep`).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Run variants that would fail at once or need more memory than is available.
        #[arg(long)]
        force: bool,
    },
    /// Verify a run's MCAP (every chunk's CRC and decompression, the summary's counts) and
    /// print what it holds: topics, frames, time span, final stats, sensor totals. Exit 0
    /// when whole, 1 when damaged or cut short (with `--repair`: 0 once the copy is
    /// written), 2 when unreadable or the repair is refused.
    Inspect {
        /// The MCAP file.
        file: PathBuf,
        /// Also write the stats and sensor series as CSV files into this folder.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Write a complete, indexed copy of the verified messages of a damaged or truncated
        /// file to this path (never the file itself; written under a temporary name, then
        /// renamed).
        #[arg(long, value_name = "OUT.mcap")]
        repair: Option<PathBuf>,
    },
    /// Export a run for other tools: ParaView files (`--vtk DIR`: `particles_<k>.vtp` per
    /// frame and `surface_<name>.vtp` per liner map, all in `run.pvd`) or particle-state
    /// CSVs (`--csv DIR`: `particles_<k>.csv` per frame, units in the header).
    Export {
        /// The MCAP file.
        file: PathBuf,
        /// Write VTK XML files (ParaView) into this folder.
        #[arg(long, value_name = "DIR")]
        vtk: Option<PathBuf>,
        /// Write particle-state CSV files into this folder.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Which frames: all, last, or N (every N-th, and the last).
        #[arg(long, default_value = "all", value_name = "all|last|N")]
        frames: sypka::record::export::Frames,
    },
    /// Write a run's report: one self-contained HTML page (the scenario, the mass balance,
    /// every sensor and load over time with its mean, liner maps, snapshots of the flow).
    Report {
        /// The MCAP file.
        file: PathBuf,
        /// The page (default: the MCAP's name with `.html`).
        #[arg(short, long, value_name = "OUT.html")]
        output: Option<PathBuf>,
        /// The span the means are taken over, s: FROM..TO (default: the last half of the run).
        #[arg(long, value_name = "FROM..TO", default_value = "..")]
        window: sypka::record::report::Window,
    },
    /// Time steps on the settled polydisperse bed of the LIGGGHTS throughput anchor; prints JSON.
    Bench {
        /// Particles in the bed (with --shape: clumps).
        #[arg(long, default_value_t = 10_000)]
        particles: usize,
        /// A bed of clumps of this shipped template (assets/templates.ron: grain2, grain4,
        /// lump8) instead of spheres.
        #[arg(long, value_name = "NAME")]
        shape: Option<String>,
        /// Timed steps.
        #[arg(long, default_value_t = 2_000)]
        steps: u64,
        /// Worker threads.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Run even when the bed's estimated memory exceeds what the machine has free.
        #[arg(long)]
        force: bool,
    },
    /// Fill a closed mesh (STL/OBJ) with overlapping spheres for a clump template: prints
    /// how well their union matches the mesh and the template as a scenario's `templates:`
    /// entry (a scenario may also name the mesh: `FromMesh(file: …, spheres: N)`).
    Template {
        /// The closed mesh.
        mesh: PathBuf,
        /// Spheres to fill it with (fewer when no sphere of at least --smallest of the largest adds volume).
        #[arg(long)]
        spheres: usize,
        /// The smallest sphere, as a fraction of the largest inscribed one's radius.
        #[arg(long, default_value_t = sypka::clump::SMALLEST_DEFAULT)]
        smallest: f64,
        /// The template's name in the printed entry.
        #[arg(long, default_value = "rock")]
        name: String,
    },
}
