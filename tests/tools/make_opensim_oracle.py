"""Writes tests/data/gait2392_oracle.trc with OpenSim as the oracle (needs `pip install opensim`).

For every row of OpenSim's reference IK result subject01_walk1_ik.mot between 0.5 and 2.5 s, set
the model's coordinates in OpenSim, realise positions and write the model markers' positions in
ground as a TRC (mm). mko must recover the coordinates from it (tests/tests/opensim.rs).

usage: python tests/tools/make_opensim_oracle.py [DATA_DIR]
"""
import math
import pathlib
import sys

import opensim as osim

repo = pathlib.Path(__file__).resolve().parents[2]
data = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else repo / "tests" / "data"
g = data / "opensim" / "gait2392"
model = osim.Model(str(g / "subject01_simbody.osim"))
state = model.initSystem()
lines = (g / "subject01_walk1_ik.mot").read_text().splitlines()
end = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
names = [n.strip() for n in lines[end + 1].split("\t")]
rows = [[float(x) for x in l.split()] for l in lines[end + 2:] if l.strip()]
rows = [r for r in rows if 0.5 - 1e-9 <= r[0] <= 2.5 + 1e-9]
coords = model.getCoordinateSet()
markers = model.getMarkerSet()
mnames = [markers.get(i).getName() for i in range(markers.getSize())]
out = []
for r in rows:
    for k, n in enumerate(names[1:], 1):
        if not coords.contains(n):
            continue  # the reference also holds marker columns
        c = coords.get(n)
        rotational = c.getMotionType() == osim.Coordinate.Rotational
        c.setValue(state, math.radians(r[k]) if rotational else r[k], False)
    model.realizePosition(state)
    xyz = []
    for i in range(markers.getSize()):
        p = markers.get(i).getLocationInGround(state)
        xyz += [p.get(0) * 1000, p.get(1) * 1000, p.get(2) * 1000]
    out.append((r[0], xyz))
path = repo / "tests" / "data" / "gait2392_oracle.trc"
with open(path, "w") as f:
    f.write(f"PathFileType\t4\t(X/Y/Z)\t{path.name}\n")
    f.write("DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n")
    f.write(f"60\t60\t{len(out)}\t{len(mnames)}\tmm\t60\t1\t{len(out)}\n")
    f.write("Frame#\tTime\t" + "\t\t\t".join(mnames) + "\t\t\n")
    f.write("\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, len(mnames) + 1)) + "\n\n")
    for k, (t, xyz) in enumerate(out):
        f.write(f"{k + 1}\t{t:.6f}\t" + "\t".join(f"{v:.9f}" for v in xyz) + "\n")
print(f"wrote {path} ({len(out)} frames, {len(mnames)} markers)")
