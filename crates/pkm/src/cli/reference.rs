//! `docs/reference/cli.md`, generated from the command line's own definition: every command's
//! `--help`, so the reference cannot drift from the options. A test compares the file with what
//! the definition gives; `PKM_WRITE_CLI_REFERENCE=1 cargo test -p pkm cli_reference` rewrites it.

use clap::CommandFactory;

/// The reference's Markdown: an index, then each command's long help, depth first.
pub fn markdown() -> String {
    let mut root = super::Cli::command().term_width(100);
    root.build();
    let mut out = String::from(
        "# `pkm` command-line reference\n\nGenerated from the command line's definition \
         (`crates/pkm/src/cli/reference.rs`): each command's `--help`. The task-oriented guide is \
         [GUIDE.md](../../GUIDE.md).\n\n",
    );
    let mut sections = Vec::new();
    walk(&root, "pkm", &mut sections);
    for (path, _) in &sections {
        let anchor = path.replace(' ', "-");
        out.push_str(&format!("- [`{path}`](#{anchor})\n"));
    }
    for (path, help) in sections {
        out.push_str(&format!(
            "\n## {path}\n\n```text\n{}\n```\n",
            help.trim_end()
        ));
    }
    out
}

fn walk(cmd: &clap::Command, path: &str, out: &mut Vec<(String, String)>) {
    let help = cmd.clone().render_long_help().to_string();
    out.push((path.to_string(), help));
    for sub in cmd.get_subcommands() {
        if sub.get_name() == "help" || sub.is_hide_set() {
            continue;
        }
        walk(sub, &format!("{path} {}", sub.get_name()), out);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn cli_reference_is_generated_from_the_definition() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reference/cli.md");
        let want = super::markdown();
        if std::env::var_os("PKM_WRITE_CLI_REFERENCE").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "docs/reference/cli.md differs from the command line's definition: run \
             `PKM_WRITE_CLI_REFERENCE=1 cargo test -p pkm cli_reference` and commit it"
        );
        // Every option of every command is in it.
        for flag in [
            "--geometry",
            "--controller-config",
            "--newton-per-volt",
            "--correlated-rows",
            "--print-request",
        ] {
            assert!(want.contains(flag), "{flag}");
        }
    }
}
