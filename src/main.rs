//! The `hybridmap` command: one binary, one subcommand per stage of the pipeline.

mod cli;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// The pipeline allocates and frees many large buffers per stage; mimalloc keeps them in
/// the process instead of returning every one to the kernel, which glibc does for blocks
/// above its mmap threshold (each then costs page faults when touched again). Its v2 line
/// (see `Cargo.toml`) reuses freed blocks more tightly than v3: one cloud's `planes` peaks
/// at 51 MB instead of 80, and every new page is one the kernel has to zero.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in the `mi_option_e` of mimalloc (the same in v2 and v3); the
/// constants of `libmimalloc-sys` do not name it.
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Keeps freed memory in the process for its whole life. By default mimalloc returns it
/// to the kernel 10 ms after it was freed, and each stage then takes fresh, zeroed pages
/// from the kernel for the buffers the stage before just freed: a third of the time of
/// `hybridmap planes` on one cloud was the kernel's. The commands are short-lived and
/// their peak memory is the same either way.
#[allow(unsafe_code)]
fn keep_freed_memory() {
    // SAFETY: sets one of mimalloc's integer options; no pointer is passed, and the option
    // only decides when unused pages are given back.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) };
}

/// Reliable 2D maps of indoor buildings from planar and 3D laser features.
#[derive(Parser)]
#[command(name = "hybridmap", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate the robot touring a world; writes a run directory (CARMEN log, 3D sweeps, truth).
    Simulate(cli::simulate::Args),
    /// Grid SLAM over a CARMEN log: occupancy map (map_server PGM + YAML, PNG) and trajectory (TUM).
    Slam(cli::slam::Args),
    /// Evaluate results against ground truth.
    Eval(cli::eval::Args),
    /// 3D features: planes from the rotating scanner, classified (floor, ceiling, walls, tables), and the room outline.
    Planes(cli::planes::Args),
    /// Topological map: rooms and doors of an occupancy map or floor plan (rooms.png, topology.json, topology.svg).
    Rooms(cli::rooms::Args),
    /// The whole pipeline on a recorded run: grid SLAM, planes per stop, 3D walls, hybrid grid, rooms and doors, report.html.
    Map(cli::map::Args),
    /// Route a robot through a map that `map` wrote: room to room on the graph, within rooms on the grid.
    Route(cli::route::Args),
    /// Run the pipeline on the embedded office and print a summary.
    Demo(cli::demo::Args),
}

fn main() -> ExitCode {
    keep_freed_memory();
    // The main thread is one of rayon's workers, so that the sequential steps and the
    // parallel ones share their threads' memory: every thread holds its own pages of the
    // allocator's, and each new page is one the kernel has to zero (one cloud's `planes`
    // peaks at 36 MB instead of 47, and takes 9 % less time). The other worker starts now,
    // while the arguments are parsed and the input read, so the first parallel step finds
    // it running. Building the pool fails only if it was built before; the default one
    // then serves.
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
    let matches = cli::accepting_negative_numbers(Cli::command()).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let result = match cli.command {
        Command::Simulate(args) => cli::simulate::run(&args),
        Command::Slam(args) => cli::slam::run(&args),
        Command::Eval(args) => cli::eval::run(&args),
        Command::Planes(args) => cli::planes::run(&args),
        Command::Rooms(args) => cli::rooms::run(&args),
        Command::Map(args) => cli::map::run(&args),
        Command::Route(args) => cli::route::run(&args),
        Command::Demo(args) => cli::demo::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
