fn main() {
    std::process::exit(controller::cli::main_from_args(std::env::args_os().skip(1)));
}
