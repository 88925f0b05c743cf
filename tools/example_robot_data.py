#!/usr/bin/env python3
"""Copies the public example-robot-data arms babble tests on, without meshes, and makes their
Pinocchio golden files (pip install example-robot-data pin numpy).

    python3 tools/example_robot_data.py

For each arm below it writes `assets/example-robot-data/<name>.urdf` (the package's URDF with
its <visual>, <collision>, <transmission> and <gazebo> elements removed: the dynamics need none
of them) and `crates/babble-sim/tests/golden/<name>_pinocchio.csv` by tools/pinocchio_golden.py
(60 random states, end effector as listed, joints off that chain locked at 0 clamped into their
limits). example-robot-data is BSD-2-Clause, its Panda description Apache-2.0; both licences
are copied beside the URDFs.
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, path inside the package's robots/ folder, end-effector link, seed, licence.
ARMS = [
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "ee_link", 5, "BSD-2-Clause"),
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand", 7, "Apache-2.0"),
    ("z1", "z1_description/urdf/z1.urdf", "gripperMover", 1, "BSD-2-Clause"),
    ("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf", "link2", 2, "BSD-2-Clause"),
    ("double_pendulum_continuous", "double_pendulum_description/urdf/double_pendulum_continuous.urdf", "link2", 3, "BSD-2-Clause"),
]

DROP = {"visual", "collision", "transmission", "gazebo"}


def robots_dir():
    hits = glob.glob(os.path.join(sys.prefix, "lib", "python*", "site-packages", "cmeel.prefix", "share", "example-robot-data", "robots"))
    if not hits:
        sys.exit("example-robot-data not found in this Python environment: pip install example-robot-data")
    return hits[0]


def strip(src, dst, note):
    tree = ET.parse(src)
    root = tree.getroot()
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag in DROP:
                parent.remove(child)
    ET.indent(tree)
    with open(dst, "w") as fh:
        fh.write(f"<?xml version=\"1.0\"?>\n<!-- {note} -->\n")
        fh.write(ET.tostring(root, encoding="unicode"))
        fh.write("\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default=None, help="the package's robots/ folder (default: found in this environment)")
    p.add_argument("--version", default="6.0.0", help="example-robot-data version, for the header comment")
    a = p.parse_args()
    robots = a.robots or robots_dir()
    out = os.path.join(ROOT, "assets", "example-robot-data")
    golden = os.path.join(ROOT, "crates", "babble-sim", "tests", "golden")
    os.makedirs(out, exist_ok=True)
    for name, rel, ee, seed, lic in ARMS:
        dst = os.path.join(out, f"{name}.urdf")
        strip(os.path.join(robots, rel), dst, f"example-robot-data {a.version} robots/{rel} ({lic}), meshes removed by tools/example_robot_data.py")
        csv = os.path.join(golden, f"{name}_pinocchio.csv")
        cmd = [sys.executable, os.path.join(ROOT, "tools", "pinocchio_golden.py"), "--urdf", dst, "--ee", ee, "--out", csv, "--seed", str(seed)]
        subprocess.run(cmd, check=True)
    pkg = glob.glob(os.path.join(sys.prefix, "lib", "python*", "site-packages", "example_robot_data-*.dist-info", "licenses", "LICENSE"))
    shutil.copy(pkg[0], os.path.join(out, "LICENSE"))
    shutil.copy(os.path.join(robots, "panda_description", "LICENSE"), os.path.join(out, "LICENSE-panda"))


if __name__ == "__main__":
    main()
