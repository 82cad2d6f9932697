//! The arm drawn: `monitor plot` of a short lockstep recording writes the filmstrip PNG
//! and the animated GIF, for both robots; the PNG decodes at its size and shows the arm
//! (dark link pixels), the GIF has several frames and the arm moves between them.

mod common;
use common::*;
use std::path::Path;
use std::time::Duration;

fn record_and_plot(tag: &str, scenario: Option<&str>) -> std::path::PathBuf {
    let s = session(tag);
    let dir = tmpdir(tag);
    let rec = dir.join("run.mcap");
    let rec_s = rec.display().to_string();
    let mut args = vec!["run", "--lockstep", "--headless", "--duration", "1"];
    args.extend(["--session", &s, "--record", &rec_s]);
    let scen;
    if let Some(sc) = scenario {
        scen = root().join(sc).display().to_string();
        args.push(&scen);
    }
    let out = run(&args, Duration::from_secs(120));
    assert!(out.status.success(), "{}", describe(&out));
    remove_session_files(&s);
    let figs = dir.join("figs");
    let figs_s = figs.display().to_string();
    let out = run(
        &["monitor", "plot", &rec_s, "--out", &figs_s],
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("arm_filmstrip.png"), "{err}");
    assert!(err.contains("arm.gif"), "{err}");
    dir
}

fn check_filmstrip(p: &Path) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1024, 640));
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    // The most recent pose is drawn in full colour: dark grey links (40, 40, 40).
    let dark = px
        .chunks_exact(ch)
        .filter(|c| c[..3].iter().all(|&v| (30..=50).contains(&v)))
        .count();
    assert!(dark > 200, "only {dark} link pixels in {}", p.display());
}

fn check_gif(p: &Path) {
    let bytes = std::fs::read(p).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert!(bytes.len() < 2_000_000, "{} bytes", bytes.len());
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(&bytes[..]).unwrap();
    let (w, h) = (d.width(), d.height());
    assert_eq!((w, h), (480, 360));
    let mut frames: Vec<Vec<u8>> = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (w, h));
        frames.push(f.buffer.to_vec());
    }
    assert!(frames.len() > 1, "{} frames", frames.len());
    assert!(frames.len() <= 60, "{} frames", frames.len());
    for (k, pair) in frames.windows(2).enumerate() {
        assert_ne!(pair[0], pair[1], "frames {k} and {} are identical", k + 1);
    }
}

#[test]
fn plot_draws_the_planar_arm() {
    let dir = record_and_plot("armp", None);
    check_filmstrip(&dir.join("figs/arm_filmstrip.png"));
    check_gif(&dir.join("figs/arm.gif"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plot_draws_the_quanser_arm() {
    let dir = record_and_plot("armq", Some("scenarios/quanser-fl-pd.toml"));
    check_filmstrip(&dir.join("figs/arm_filmstrip.png"));
    check_gif(&dir.join("figs/arm.gif"));
    let _ = std::fs::remove_dir_all(&dir);
}
