fn main() {
    // OS strings: a path argument that is not UTF-8 is a path like any other (no panic).
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    std::process::exit(psc::internals::cli::main_with_args(&args));
}
