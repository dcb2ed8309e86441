//! `hybridmap rooms`: room segmentation of an occupancy map into the topological graph.

use anyhow::Result;
use hybridmap::topology_out::{
    ROOMS_PREVIEW, read_input_map, rooms_png, rooms_preview_png, topology_json, write_text,
};
use hybridmap_formats::out_dir::{check_replaceable, write_whole};
use hybridmap_formats::write_bytes_atomically;
use hybridmap_pipeline::occupancy::free_space_of;
use hybridmap_render::{map_image, topology_svg_over};
use hybridmap_topology::graph::{TopologyConfig, graph_of};
use hybridmap_topology::room_segmentation::segment_rooms;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `hybridmap rooms`.
#[derive(clap::Args)]
pub struct Args {
    /// The map: a map_server YAML (with its PGM/PNG), or a floor-plan image (0 = occupied,
    /// at least 250 = free, anything else unknown).
    #[arg(value_name = "MAP")]
    pub map: PathBuf,
    /// Output folder: rooms.png (16-bit room ids), rooms_preview.png (in colour),
    /// topology.json, topology.svg.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Cell size of an image map, metres; a YAML's own resolution unless given [default: 0.05].
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// Segmentation settings (TOML with the fields of `hybridmap_topology::graph::TopologyConfig`).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Replace the output folder if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Runs `hybridmap rooms`.
pub fn run(args: &Args) -> Result<()> {
    let cfg: TopologyConfig = super::read_config(args.config.as_deref())?;
    check_replaceable(&args.out, args.force)?;
    let started = Instant::now();
    let map = read_input_map(&args.map, args.resolution)?;
    let read_s = started.elapsed().as_secs_f64();
    let space = free_space_of(&map);
    if space.free_count() == 0 {
        anyhow::bail!(
            "{}: the map has no free cell (free: occupancy below 20 %, or image pixels of at least 250)",
            args.map.display()
        );
    }
    // The map's image for the SVG beside the segmentation, and the label image beside the
    // room shapes: both leave a core idle often.
    let (segmentation, image) = rayon::join(
        || segment_rooms(&space, &cfg.segmentation),
        || map_image(&map),
    );
    let rooms_path = args.out.join("rooms.png");
    let (topo, png) = rayon::join(
        || graph_of(&space, &segmentation, &cfg.shape),
        || {
            let preview = args.out.join(ROOMS_PREVIEW);
            rooms_png(&rooms_path, &segmentation)
                .and_then(|png| Ok((png, rooms_preview_png(&preview, &segmentation)?)))
        },
    );
    let seconds = started.elapsed().as_secs_f64();

    // Everything that can fail before the first file is written; the folder is written whole.
    // (The two texts and then the three files are made side by side.)
    let (json, svg) = rayon::join(
        || serde_json::to_string_pretty(&topology_json(&map, &topo, None)),
        || topology_svg_over(&map, &image?, &topo),
    );
    let (json, svg) = (json? + "\n", svg?);
    let (png, preview) = png?;
    write_whole(&args.out, args.force, |dir| -> Result<()> {
        let (png, (json, svg)) = rayon::join(
            || {
                write_bytes_atomically(&dir.join("rooms.png"), &png)?;
                write_bytes_atomically(&dir.join(ROOMS_PREVIEW), &preview)
            },
            || {
                rayon::join(
                    || write_text(&dir.join("topology.json"), &json),
                    || write_text(&dir.join("topology.svg"), &svg),
                )
            },
        );
        png?;
        json?;
        svg?;
        Ok(())
    })?;
    println!(
        "map          {} x {} cells of {} m",
        map.width, map.height, map.resolution_m
    );
    println!("rooms        {}", topo.rooms.len());
    println!("doors        {}", topo.doors.len());
    println!(
        "time         {:.1} ms: read {:.1} ms, segment {:.1} ms",
        seconds * 1e3,
        read_s * 1e3,
        (seconds - read_s) * 1e3
    );
    println!("wrote        {}", args.out.display());
    Ok(())
}
