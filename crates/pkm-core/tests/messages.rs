//! The library's messages are read from the command line, from Python and from a server alike:
//! none may name a command-line flag or command. (Flags belong to the front ends, which map a
//! request's field to their own name: `--stroke-margin-mm` at the shell, `margins=` in Python.)

use std::path::Path;

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_message_of_the_library_names_a_flag_or_a_command() {
    let mut files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    assert!(files.len() > 50, "the sources were found");
    let commands = [
        "check", "certify", "optimize", "study", "holes", "plan", "track", "pose", "fk", "ik",
        "export", "report", "plot",
    ];
    let mut found = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            let flag = code
                .match_indices("--")
                .any(|(i, _)| code[i + 2..].starts_with(|c: char| c.is_ascii_lowercase()));
            let command = commands
                .iter()
                .any(|c| code.contains(&format!("pkm {c}")) || code.contains(&format!("`{c} --")));
            if flag || command {
                found.push(format!("{}:{}: {}", file.display(), n + 1, code));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}
