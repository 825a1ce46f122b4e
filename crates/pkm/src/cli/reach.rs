//! Every field of every question's request, read from its JSON Schema, is reachable from the
//! command line: the flag [`super::flag_of`] names for it is one of the command's own (or a
//! global one). A field added to a request without a flag fails here, as does an exemption
//! left behind for a field that is gone.

use clap::CommandFactory;
use serde_json::Value;

/// Request fields the command line does not take as flags, and why.
const NOT_FLAGS: &[(&str, &str, &str)] = &[
    (
        "reach",
        "prescription.angles_deg",
        "a targets field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.start_deg",
        "a targets field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.return_to_start",
        "a targets field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.shift_mm",
        "a drawer field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.force_N",
        "a drawer field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.ramp_s",
        "a drawer field: refused for a sweep",
    ),
    (
        "reach",
        "prescription.name",
        "the exercises tried are not kept",
    ),
    (
        "reach",
        "prescription.description",
        "the exercises tried are not kept",
    ),
    (
        "*",
        "model.robot",
        "--robot (a preset) or --robot-file (a robot TOML)",
    ),
    (
        "*",
        "exercise.inline",
        "the page's and scripts' inline trajectory; the CLI reads TRAJ as a file",
    ),
    (
        "*",
        "model.label",
        "a layout is named by its preset or file",
    ),
    (
        "report",
        "compare_label",
        "the compared layout is named by --compare's preset or file",
    ),
    (
        "exercise",
        "prescription.kind",
        "the generator's subcommand (knee-extension, drawer, …)",
    ),
    (
        "exercise",
        "prescription.description",
        "a prescription file's own text (pkm exercise run FILE)",
    ),
    (
        "session",
        "traces",
        "--report DIR draws them; the page asks for them",
    ),
    (
        "session",
        "files",
        "the page's folder given inline; the CLI reads DIR",
    ),
    (
        "session",
        "name",
        "names a session given inline by its files",
    ),
    ("patient", "robot", "--robot (a preset) or --robot-file"),
    (
        "optimize",
        "sampling.from_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "optimize",
        "sampling.to_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "study",
        "sampling.from_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "study",
        "sampling.to_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "holes",
        "sampling.from_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "holes",
        "sampling.to_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "plan",
        "sampling.from_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "plan",
        "sampling.to_s",
        "a window is refused: the whole exercise is checked",
    ),
    (
        "*",
        "exercise.prescription",
        "the page's and scripts' prescription given inline; the CLI reads a prescription file as TRAJ",
    ),
];

fn resolve<'a>(root: &'a Value, mut s: &'a Value) -> &'a Value {
    while let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/$defs/");
        match root.get("$defs").and_then(|d| d.get(name)) {
            Some(d) => s = d,
            None => break,
        }
    }
    s
}

/// The request's leaf fields as dotted paths: an object with properties of its own is walked
/// into; a value, a list or a choice of shapes (anyOf/oneOf) is one field.
pub fn leaf_fields(schema: &Value) -> Vec<String> {
    let mut out = Vec::new();
    walk(schema, schema, "", &mut out);
    out
}

fn walk(root: &Value, s: &Value, prefix: &str, out: &mut Vec<String>) {
    let s = resolve(root, s);
    let Some(props) = s.get("properties").and_then(Value::as_object) else {
        return;
    };
    for (name, p) in props {
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let r = resolve(root, p);
        if r.get("properties").is_some() && r.get("anyOf").is_none() && r.get("oneOf").is_none() {
            walk(root, r, &path, out);
        } else {
            out.push(path);
        }
    }
}

/// The commands a question is asked with: its own, or (exercise) the generators'.
fn commands_of(root: &clap::Command, question: &str) -> Vec<clap::Command> {
    // A question is a command, or a subcommand of one (`pkm exercise reach`).
    let c = root
        .find_subcommand(question)
        .or_else(|| {
            root.get_subcommands()
                .find_map(|s| s.find_subcommand(question))
        })
        .unwrap_or_else(|| panic!("no command for the question {question}"))
        .clone();
    if c.get_subcommands().next().is_some() {
        c.get_subcommands()
            .filter(|s| s.get_name() != "help")
            .cloned()
            .collect()
    } else {
        vec![c]
    }
}

fn names_of(cmd: &clap::Command) -> Vec<String> {
    names_of_args(cmd.get_arguments())
}

fn names_of_args<'a>(args: impl Iterator<Item = &'a clap::Arg>) -> Vec<String> {
    args.flat_map(|a| {
        let mut v = Vec::new();
        if let Some(l) = a.get_long() {
            v.push(format!("--{l}"));
        }
        if a.is_positional() {
            // A positional is matched by the field it fills (its id), whatever its display.
            v.push(format!("id:{}", a.get_id()));
            for n in a.get_value_names().unwrap_or_default() {
                v.push(n.to_string());
                v.push(format!("{n}..."));
            }
        }
        v
    })
    .collect()
}

/// The layout flags are on the commands that read a layout and on no other.
#[test]
fn layout_flags_are_only_on_the_commands_that_read_a_layout() {
    let mut root = super::Cli::command();
    root.build();
    let layout = [
        "--geometry",
        "--geometry-file",
        "--geometry-values",
        "--set",
    ];
    let has = |c: &clap::Command| {
        let names = names_of(c);
        let n = layout
            .iter()
            .filter(|f| names.contains(&f.to_string()))
            .count();
        assert!(
            n == 0 || n == 4,
            "{}: {n} of the 4 layout flags",
            c.get_name()
        );
        n == 4
    };
    let mut reading = Vec::new();
    let mut not = Vec::new();
    for c in root.get_subcommands() {
        let leaves: Vec<&clap::Command> = if c.get_subcommands().next().is_some() {
            c.get_subcommands()
                .filter(|s| s.get_name() != "help")
                .collect()
        } else {
            vec![c]
        };
        for leaf in leaves {
            let name = if std::ptr::eq(leaf, c) {
                c.get_name().to_string()
            } else {
                format!("{} {}", c.get_name(), leaf.get_name())
            };
            if has(leaf) {
                reading.push(name)
            } else {
                not.push(name)
            }
        }
    }
    for c in [
        "check", "certify", "track", "optimize", "export", "pose", "fk", "ik", "plot",
    ] {
        assert!(
            reading.contains(&c.to_string()),
            "{c} lacks the layout flags"
        );
    }
    for c in [
        "holes",
        "plan",
        "study",
        "serve",
        "schema",
        "robot show",
        "robot import",
        "geometry list",
        "traj list",
        "exercise patient",
    ] {
        assert!(
            not.contains(&c.to_string()),
            "{c} has layout flags it does not read"
        );
    }
    // Before a command's name they are accepted for scripts (`pkm --geometry cf0 check …`).
    assert!(has(&root));
}

#[test]
fn every_request_field_is_reachable_from_the_command_line() {
    let mut root = super::Cli::command();
    root.build();
    // Only the options every command takes: the layout given before a command's name counts for
    // the commands that take it after their name too, so those must.
    let global = names_of_args(root.get_arguments().filter(|a| a.is_global_set()));
    let own_layouts: Vec<&str> = pkm_report::questions::ALL_QUESTIONS
        .iter()
        .filter(|q| q.own_layouts())
        .map(|q| q.name())
        .collect();
    let doc = pkm_report::questions::schema_document();
    let mut missing = Vec::new();
    let mut exempt_used = vec![false; NOT_FLAGS.len()];
    let mut checked = 0;
    for (question, entry) in doc.as_object().unwrap() {
        let fields = leaf_fields(&entry["request"]);
        assert!(!fields.is_empty(), "{question}: no fields in its schema");
        let mut names = global.clone();
        for c in commands_of(&root, question) {
            names.extend(names_of(&c));
        }
        for f in fields {
            // A search over its own layouts refuses a layout: its command has no layout flags.
            if own_layouts.contains(&question.as_str())
                && [
                    "model.geometry",
                    "model.geometry_file",
                    "model.geometry_values",
                    "model.set",
                ]
                .contains(&f.as_str())
            {
                continue;
            }
            if let Some(k) = NOT_FLAGS
                .iter()
                .position(|(q, field, _)| (*q == "*" || q == question) && *field == f)
            {
                exempt_used[k] = true;
                continue;
            }
            checked += 1;
            let flag = super::flag_of(&f);
            let positional = format!("id:{}", f.rsplit('.').next().unwrap_or(&f));
            if !flag.split('/').any(|one| names.contains(&one.to_string()))
                && !names.contains(&positional)
            {
                missing.push(format!("{question}: {f} (looked for {flag})"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "request fields without a flag:\n{}",
        missing.join("\n")
    );
    for (k, used) in exempt_used.iter().enumerate() {
        assert!(
            used,
            "the exemption {:?} names no field any more",
            NOT_FLAGS[k]
        );
    }
    assert!(checked > 150, "only {checked} fields checked");
}

/// Imports run one way: a command file uses the shared arguments (`args`), the progress
/// indicator and the core, never the dispatcher (`cli/mod.rs`) or another command file.
#[test]
fn command_files_import_neither_the_dispatcher_nor_each_other() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.ends_with("_cmds.rs") || name == "args.rs" || name == "progress.rs") {
            continue;
        }
        files += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        for (k, line) in text.lines().enumerate() {
            let mut rest = line;
            while let Some(i) = rest.find("super::") {
                let after = &rest[i + "super::".len()..];
                let allowed = name != "args.rs"
                    && (after.starts_with("args") || after.starts_with("progress"))
                    || (name == "progress.rs" && after.starts_with("log_line"));
                assert!(
                    allowed,
                    "{name}:{}: `{}` reaches up or across",
                    k + 1,
                    line.trim()
                );
                rest = after;
            }
            assert!(
                !line.contains("crate::cli::") || line.contains("crate::cli::args::"),
                "{name}:{}: `{}`",
                k + 1,
                line.trim()
            );
        }
    }
    assert!(files >= 10, "only {files} files read");
}
