fn main() {
    std::process::exit(monitor::cli::main_from_args(std::env::args_os().skip(1)));
}
