fn main() -> std::process::ExitCode {
    uframe::cli::main()
}
