#!/usr/bin/env python3
"""Renders the drape_meter shapes that `sbd_cloth_experiment --experiment drape_meter --out DIR` wrote: for each
drape_meter_<preset>_n<N>.obj a side view and the top view (the shadow the Cusick drape meter measures, with
the 18 cm support and the 30 cm specimen outlines), as a 256-colour PNG.
Usage: plot_drape.py DIR OUTPUT_DIR"""
import math
import os
import sys

import matplotlib
from PIL import Image

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402


def read_obj(path):
    vertices, faces = [], []
    with open(path) as obj:
        for line in obj:
            parts = line.split()
            if parts and parts[0] == "v":
                vertices.append(tuple(float(x) for x in parts[1:4]))
            elif parts and parts[0] == "f":
                faces.append(tuple(int(i.split("/")[0]) - 1 for i in parts[1:4]))
    return vertices, faces


def render(path, output):
    vertices, faces = read_obj(path)
    figure = plt.figure(figsize=(8, 4), dpi=80)
    side = figure.add_subplot(1, 2, 1, projection="3d")
    triangles = [[vertices[i] for i in f] for f in faces]
    side.add_collection3d(Poly3DCollection(triangles, facecolor="#6a8fc0", edgecolor="#2d4a70", linewidths=0.1))
    side.set_xlim(-0.16, 0.16)
    side.set_ylim(-0.16, 0.16)
    side.set_zlim(0.3, 0.52)
    side.view_init(elev=20, azim=30)
    side.set_axis_off()
    top = figure.add_subplot(1, 2, 2)
    for f in faces:
        top.fill([vertices[i][0] for i in f], [vertices[i][1] for i in f], color="#404040", linewidth=0)
    angles = [2 * math.pi * k / 200 for k in range(201)]
    for radius, style in ((0.09, "r-"), (0.15, "b--")):
        top.plot([radius * math.cos(a) for a in angles], [radius * math.sin(a) for a in angles], style, lw=1)
    top.set_aspect("equal")
    top.set_xlim(-0.16, 0.16)
    top.set_ylim(-0.16, 0.16)
    top.set_axis_off()
    top.set_title("shadow (support red, specimen blue)", fontsize=9)
    figure.suptitle(os.path.basename(path)[:-4], fontsize=10)
    figure.savefig(output)
    plt.close(figure)
    Image.open(output).convert("RGB").quantize(256, dither=Image.Dither.NONE).save(output, optimize=True)


def main():
    source, destination = sys.argv[1], sys.argv[2]
    os.makedirs(destination, exist_ok=True)
    for name in sorted(os.listdir(source)):
        if name.startswith("drape_meter_") and name.endswith(".obj"):
            render(os.path.join(source, name), os.path.join(destination, name[:-4] + ".png"))


if __name__ == "__main__":
    main()
