//! `bridge-skeleton [--session S] [--joints N] [--cycles N]`: play hilo's plant with
//! n double integrators against whatever controller joins the session (for example
//! `hilo controller --session S`), then print what happened to the cycles.

use hilo_bridge_skeleton::{run, Options};

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| format!("{flag}: missing value"))
                .cloned()
        };
        match flag.as_str() {
            "--session" => o.session = value()?,
            "--joints" => o.joints = value()?.parse().map_err(|e| format!("--joints: {e}"))?,
            "--cycles" => o.cycles = value()?.parse().map_err(|e| format!("--cycles: {e}"))?,
            other => {
                return Err(format!(
                    "{other}: unknown option (--session, --joints, --cycles)"
                ))
            }
        }
    }
    Ok(o)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opt = match parse(&args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("bridge-skeleton: {e}");
            std::process::exit(2);
        }
    };
    match run(&opt) {
        Ok(r) => println!(
            "{{\"cycles\":{},\"answered\":{},\"lost\":{},\"repeats\":{},\"stale\":{},\"duplicate\":{},\"rejected\":{}}}",
            r.cycles, r.answered, r.lost, r.repeats, r.stale, r.duplicate, r.rejected
        ),
        Err(e) => {
            eprintln!("bridge-skeleton: {e}");
            std::process::exit(1);
        }
    }
}
