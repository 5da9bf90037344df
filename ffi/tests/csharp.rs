//! The C# wrapper (`dotnet-shim/MicroTexture.Native`) declares its own copies of the header's
//! enums (`Status` of `mt_status`, `Integration` of `mt_integration`, …) and structs (`NativeScanOptions`
//! of `mt_scan_options`, …); nothing generates them, so these tests fail, naming each
//! difference, when a copy's names, values, fields or field types drift from
//! `include/microtexture.h` (kept equal to the source by `tests/header.rs`). The field types
//! must be the C types' blittable equivalents, so .NET Framework passes the structs unconverted.

use std::collections::BTreeMap;
use std::path::Path;

/// Each C# enum of `MicroTexture.Native` and the C enum it mirrors.
const MIRRORS: &[(&str, &str)] = &[
    ("Status", "mt_status"),
    ("Integration", "mt_integration"),
    ("CaptureEncoding", "mt_encoding"),
    ("NormalConvention", "mt_normal_convention"),
    ("TextureMap", "mt_map"),
    ("ReflectanceMap", "mt_reflectance_map"),
    ("SurfaceForm", "mt_form"),
    ("GrowMethod", "mt_grow_method"),
    ("BlendMethod", "mt_blend_method"),
    ("DisplaceMapping", "mt_mapping"),
    ("DisplaceAxis", "mt_axis"),
    ("LibraryFormat", "mt_library_format"),
];

/// Each C# struct of `MicroTexture.Native` (`UnsafeNativeMethods.cs`) and the C struct it mirrors.
const STRUCT_MIRRORS: &[(&str, &str)] = &[
    ("NativeReconstructOptions", "mt_reconstruct_options"),
    ("NativeSolverInfo", "mt_solver_info"),
    ("NativeScanOptions", "mt_scan_options"),
    ("NativeMeshOptions", "mt_mesh_options"),
    ("NativeExportOptions", "mt_export_options"),
    ("NativeDeviceDescription", "mt_device_description"),
    ("NativeCaptureInfo", "mt_capture_info"),
    ("NativeReconstructionInfo", "mt_reconstruction_info"),
    ("NativeTextureInfo", "mt_texture_info"),
    ("NativeReflectanceInfo", "mt_reflectance_info"),
    ("NativeTileOptions", "mt_tile_options"),
    ("NativeTilePeriods", "mt_tile_periods"),
    ("NativeGrowOptions", "mt_grow_options"),
    ("NativeAttractor", "mt_attractor"),
    ("NativeBlendOptions", "mt_blend_options"),
    ("NativeMatchTargets", "mt_match_targets"),
    ("NativePrintOptions", "mt_print_options"),
    ("NativeSolidInfo", "mt_solid_info"),
    ("NativeDesign", "mt_design"),
    ("NativeDisplaceOptions", "mt_displace_options"),
    ("NativeDisplaceReport", "mt_displace_report"),
    ("NativeRenderMapping", "mt_render_mapping"),
    ("NativeMeshInfo", "mt_mesh_info"),
    ("NativeTextureStatistics", "mt_texture_statistics"),
    ("NativeAnalysisOptions", "mt_analysis_options"),
    ("NativeAnalysisExportOptions", "mt_analysis_export_options"),
    ("NativeAnalysis", "mt_analysis"),
    ("NativeLibraryEntry", "mt_library_entry"),
    ("NativeLibraryAdded", "mt_library_added"),
    ("NativeLibraryRecord", "mt_library_record"),
    ("NativeLibraryMatch", "mt_library_match"),
    ("NativeSearchOptions", "mt_search_options"),
];

/// `source` without comments, and without preprocessor lines.
fn code(source: &str) -> String {
    source
        .lines()
        .filter(|line| !line.trim_start().starts_with('#'))
        .map(|line| line.split("//").next().unwrap_or_default())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The enums defined in `source` (C `enum NAME {`, C# `enum NAME : uint {`), each with its
/// `MEMBER = VALUE` members, whatever the layout. Comments and preprocessor lines are ignored; a
/// member without an explicit decimal value panics rather than being skipped.
fn enums(source: &str) -> BTreeMap<String, Vec<(String, u32)>> {
    let spaced: String = code(source)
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

/// The header and the C# sources of `MicroTexture.Native`, concatenated.
fn sources() -> (String, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let header = std::fs::read_to_string(root.join("include/microtexture.h"))
        .expect("include/microtexture.h");
    let native = root.join("dotnet-shim/MicroTexture.Native");
    let mut csharp = String::new();
    for entry in std::fs::read_dir(&native).expect("dotnet-shim/MicroTexture.Native") {
        let path = entry.expect("directory entry").path();
        if path.extension().is_some_and(|ext| ext == "cs") {
            csharp += &std::fs::read_to_string(&path).expect("C# source");
            csharp += "\n";
        }
    }
    (header, csharp)
}

#[test]
fn csharp_enums_match_the_header() {
    let (header, csharp) = sources();
    let (header, csharp) = (enums(&header), enums(&csharp));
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
                "C# enum {cs_enum} is not declared in dotnet-shim/MicroTexture.Native"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "the C# enums differ from include/microtexture.h:\n{}",
        problems.join("\n")
    );
}

/// A field's type, as both languages spell it once normalised: the C type name (`uint32_t`,
/// `mt_mesh_options`) or `pointer`, and the array length's value for a fixed-size array.
#[derive(Debug, PartialEq)]
struct Field {
    name: String,
    c_type: String,
    length: Option<u64>,
}

/// `NAME = VALUE` of every integer `#define` (C) or `const int` (C#) in `source`.
fn constants(source: &str) -> BTreeMap<String, u64> {
    source
        .lines()
        .filter_map(|line| {
            let line = line.trim().trim_end_matches(';');
            let rest = line
                .strip_prefix("#define ")
                .or_else(|| line.split_once("const int ").map(|(_, rest)| rest))?;
            let (name, value) = rest.split_once([' ', '='])?;
            Some((
                name.trim().to_owned(),
                value.trim_matches([' ', '=']).parse().ok()?,
            ))
        })
        .collect()
}

/// The array length `text` names: a number or a constant (`UnsafeNativeMethods.HistogramBins`).
fn length(text: &str, constants: &BTreeMap<String, u64>) -> u64 {
    let name = text.rsplit('.').next().unwrap_or(text).trim();
    name.parse()
        .ok()
        .or_else(|| constants.get(name).copied())
        .unwrap_or_else(|| panic!("array length `{text}` is neither a number nor a constant"))
}

/// The `typedef struct { … } NAME;` definitions of the header, with their fields in order.
fn c_structs(header: &str) -> BTreeMap<String, Vec<Field>> {
    let constants = constants(header);
    let code = code(header);
    let mut found = BTreeMap::new();
    for block in code.split("typedef struct {").skip(1) {
        let (body, rest) = block.split_once('}').expect("a closing brace");
        let name = rest.split(';').next().unwrap_or_default().trim().to_owned();
        let fields = body
            .split(';')
            .map(str::trim)
            .filter(|field| !field.is_empty())
            .map(|field| {
                let (declaration, length) = match field.split_once('[') {
                    Some((declaration, len)) => (
                        declaration,
                        Some(self::length(len.trim_end_matches(']'), &constants)),
                    ),
                    None => (field, None),
                };
                let split = declaration
                    .rfind(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .expect("a type before the field name");
                let (c_type, name) = declaration.split_at(split + 1);
                let c_type = if c_type.contains('*') {
                    "pointer".to_owned()
                } else {
                    c_type.trim().to_owned()
                };
                Field {
                    name: name.to_owned(),
                    c_type,
                    length,
                }
            })
            .collect();
        found.insert(name, fields);
    }
    found
}

/// The `struct NAME { … }` definitions of the C# sources, each field's C# type translated to
/// the C type it must mirror (a type without a blittable C equivalent is kept, prefixed `C#`,
/// so that it differs). An attribute on a field (`[MarshalAs(…)]`) is reported as its type.
fn csharp_structs(csharp: &str) -> BTreeMap<String, Vec<Field>> {
    let constants = constants(csharp);
    let code = code(csharp);
    let mirrored = |cs: &str| {
        STRUCT_MIRRORS
            .iter()
            .find(|(name, _)| *name == cs)
            .map(|(_, c)| *c)
    };
    let mut found = BTreeMap::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("struct ") {
        rest = &rest[at + "struct ".len()..];
        let Some((name, body)) = rest.split_once('{') else {
            break;
        };
        let name = name.trim().to_owned();
        let (body, after) = body.split_once('}').expect("a closing brace");
        rest = after;
        let fields = body
            .split(';')
            .map(str::trim)
            .filter(|field| !field.is_empty())
            .map(|field| {
                let tokens: Vec<&str> = field
                    .split_whitespace()
                    .filter(|t| !matches!(*t, "public" | "internal" | "private"))
                    .collect();
                let (cs_type, declaration) = match tokens.as_slice() {
                    [attribute, ..] if attribute.starts_with('[') => {
                        (field.to_owned(), *tokens.last().unwrap())
                    }
                    ["fixed", cs_type, declaration] | [cs_type, declaration] => {
                        ((*cs_type).to_owned(), *declaration)
                    }
                    _ => panic!("struct {name}: cannot read the field `{field}`"),
                };
                let (field_name, length) = match declaration.split_once('[') {
                    Some((field_name, len)) => (
                        field_name,
                        Some(self::length(len.trim_end_matches(']'), &constants)),
                    ),
                    None => (declaration, None),
                };
                let c_type = match cs_type.as_str() {
                    "byte" => "uint8_t".to_owned(),
                    "uint" => "uint32_t".to_owned(),
                    "int" => "int32_t".to_owned(),
                    "long" => "int64_t".to_owned(),
                    "ulong" => "uint64_t".to_owned(),
                    "UIntPtr" => "size_t".to_owned(),
                    "double" => "double".to_owned(),
                    "float" => "float".to_owned(),
                    "IntPtr" => "pointer".to_owned(),
                    other => mirrored(other).map_or_else(|| format!("C# {other}"), str::to_owned),
                };
                Field {
                    name: field_name.to_owned(),
                    c_type,
                    length,
                }
            })
            .collect();
        found.insert(name, fields);
    }
    found
}

#[test]
fn csharp_structs_match_the_header() {
    let (header, csharp) = sources();
    let (header, csharp) = (c_structs(&header), csharp_structs(&csharp));
    let key = |name: &str| name.replace('_', "").to_uppercase();
    let mut problems = Vec::new();
    for (cs_struct, cs_fields) in &csharp {
        let Some((_, c_struct)) = STRUCT_MIRRORS.iter().find(|(name, _)| name == cs_struct) else {
            problems.push(format!(
                "C# struct {cs_struct} is not in STRUCT_MIRRORS of ffi/tests/csharp.rs: name the C struct it mirrors"
            ));
            continue;
        };
        let Some(c_fields) = header.get(*c_struct) else {
            problems.push(format!(
                "C# struct {cs_struct} mirrors {c_struct}, which the header does not declare"
            ));
            continue;
        };
        for position in 0..cs_fields.len().max(c_fields.len()) {
            match (cs_fields.get(position), c_fields.get(position)) {
                (Some(cs), Some(c)) if key(&cs.name) != key(&c.name) => problems.push(format!(
                    "{cs_struct} field {position} is {}, but {c_struct} field {position} is {}",
                    cs.name, c.name
                )),
                (Some(cs), Some(c)) if (&cs.c_type, cs.length) != (&c.c_type, c.length) => problems
                    .push(format!(
                        "{cs_struct}.{} stands for {}{}, but {c_struct}.{} is {}{}",
                        cs.name,
                        cs.c_type,
                        cs.length.map_or(String::new(), |n| format!("[{n}]")),
                        c.name,
                        c.c_type,
                        c.length.map_or(String::new(), |n| format!("[{n}]")),
                    )),
                (Some(_), Some(_)) => {}
                (Some(cs), None) => problems.push(format!(
                    "{cs_struct}.{} has no counterpart in {c_struct}",
                    cs.name
                )),
                (None, Some(c)) => problems.push(format!(
                    "{c_struct}.{} is missing from C# {cs_struct}",
                    c.name
                )),
                (None, None) => unreachable!("position within the longer list"),
            }
        }
    }
    for (cs_struct, _) in STRUCT_MIRRORS {
        if !csharp.contains_key(*cs_struct) {
            problems.push(format!(
                "C# struct {cs_struct} is not declared in dotnet-shim/MicroTexture.Native"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "the C# structs differ from include/microtexture.h:\n{}",
        problems.join("\n")
    );
}
