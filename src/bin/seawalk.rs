//! The `seawalk` command line: see `seawalk --help`.
use clap::Parser;

// Counts heap allocations so `seawalk bench control` can report them per tick.
#[global_allocator]
static ALLOC: seawalk::bench::alloc_counter::CountingAlloc =
    seawalk::bench::alloc_counter::CountingAlloc;

fn main() {
    // `seawalk ... | head`: a closed stdout ends the process quietly, as for
    // any Unix tool, instead of a "Broken pipe" panic from println!.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = seawalk::cli::Cli::parse();
    if let Err(e) = seawalk::cli::run(cli) {
        // One clear line; exit 2 for bad input, 1 for a run that did not
        // succeed (`seawalk --help` lists the codes). Never a panic.
        eprintln!("error: {e}");
        std::process::exit(seawalk::cli::exit_code_of(&e));
    }
}
