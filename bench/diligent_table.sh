#!/usr/bin/env bash
# Prints the table of docs/methods/diligent.md: the photometric-stereo solvers on DiLiGenT ball and cat and the
# RobustPhotometricStereo bunny (cast-shadow and specular variants), all lights and the
# ring-like 8-light subset: mean angular error over the mask and solve time.
# Usage: bench/diligent_table.sh [SHARED_DIR]   (default: ../shared beside the repository)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="${1:-$root/../shared}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# The bunny tarballs are unpacked next to links to their lights, ground truth and mask; nothing
# is copied into the repository.
for name in lights.npy gt_normal.npy mask.png; do
    ln -s "$shared/data/bunny/$name" "$work/$name"
done
for variant in bunny_lambert bunny_specular; do
    tar -xzf "$shared/data/bunny/$variant.tar.gz" -C "$work"
done
cd "$root"
cargo run --release --quiet -p microtexture-cli -- eval-diligent --markdown --repeat 5 \
    "$shared/data/diligent/ball" "$shared/data/diligent/cat" \
    "$work/bunny_lambert" "$work/bunny_specular"
