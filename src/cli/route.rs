//! `hybridmap route`: routes through a map directory, one query or a file of them.

use anyhow::{Context, Result, bail};
use hybridmap::route_map::{Grid, load_route_map, route_json};
use hybridmap_formats::write_bytes_atomically;
use hybridmap_geometry::Point2;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `hybridmap route`.
#[derive(clap::Args)]
pub struct Args {
    /// What `hybridmap map` wrote.
    #[arg(value_name = "MAP_DIR")]
    pub map_dir: PathBuf,
    /// The start, `x,y` in the map frame, metres.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y",
        required_unless_present = "queries"
    )]
    pub from: Option<Vec<f64>>,
    /// The goal, `x,y` in the map frame, metres.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y",
        conflicts_with = "to_room"
    )]
    pub to: Option<Vec<f64>>,
    /// The goal: a room of the map, by id (its place nearest to its centroid).
    #[arg(long, value_name = "ID")]
    pub to_room: Option<u32>,
    /// The robot's radius, metres.
    #[arg(long, default_value_t = hybridmap_nav::DEFAULT_RADIUS_M, value_name = "M")]
    pub radius: f64,
    /// The clearance kept beyond the radius, metres, for the map's own error (its poses and
    /// 3D footprints are off by a few centimetres).
    #[arg(long, default_value_t = hybridmap_nav::DEFAULT_MARGIN_M, value_name = "M")]
    pub margin: f64,
    /// The grid to plan on: the hybrid grid, or the planar SLAM grid alone.
    #[arg(long, value_enum, default_value = "hybrid")]
    pub map: Grid,
    /// Queries, one per line: `x0 y0 x1 y1` (blank lines and lines from `#` are skipped);
    /// the routes go to `--out` as JSON Lines, one object per query (`{"error": ...}` for one
    /// with no route).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["from", "to", "to_room"])]
    pub queries: Option<PathBuf>,
    /// Where to write the route (JSON) or the routes (JSON Lines); standard output if not
    /// given.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

fn point(v: &[f64], what: &str) -> Result<Point2> {
    match v {
        [x, y] if x.is_finite() && y.is_finite() => Ok(Point2::new(*x, *y)),
        _ => bail!("--{what} takes two finite numbers, x,y, not {v:?}"),
    }
}

/// The queries of a file, each `(from, to)`; an error names the line.
fn read_queries(path: &std::path::Path) -> Result<Vec<(Point2, Point2)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let v: Result<Vec<f64>, _> = line.split_whitespace().map(str::parse::<f64>).collect();
        match v.as_deref() {
            Ok([x0, y0, x1, y1]) if [x0, y0, x1, y1].iter().all(|v| v.is_finite()) => {
                out.push((Point2::new(*x0, *y0), Point2::new(*x1, *y1)));
            }
            _ => bail!(
                "{}:{}: a query is four numbers, `x0 y0 x1 y1`, not {line:?}",
                path.display(),
                n + 1
            ),
        }
    }
    Ok(out)
}

/// Runs `hybridmap route`.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let mut routes = load_route_map(&args.map_dir, args.map, args.radius, args.margin)?;
    let prepare_ms = started.elapsed().as_secs_f64() * 1000.0;
    if let Some(file) = &args.queries {
        let queries = read_queries(file)?;
        let mut lines = String::new();
        let (mut found, mut times) = (0, Vec::new());
        for (from, to) in queries {
            let t = Instant::now();
            let result = routes.route(from, to);
            let ms = t.elapsed().as_secs_f64() * 1000.0;
            times.push(ms);
            let value = match result {
                Ok(route) => {
                    found += 1;
                    route_json(from, to, &route, ms)
                }
                Err(e) => serde_json::json!({
                    "from": [from.x, from.y], "to": [to.x, to.y], "error": e.to_string(), "time_ms": ms,
                }),
            };
            writeln!(lines, "{value}")?;
        }
        write_out(args, &lines)?;
        times.sort_by(f64::total_cmp);
        let median = times.get(times.len() / 2).copied().unwrap_or(0.0);
        eprintln!(
            "routes       {found} of {} found; {median:.3} ms median per query, {prepare_ms:.0} ms to prepare the map",
            times.len()
        );
        return Ok(());
    }
    let from = point(args.from.as_deref().unwrap_or(&[]), "from")?;
    let to = match (&args.to, args.to_room) {
        (Some(v), None) => point(v, "to")?,
        (None, Some(id)) => routes.room_goal(id)?,
        _ => bail!("give the goal as --to X,Y or --to-room ID"),
    };
    let t = Instant::now();
    let route = routes.route(from, to)?;
    let ms = t.elapsed().as_secs_f64() * 1000.0;
    write_out(args, &format!("{:#}\n", route_json(from, to, &route, ms)))?;
    eprintln!(
        "route        {:.2} m through rooms {:?} and doors {:?}, planned in {ms:.2} ms ({prepare_ms:.0} ms to prepare the map)",
        route.length_m, route.rooms, route.doors
    );
    Ok(())
}

/// Writes the output to `--out` (atomically) or to standard output.
fn write_out(args: &Args, text: &str) -> Result<()> {
    match &args.out {
        Some(path) => Ok(write_bytes_atomically(path, text.as_bytes())?),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
