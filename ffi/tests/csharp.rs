//! The C# wrapper (`dotnet-shim/MicroTexture.Native`) declares its own copies of the header's
//! enums (`Status` of `mt_status`, `Solver` of `mt_solver`, …); nothing generates them, so this
//! test fails, naming each difference, when a copy's names or values drift from
//! `include/microtexture.h` (kept equal to the source by `tests/header.rs`).

use std::collections::BTreeMap;
use std::path::Path;

/// Each C# enum of `MicroTexture.Native` and the C enum it mirrors.
const MIRRORS: &[(&str, &str)] = &[
    ("Status", "mt_status"),
    ("Solver", "mt_solver"),
    ("Integration", "mt_integration"),
    ("CaptureEncoding", "mt_encoding"),
    ("NormalConvention", "mt_normal_convention"),
    ("TextureMap", "mt_map"),
];

/// The enums defined in `source` (C `enum NAME {`, C# `enum NAME : uint {`), each with its
/// `MEMBER = VALUE` members, whatever the layout. Comments and preprocessor lines are ignored; a
/// member without an explicit decimal value panics rather than being skipped.
fn enums(source: &str) -> BTreeMap<String, Vec<(String, u32)>> {
    let code: String = source
        .lines()
        .filter(|line| !line.trim_start().starts_with('#'))
        .map(|line| line.split("//").next().unwrap_or_default())
        .collect::<Vec<_>>()
        .join("\n");
    let spaced: String = code
        .chars()
        .flat_map(|c| match c {
            '{' | '}' | ',' | ';' | ':' | '=' => vec![' ', c, ' '],
            _ => vec![c],
        })
        .collect();
    let tokens: Vec<&str> = spaced.split_whitespace().collect();
    let mut found = BTreeMap::new();
    let mut rest = tokens.as_slice();
    while let Some(at) = rest.iter().position(|&token| token == "enum") {
        rest = &rest[at + 1..];
        let (name, after) = match rest {
            [name, ":", _, after @ ..] | [name, after @ ..] => (*name, after),
            [] => break,
        };
        // Anything else is a use (`typedef enum mt_status mt_status;`), not a definition.
        let ["{", body @ ..] = after else { continue };
        let end = body
            .iter()
            .position(|&token| token == "}")
            .expect("a closing brace");
        let members = body[..end]
            .split(|&token| token == ",")
            .filter(|member| !member.is_empty())
            .map(|member| match member {
                [member, "=", value] => match value.parse() {
                    Ok(value) => (member.to_string(), value),
                    Err(_) => panic!("enum {name}: {member} = {value} is not a decimal u32"),
                },
                _ => panic!("enum {name}: cannot read the member `{}`", member.join(" ")),
            })
            .collect();
        found.insert(name.to_owned(), members);
        rest = &body[end..];
    }
    found
}

/// The differences between the C# enum `csharp` and the C enum `c`. Names are compared
/// without case and underscores, because C# writes some words apart that C runs together
/// (`OpenGl` for `MT_NORMAL_CONVENTION_OPENGL`).
fn differences(csharp: (&str, &[(String, u32)]), c: (&str, &[(String, u32)])) -> Vec<String> {
    let (cs_enum, cs_members) = csharp;
    let (c_enum, c_members) = c;
    let prefix = format!("{}_", c_enum.to_uppercase());
    let key = |name: &str| name.replace('_', "").to_uppercase();
    let in_c: BTreeMap<String, (&str, u32)> = c_members
        .iter()
        .map(|(name, value)| {
            let variant = name.strip_prefix(&prefix).expect("prefixed with the enum");
            (key(variant), (name.as_str(), *value))
        })
        .collect();
    let in_cs: BTreeMap<String, (&str, u32)> = cs_members
        .iter()
        .map(|(name, value)| (key(name), (name.as_str(), *value)))
        .collect();
    let mut found = Vec::new();
    for (k, &(name, value)) in &in_cs {
        match in_c.get(k) {
            None => found.push(format!(
                "C# {cs_enum}.{name} = {value}: the header has no {prefix}* of that name"
            )),
            Some(&(c_name, c_value)) if c_value != value => found.push(format!(
                "C# {cs_enum}.{name} = {value}, but the header has {c_name} = {c_value}"
            )),
            Some(_) => {}
        }
    }
    for (k, &(c_name, c_value)) in &in_c {
        if !in_cs.contains_key(k) {
            found.push(format!(
                "the header's {c_name} = {c_value} is missing from C# {cs_enum}"
            ));
        }
    }
    found
}

#[test]
fn csharp_enums_match_the_header() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let header = enums(
        &std::fs::read_to_string(root.join("include/microtexture.h"))
            .expect("include/microtexture.h"),
    );
    let native = root.join("dotnet-shim/MicroTexture.Native");
    let mut csharp = BTreeMap::new();
    for entry in std::fs::read_dir(&native).expect("dotnet-shim/MicroTexture.Native") {
        let path = entry.expect("directory entry").path();
        if path.extension().is_some_and(|ext| ext == "cs") {
            csharp.extend(enums(&std::fs::read_to_string(&path).expect("C# source")));
        }
    }
    let mut problems = Vec::new();
    for (cs_enum, cs_members) in &csharp {
        match MIRRORS.iter().find(|(name, _)| name == cs_enum) {
            None => problems.push(format!(
                "C# enum {cs_enum} is not in MIRRORS of ffi/tests/csharp.rs: name the C enum it mirrors"
            )),
            Some((_, c_enum)) => match header.get(*c_enum) {
                None => problems.push(format!(
                    "C# enum {cs_enum} mirrors {c_enum}, which the header does not declare"
                )),
                Some(c_members) => {
                    problems.extend(differences((cs_enum, cs_members), (c_enum, c_members)))
                }
            },
        }
    }
    for (cs_enum, _) in MIRRORS {
        if !csharp.contains_key(*cs_enum) {
            problems.push(format!(
                "C# enum {cs_enum} is not declared in {}",
                native.display()
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "the C# enums differ from include/microtexture.h:\n{}",
        problems.join("\n")
    );
}
