#!/usr/bin/env bash
# Checks the Yak packages without the .NET SDK or Rhino: the manifest's fields (name, the
# workspace version, authors, description, url, keywords, icon), that MicroTextureInfo.Version
# is the workspace version too, and the layout of each package folder package-yak.sh makes.
#
# usage: dotnet-shim/check-yak.sh [DIST]
#   DIST  folders made by package-yak.sh from real builds (the release workflow); without it,
#         package-yak.sh runs on placeholder files in a scratch folder and that is checked.
set -euo pipefail
shim="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$shim")"
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' "$root/Cargo.toml" | head -n 1)"
grep -q "Version => \"$version\"" "$shim/MicroTexture.Grasshopper/MicroTextureInfo.cs" \
    || { echo "MicroTextureInfo.cs does not say version $version (Cargo.toml)" >&2; exit 1; }

dist="${1:-}"
if [ -z "$dist" ]; then
    scratch="$(mktemp -d)"
    trap 'rm -rf "$scratch"' EXIT
    for framework in net48 net7.0; do
        mkdir -p "$scratch/build/$framework"
        touch "$scratch/build/$framework/MicroTexture.Grasshopper.gha" "$scratch/build/$framework/MicroTexture.Native.dll"
    done
    touch "$scratch/microtexture.dll" "$scratch/libmicrotexture.dylib"
    dist="$scratch/dist"
    "$shim/package-yak.sh" "$scratch/build" "$scratch/microtexture.dll" "$scratch/libmicrotexture.dylib" "$dist" >/dev/null
fi

# python3 here, python on Windows runners.
"$(command -v python3 || command -v python)" - "$dist" "$version" <<'PY'
import pathlib, re, sys

dist, version = pathlib.Path(sys.argv[1]), sys.argv[2]
plugin = ["MicroTexture.Grasshopper.gha", "MicroTexture.Native.dll"]
# Each package's files (relative paths), exactly: Rhino 7 loads the root, Rhino 8 the folder
# of its runtime.
layouts = {
    "rh7_0-win": [*plugin, "microtexture.dll"],
    "rh7_0-mac": [*plugin, "libmicrotexture.dylib"],
    "rh8_0-win": [f"{f}/{file}" for f in ("net48", "net7.0") for file in [*plugin, "microtexture.dll"]],
    "rh8_0-mac": [f"net7.0/{file}" for file in [*plugin, "libmicrotexture.dylib"]],
}

def manifest(path):
    """The top-level fields of Yak's manifest.yml: scalars, folded (>) text and lists."""
    fields, key = {}, None
    for line in path.read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if not line.startswith(" "):
            key, _, value = line.partition(":")
            value = value.strip()
            fields[key] = [] if value in ("", ">") else value
        elif line.lstrip().startswith("- ") and isinstance(fields.get(key), list):
            fields[key].append(line.lstrip()[2:].strip())
        else:
            folded = fields[key] if isinstance(fields[key], str) else ""
            fields[key] = (folded + " " + line.strip()).strip()
    return fields

problems = []
for tag, expected in layouts.items():
    folder = dist / tag
    if not folder.is_dir():
        problems.append(f"{tag}: no package folder in {dist}")
        continue
    files = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
    wanted = sorted([*expected, "manifest.yml", "icon.png"])
    if files != wanted:
        problems.append(f"{tag}: files {files}, expected {wanted}")
    if not (folder / "manifest.yml").is_file():
        continue
    fields = manifest(folder / "manifest.yml")
    checks = {
        "name": lambda v: isinstance(v, str) and re.fullmatch(r"[a-z0-9][a-z0-9_-]*", v),
        "version": lambda v: v == version,
        "authors": lambda v: isinstance(v, list) and v,
        "description": lambda v: isinstance(v, str) and v,
        "url": lambda v: isinstance(v, str) and v.startswith("https://"),
        "keywords": lambda v: isinstance(v, list) and v,
        "icon": lambda v: isinstance(v, str) and (folder / v).is_file(),
    }
    for field, valid in checks.items():
        if not valid(fields.get(field)):
            problems.append(f"{tag}/manifest.yml: `{field}` is {fields.get(field)!r}"
                            + (f" (expected {version}, the workspace version)" if field == "version" else ""))
for problem in problems:
    print(problem, file=sys.stderr)
if problems:
    sys.exit(1)
print(f"yak: {', '.join(layouts)} laid out, manifest version {version}")
PY
