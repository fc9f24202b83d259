#!/usr/bin/env python3
"""Renders a URDF scenario's run: the arm following its reference, drawn by MuJoCo's
offscreen renderer (headless: MUJOCO_GL=egl).

    MUJOCO_GL=egl python scripts/render-arm.py scenarios/panda.toml docs/src/figures/panda

writes ``<out>.png`` (six frames of the run side by side, the time under each) and
``<out>.gif`` (the run at 25 frames a second, the first 8 s). The motion is tsmc's own
closed loop (``tsmc.simulate`` on the ideal link: the plant's joint angles, ``e + θd``);
MuJoCo only draws it. The shipped URDFs carry no meshes, so each body is drawn as a
capsule from its frame's origin to the next joint's, with a sphere at each joint; the
reference pose is drawn as a translucent ghost.
"""

from __future__ import annotations

import pathlib
import sys

import mujoco
import numpy as np

import tsmc


def arm_spec(urdf: pathlib.Path, joints: list[str], ghost: bool) -> mujoco.MjSpec:
    text = urdf.read_text()
    spec = mujoco.MjSpec.from_string(text)
    # the movable joints that are not controlled stay at 0 (as tsmc locks them)
    rgba = [0.55, 0.6, 0.7, 0.35] if ghost else [0.9, 0.45, 0.1, 1.0]
    bodies = [b for b in spec.bodies if b.name != "world"]
    by_name = {b.name: b for b in bodies}
    for b in bodies:
        kids = [c for c in bodies if c.parent is not None and c.parent.name == b.name]
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.045, 0, 0], rgba=rgba,
                   contype=0, conaffinity=0)
        for c in kids:
            p = np.array(c.pos)
            if np.linalg.norm(p) > 1e-6:
                b.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *p], size=[0.03, 0, 0],
                           rgba=rgba, contype=0, conaffinity=0)
    del by_name
    return spec


def scene(urdf: pathlib.Path, joints: list[str]) -> tuple[mujoco.MjModel, list[int], list[int]]:
    real = arm_spec(urdf, joints, ghost=False)
    ghost = arm_spec(urdf, joints, ghost=True)
    top = mujoco.MjSpec()
    top.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                    rgb1=[0.95, 0.96, 1.0], rgb2=[0.75, 0.8, 0.9], width=64, height=64)
    top.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    top.visual.headlight.ambient = [0.35, 0.35, 0.35]
    top.worldbody.add_light(pos=[1, -1, 3], dir=[-0.3, 0.3, -1], diffuse=[0.7, 0.7, 0.7])
    top.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1], rgba=[0.85, 0.85, 0.82, 1])
    for prefix, s in (("arm_", real), ("ref_", ghost)):
        frame = top.worldbody.add_frame()
        frame.attach_body(s.worldbody.first_body(), prefix, "")
    m = top.compile()
    ids = lambda p: [m.joint(p + j).qposadr[0] for j in joints]
    return m, ids("arm_"), ids("ref_")


def main() -> int:
    scenario_file, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    s = tsmc.Scenario.load(scenario_file)
    arm = s.to_dict()["arm"]
    urdf = pathlib.Path(arm["urdf"])
    model = tsmc.Model.from_urdf(urdf, joints=arm.get("joints"))
    run = tsmc.simulate(s.with_(duration=min(8.0, s.to_dict()["duration"])), link="ideal")
    ctl = tsmc.Controller(s)
    period = s.to_dict()["period"]
    m, arm_q, ref_q = scene(urdf, model.joint_names)
    d = mujoco.MjData(m)
    r = mujoco.Renderer(m, 360, 360)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = [0.25, 0.0, 0.5]
    cam.distance, cam.azimuth, cam.elevation = 1.5, 150.0, -15.0

    def frame(k: int) -> np.ndarray:
        t = k * period
        q_des = ctl.reference(t)[0]
        d.qpos[:] = 0.0
        d.qpos[arm_q] = run.e[k] + q_des
        d.qpos[ref_q] = q_des
        mujoco.mj_kinematics(m, d)
        r.update_scene(d, camera=cam)
        return r.render()

    from PIL import Image, ImageDraw

    rows = run.e.shape[0]
    picks = np.linspace(0, rows - 1, 6).astype(int)
    strip = Image.new("RGB", (360 * len(picks), 390), "white")
    for i, k in enumerate(picks):
        strip.paste(Image.fromarray(frame(int(k))), (360 * i, 0))
        ImageDraw.Draw(strip).text((360 * i + 150, 366), f"t = {k * period:.1f} s", fill="black")
    out.parent.mkdir(parents=True, exist_ok=True)
    strip.save(out.with_suffix(".png"))
    step = max(1, int(round(0.04 / period)))
    gif = [Image.fromarray(frame(k)) for k in range(0, rows, step)]
    gif[0].save(out.with_suffix(".gif"), save_all=True, append_images=gif[1:], duration=40, loop=0)
    print(f"wrote {out.with_suffix('.png')} and {out.with_suffix('.gif')} ({len(gif)} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
