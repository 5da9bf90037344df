# Yak package manifest (Rhino's package manager). package-yak.sh copies it into each per-OS
# package folder; `yak build --platform win|mac` there makes the .yak file.
name: microtexture
version: 0.1.0
authors:
  - microtexture
description: >
  Photometric-stereo micro-texture scans (USB microscope with a ring of LEDs) as Rhino meshes
  and displacement maps in real millimetres: Reconstruct, Height Mesh, Displacement Map and
  Texture Stats components in a MicroTexture tab.
url: https://github.com/microtexture/microtexture
keywords:
  - texture
  - scanning
  - photometric stereo
  - displacement
icon: icon.png
