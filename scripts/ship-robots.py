#!/usr/bin/env python3
"""Writes the dynamics-only URDFs under robots/ from their upstream packages.

    python scripts/ship-robots.py   # needs `pip install example-robot-data pybullet`

Each file keeps the upstream <link>s (with their <inertial>) and <joint>s, as they
are; <visual>, <collision>, <gazebo>, <transmission> and <material> are dropped (no
meshes to ship, and tsmc reads none of them). The first comment names the source and
its licence. Re-running it reproduces the shipped files byte for byte.
"""
import pathlib
import sys
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parent.parent
DROP = {"visual", "collision", "gazebo", "transmission", "material"}


def strip(src: pathlib.Path, dst: pathlib.Path, note: str) -> None:
    text = src.read_text()
    # the upstream preamble (its comments, the iiwa's licence notice among them) kept
    # verbatim; ElementTree would drop it
    start = text.index("<robot")
    preamble = text[:start].split("?>", 1)[-1].strip()
    tree = ET.ElementTree(ET.fromstring(text))
    robot = tree.getroot()
    for el in list(robot):
        if el.tag in DROP:
            robot.remove(el)
    for link in robot.iter("link"):
        for el in list(link):
            if el.tag in DROP:
                link.remove(el)
    ET.indent(tree, space="  ")
    body = ET.tostring(robot, encoding="unicode")
    dst.write_text(f'<?xml version="1.0"?>\n<!-- tsmc: {note} -->\n{preamble}\n{body}\n')
    print(f"{dst.relative_to(ROOT)}: {sum(1 for _ in robot.iter('joint'))} joints")


def main() -> int:
    import pybullet_data

    erd = pathlib.Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    erd = next(erd.glob("site-packages/cmeel.prefix/share/example-robot-data/robots"))
    out = ROOT / "robots"
    out.mkdir(exist_ok=True)
    done = "dynamics only: visual, collision, gazebo and transmission elements removed by scripts/ship-robots.py"
    strip(erd / "panda_description/urdf/panda.urdf", out / "panda.urdf",
          "example-robot-data 6.0.0, robots/panda_description/urdf/panda.urdf (franka_description, "
          f"Apache-2.0: robots/LICENSE.panda); {done}")
    strip(erd / "ur_description/urdf/ur5_robot.urdf", out / "ur5.urdf",
          "example-robot-data 6.0.0, robots/ur_description/urdf/ur5_robot.urdf (ros-industrial "
          f"universal_robot ur_description, BSD); {done}")
    strip(pathlib.Path(pybullet_data.getDataPath()) / "kuka_iiwa/model.urdf", out / "iiwa.urdf",
          "pybullet 3.2.7, pybullet_data/kuka_iiwa/model.urdf (its own BSD licence, the notice "
          f"below); {done}")
    (out / "LICENSE.panda").write_text((erd / "panda_description/LICENSE").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
