#!/usr/bin/env python3
"""Draws what assets/foxglove/flapwing-layout.json shows, from a recording: the same panels in
the same places (3D view of the scene, φ/θ/ψ against time, L and PL per wingbeat, the
Parameters panel, the Publish panel's WingCommand template and the last CommandStatus), with
matplotlib. It is a rendering of the recording's data in the layout's arrangement, not a
screenshot of the Foxglove app (which cannot run offline here).

    .venv/bin/pip install matplotlib==3.11.2      # once; .venv from scripts/setup-ros-venv.sh
    .venv/bin/python scripts/foxglove-layout-picture.py [RECORDING.mcap] [--out docs/foxglove-layout.png]

Default recording: bags/simulate-b3.mcap. The 3D view is the last scene of the recording: its
planform mesh and force arrow (wing frame) turned into the body frame by the /tf of the same
time, and the tip path of the last wingbeat (body frame).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def read(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, meta = {}, {}
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        for m in r.iter_metadata():
            meta[m.name] = dict(m.metadata)
        for _schema, channel, message, value in r.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, value))
    return out, meta


def stamp(h):
    return h.stamp.sec + 1e-9 * h.stamp.nanosec


def rotate(q, v):
    """Quaternion (x, y, z, w) applied to vector v."""
    x, y, z, w = q
    vx, vy, vz = v
    # t = 2 q_vec × v; v' = v + w t + q_vec × t
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recording", nargs="?", default=str(REPO / "bags" / "simulate-b3.mcap"))
    ap.add_argument("--out", default=str(REPO / "docs" / "foxglove-layout.png"))
    a = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    topics, meta = read(a.recording)
    layout = json.loads((REPO / "assets" / "foxglove" / "flapwing-layout.json").read_text())
    scenes = topics.get("/flapwing/scene")
    if not scenes:
        raise SystemExit(f"{a.recording}: no /flapwing/scene (record with this version of flapwing)")
    t_scene, scene = scenes[-1]
    tf = min(topics["/tf"], key=lambda m: abs(m[0] - t_scene))[1].transforms[0].transform.rotation
    q = (tf.x, tf.y, tf.z, tf.w)
    ents = {e.id: e for e in scene.entities}
    mm = 1e3

    fig = plt.figure(figsize=(16, 9), dpi=100)
    fig.suptitle(
        f"flapwing-layout.json panels drawn from {Path(a.recording).name} by scripts/foxglove-layout-picture.py "
        "(matplotlib rendering of the recording, not a Foxglove screenshot)", fontsize=10)
    grid = fig.add_gridspec(2, 2, width_ratios=[55, 45], height_ratios=[62, 38], wspace=0.18, hspace=0.28)

    # 3D panel: body frame, mm.
    ax = fig.add_subplot(grid[0, 0], projection="3d")
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    ax.set_title("3D  /flapwing/scene + /tf (follow flapwing/body)", fontsize=10, loc="left")
    tri = ents["planform"].triangles[0]
    pts = [rotate(q, (p.x, p.y, p.z)) for p in tri.points]
    polys = [[tuple(c * mm for c in pts[i + k]) for k in range(3)] for i in range(0, len(pts), 3)]
    c = tri.color
    ax.add_collection3d(Poly3DCollection(polys, facecolor=(c.r, c.g, c.b, c.a), edgecolor=(c.r, c.g, c.b, 0.3)))
    path = ents["tip_path"].lines[0]
    ax.plot([p.x * mm for p in path.points], [p.y * mm for p in path.points], [p.z * mm for p in path.points],
            color=(path.color.r, path.color.g, path.color.b), lw=2, label="tip path, last wingbeat")
    for arrow in ents["force"].arrows:
        o = arrow.pose.orientation
        d = rotate((o.x, o.y, o.z, o.w), (1.0, 0.0, 0.0))
        base = rotate(q, (arrow.pose.position.x, arrow.pose.position.y, arrow.pose.position.z))
        d = rotate(q, d)
        n = arrow.shaft_length + arrow.head_length
        ax.quiver(base[0] * mm, base[1] * mm, base[2] * mm, d[0] * n * mm, d[1] * n * mm, d[2] * n * mm,
                  color=(arrow.color.r, arrow.color.g, arrow.color.b), lw=2, arrow_length_ratio=0.2,
                  label="F_aero at the centre of pressure")
    ax.quiver(0, 0, 0, 1, 0, 0, color="r", lw=1)
    ax.quiver(0, 0, 0, 0, 1, 0, color="g", lw=1)
    ax.quiver(0, 0, 0, 0, 0, 1, color="b", lw=1)
    lim = 3.2
    ax.set_xlim(-lim, lim), ax.set_ylim(-lim, lim), ax.set_zlim(-lim, lim)
    ax.set_xlabel("X (mm)"), ax.set_ylabel("Y (mm)"), ax.set_zlabel("Z (mm)")
    ax.view_init(elev=25, azim=-60)
    ax.legend(loc="upper left", fontsize=8)

    # Plot: φ θ ψ against time.
    states = topics["/flapwing/state"]
    t0 = stamp(states[0][1].header)
    ax2 = fig.add_subplot(grid[0, 1])
    cfg = layout["configById"]["Plot!angles"]
    ax2.set_title("Plot  " + cfg["title"], fontsize=10, loc="left")
    for field, label in [("stroke", "phi"), ("deviation", "theta"), ("rotation", "psi")]:
        ax2.plot([stamp(v.header) - t0 for _, v in states], [getattr(v, field) for _, v in states], label=label, lw=1)
    ax2.set_xlabel("t (s)"), ax2.set_ylabel("rad"), ax2.legend(fontsize=8), ax2.grid(alpha=0.3)

    # Plot: L and PL per wingbeat.
    beats = topics.get("/flapwing/wingbeat", [])
    ax3 = fig.add_subplot(grid[1, 0])
    cfg = layout["configById"]["Plot!lift"]
    ax3.set_title("Plot  " + cfg["title"], fontsize=10, loc="left")
    tb = [stamp(v.header) - t0 for _, v in beats]
    ax3.plot(tb, [v.lift_to_weight for _, v in beats], "o-", label="L", ms=3)
    ax3.plot(tb, [v.power_loading for _, v in beats], "s-", label="PL (s/m)", ms=3)
    ax3.set_xlabel("t (s)"), ax3.legend(fontsize=8), ax3.grid(alpha=0.3)

    # Parameters, Publish, last CommandStatus: text panels.
    ax4 = fig.add_subplot(grid[1, 1])
    ax4.axis("off")
    params = meta.get("flapwing", {}).get("parameters_yaml", "")
    lines = [ln.strip() for ln in params.splitlines() if ":" in ln and "ros__parameters" not in ln and ln.strip() != "flapwing:"]
    wanted = ("k_phi", "k_theta", "k_psi", "m_max", "flap_frequency", "wing_length", "insect_mass")
    shown = [ln for ln in lines if ln.split(":")[0] in wanted]
    ax4.text(0.0, 1.0, "Parameters\n(the recording's metadata)\n\n" + "\n".join(shown),
             va="top", family="monospace", fontsize=9)
    pub = layout["configById"]["Publish!command"]
    status = topics.get("/flapwing/command_status")
    last = ""
    if status:
        s = status[-1][1]
        last = f"\n\nlast /flapwing/command_status:\n accepted {s.accepted}, source {s.source}\n {s.reason}"
    ax4.text(0.52, 1.0, f"Publish  {pub['topicName']}\n({pub['datatype']})\n\n{pub['value']}" + last,
             va="top", family="monospace", fontsize=9)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(f"wrote {out} ({len(states)} states, {len(beats)} wingbeats, {len(scenes)} scenes)")


if __name__ == "__main__":
    main()
