#!/usr/bin/env python3
"""The leg phantom as a NIfTI label map written by an independent writer (nibabel) gives the same
model and the same knee CSV as the phantom's PGM slices (docs/slices.md, "Volumes").

1. knee_flexion runs from its built-in phantom, which it writes as PGM slices and a manifest;
2. this script reads those slices (binary PGM, parsed here) and writes them with nibabel as
   leg.nii.gz (uint8, pixdim in mm, xyzt_units mm), with a manifest that names it as its volume;
3. knee_flexion runs from that manifest with the same options; the summary's model line and every
   byte of the CSV must be the same.

Usage: nifti_phantom.py KNEE_FLEXION OUT_DIR   (exit 77 where nibabel is missing)
"""
import os
import subprocess
import sys

try:
    import nibabel
    import numpy as np
except ImportError as e:
    print(f"SKIP: {e} (Debian's python3-nibabel; scripts/setup.sh --test installs it)")
    sys.exit(77)


def read_pgm(path):
    """A binary PGM (P5, maxval 255) as an array of rows."""
    with open(path, "rb") as f:
        data = f.read()
    fields, at = [], 0
    while len(fields) < 4:
        while data[at:at + 1].isspace():
            at += 1
        if data[at:at + 1] == b"#":
            at = data.index(b"\n", at) + 1
            continue
        end = at
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[at:end])
        at = end
    magic, w, h, maxval = fields[0], int(fields[1]), int(fields[2]), int(fields[3])
    assert magic == b"P5" and maxval == 255, path
    return np.frombuffer(data[at + 1:at + 1 + w * h], dtype=np.uint8).reshape(h, w)


def run(knee, out, *extra):
    r = subprocess.run([knee, "--duration", "0.3", "--max-frames", "2", "--out", out, *extra],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"knee_flexion {' '.join(extra)} exited {r.returncode}:\n{r.stderr}")
    model = [line for line in r.stdout.splitlines() if line.startswith("model      ")]
    with open(os.path.join(out, "knee_flexion.csv"), "rb") as f:
        return model, f.read()


def main(knee, out):
    model_pgm, csv_pgm = run(knee, os.path.join(out, "pgm"))
    phantom = os.path.join(out, "pgm", "phantom")
    head, slices = [], []
    with open(os.path.join(phantom, "manifest.txt")) as f:
        for line in f:
            words = line.split("#")[0].split()
            if words and words[0] == "slice":
                slices.append(read_pgm(os.path.join(phantom, words[1])))
            else:
                head.append(line)
            if words and words[0] == "spacing":
                spacing_mm = [float(w) * 1e3 for w in words[1:4]]
    # voxel (i, j, k): column i and row j of slice k, i fastest in the file as in sinew's NRRD volumes
    labels = np.stack(slices, axis=0).transpose(2, 1, 0)
    image = nibabel.Nifti1Image(np.ascontiguousarray(labels, dtype=np.uint8), np.diag(spacing_mm + [1.0]))
    image.header.set_xyzt_units("mm")
    nii = os.path.join(out, "nii")
    os.makedirs(nii, exist_ok=True)
    nibabel.save(image, os.path.join(nii, "leg.nii.gz"))
    with open(os.path.join(nii, "manifest.txt"), "w") as f:
        f.writelines(head)
        f.write("volume leg.nii.gz\n")
    back = nibabel.load(os.path.join(nii, "leg.nii.gz"))
    assert back.get_data_dtype() == np.uint8 and back.shape == labels.shape
    model_nii, csv_nii = run(knee, os.path.join(out, "nii_run"), "--input", os.path.join(nii, "manifest.txt"))
    print(f"PGM phantom: {model_pgm}\nnibabel's .nii.gz: {model_nii}\nCSV {len(csv_pgm)} and {len(csv_nii)} bytes")
    if not model_pgm or model_pgm != model_nii:
        sys.exit("the model lines differ")
    if csv_pgm != csv_nii:
        a, b = csv_pgm.decode().splitlines(), csv_nii.decode().splitlines()
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        sys.exit(f"the CSVs differ from line {first + 1}")
    print("the same model and the same CSV")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
