//! The README's layout lists every top-level file and folder of the
//! repository (as git tracks them), so a newcomer's map stays complete.
use std::collections::BTreeSet;
use std::process::Command;

#[test]
fn readme_layout_lists_every_top_level_entry() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let section = readme
        .split("## Layout")
        .nth(1)
        .expect("README has a ## Layout section");
    let block = section
        .split("```")
        .nth(1)
        .expect("the layout is a code block");
    // Each line starts with one or more paths ("src/cli, src/bin  ...").
    let listed: BTreeSet<String> = block
        .lines()
        .filter(|l| !l.starts_with(' ') && !l.trim().is_empty())
        .flat_map(|l| {
            let paths = l.split("  ").next().unwrap_or("");
            paths
                .split(", ")
                .map(|p| p.trim().split('/').next().unwrap_or("").to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    let out = Command::new("git")
        .args(["ls-files"])
        .current_dir(root)
        .output()
        .expect("git is needed to list the tracked files");
    assert!(out.status.success(), "git ls-files failed");
    let tracked: BTreeSet<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|p| p.split('/').next().map(str::to_string))
        .collect();
    let missing: Vec<&String> = tracked.difference(&listed).collect();
    assert!(
        missing.is_empty(),
        "README layout does not list: {missing:?}"
    );
}
