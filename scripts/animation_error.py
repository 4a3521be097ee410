#!/usr/bin/env python3
"""The error of an animation's linear blending between frames, for the frame-rate trade-off of
docs/viewer.md: from a ParaView series recorded at a high rate (say 100 frames per second),
keep every k-th frame, blend linearly between kept frames, and compare with the frames left
out, point by point. Prints the largest and the RMS distance per mesh and kept rate.
Debian's python3-meshio.

    knee_flexion --duration 5 --fps 100 --max-frames 1000 --out /tmp/kf100
    /usr/bin/python3 scripts/animation_error.py /tmp/kf100/knee_flexion_vtk 100 fat vastus_lateralis
"""
import glob
import sys

import meshio
import numpy as np

folder, rate, names = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
for name in names:
    files = sorted(glob.glob(f"{folder}/{name}_*.vtu"))
    if len(files) < 11:
        sys.exit(f"{folder}: fewer than 11 frames of {name}")
    X = np.array([meshio.read(f).points for f in files])  # frames x points x 3
    for k in (10, 5, 4, 2):
        errors = []
        for a in range(0, len(X) - k, k):
            for j in range(1, k):
                t = j / k
                errors.append(np.linalg.norm((1 - t) * X[a] + t * X[a + k] - X[a + j], axis=1))
        e = np.concatenate(errors)
        print(f"{name:24s} {rate / k:5.1f} fps: largest {1e3 * e.max():6.2f} mm, RMS {1e3 * np.sqrt((e**2).mean()):6.3f} mm")
