#!/usr/bin/env python3
"""Runs a scene on every walk and run capture of a folder and tabulates how honestly the
character was held: its feet in the capture's stance, the residual support, falls, tracking.

    tools/support_report.py build/release/apps/tandem examples/ball_hit.toml ../shared/data/mocap
        [--own-length] [--no-objects] [tandem run options...]

--own-length runs each capture for its own length (its motion never ends before the scene);
--no-objects drops the scene's [[object]] tables (the ball), keeping its characters' controller.
The figures are those `tandem run --json` writes under characters[0].support (docs/cli.md).
"""
import json
import pathlib
import re
import subprocess
import sys
import tempfile

LOCOMOTION = re.compile(r"(walk|run|jog|dash)", re.IGNORECASE)


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    tandem, scene, folder = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    extra = [a for a in sys.argv[4:] if a not in ("--own-length", "--no-objects")]
    own_length = "--own-length" in sys.argv[4:]
    if "--no-objects" in sys.argv[4:]:
        text = pathlib.Path(scene).read_text()
        kept = text.split("[[object]]")[0]
        # relative paths in the scene stay relative to its folder
        stripped = pathlib.Path(scene).with_name(".support_report_scene.toml")
        stripped.write_text(kept)
        scene = str(stripped)
    clips = sorted(p for p in folder.rglob("*.bvh") if LOCOMOTION.search(p.name))
    rows = []
    with tempfile.TemporaryDirectory() as out:
        for clip in clips:
            length = []
            if own_length:
                info = json.loads(subprocess.run([tandem, "info", "--json", str(clip)],
                                                 capture_output=True, text=True).stdout)
                lead = info.get("leading_frames") or 0
                length = ["--duration", f"{info['duration'] - lead / info['frame_rate']:.4f}"]
            done = subprocess.run([tandem, "run", scene, "--motion", str(clip), "-o", out,
                                   "--json", "--quiet", *length, *extra],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                print(f"{clip.name}: {done.stderr.strip()}", file=sys.stderr)
                continue
            c = json.loads(done.stdout)["characters"][0]
            s = c["support"]
            feet = [s["feet"][side] for side in ("left", "right")]
            rows.append((clip.name, min(f["contact_fraction"] for f in feet),
                         max(f["stance_height_mean_m"] for f in feet),
                         s["residual_share"], c["fell"], c["tracking_error_mean_m"],
                         c["tracking_error_max_m"], s["initial_kinetic_energy_j"],
                         s["capture_kinetic_energy_j"]))
    print(f"{'capture':48} {'contact':>7} {'stance':>7} {'resid':>6} {'fell':>5} "
          f"{'err':>6} {'max':>6} {'KE0':>7} {'KEcap':>7}")
    for r in rows:
        print(f"{r[0]:48} {100 * r[1]:6.0f}% {100 * r[2]:5.1f}cm {100 * r[3]:5.1f}% "
              f"{str(r[4]):>5} {100 * r[5]:5.1f}c {100 * r[6]:5.1f}c {r[7]:7.0f} {r[8]:7.0f}")
    if scene.endswith(".support_report_scene.toml"):
        pathlib.Path(scene).unlink()
    if rows:
        worst = max(rows, key=lambda r: r[3])
        print(f"\n{len(rows)} captures; residual share worst {100 * worst[3]:.1f}% ({worst[0]}), "
              f"contact in stance worst {100 * min(r[1] for r in rows):.0f}%, "
              f"falls {sum(1 for r in rows if r[4])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
