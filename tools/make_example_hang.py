#!/usr/bin/env python3
"""Authors the LS hanging scenario's motions (examples/hang.toml), on the skeleton of
examples/walk_wave.bvh (tools/make_example_walk.py). Tandem's own motion, no capture data.

  stand_wave.bvh  the performer: stands on the floor, feet planted, 6 s; the right arm rises and
                  waves (1.0-3.6 s), then the left arm reaches forward and up and comes back down
                  (3.4-5.6 s).
  hang_swing.bvh  the example: hangs with both arms overhead, the legs swing forward and back
                  like a pendulum with the knees bending as they swing (period 2 s, 4 s long, the
                  last frame equals the first so it loops).

Run: python3 tools/make_example_hang.py stand > examples/stand_wave.bvh
     python3 tools/make_example_hang.py hang > examples/hang_swing.bvh
"""
import math
import sys

from make_example_walk import JOINTS, bvh_text, smoothstep


def rest():
    return {name: [0.0, 0.0, 0.0] for name, _, _ in JOINTS}  # (z, x, y) degrees


def stand_wave(t):
    a = rest()
    breathe = math.sin(2 * math.pi * 0.25 * t)
    # arms hang down (the rest pose holds them out sideways along X)
    a["rShldr"][0], a["lShldr"][0] = 78.0, -78.0
    a["rForeArm"][2], a["lForeArm"][2] = 10.0, -10.0
    a["chest"][1] = 1.5 * breathe
    a["hip"][2] = 2.0 * math.sin(2 * math.pi * 0.15 * t)
    # the right arm rises and waves
    w = smoothstep((t - 1.0) / 0.5) * (1 - smoothstep((t - 3.1) / 0.5))
    a["rShldr"][0] = (1 - w) * 78.0 + w * -45.0
    a["rForeArm"][2] = (1 - w) * 10.0 + w * -(55.0 + 25.0 * math.sin(2 * math.pi * 2.0 * t))
    # the left arm reaches forward and up, then comes back down
    r = smoothstep((t - 3.4) / 0.8) * (1 - smoothstep((t - 4.8) / 0.8))
    a["lShldr"][0] = (1 - r) * -78.0 + r * -20.0
    a["lShldr"][2] = r * -70.0
    a["lForeArm"][2] = (1 - r) * -10.0 + r * -20.0
    root = (0.0, 95.0 + 0.3 * breathe, 0.0)
    return root, a


def hang_swing(t):
    a = rest()
    phase = 2 * math.pi * 0.5 * t
    s = math.sin(phase)
    # both arms overhead, hands a shoulder width apart
    a["rShldr"][0], a["lShldr"][0] = -82.0, 82.0
    a["rForeArm"][2], a["lForeArm"][2] = -5.0, 5.0
    # legs: a pendulum from the hips, knees bend on the back swing, toes pointed
    for side in ("r", "l"):
        a[side + "Thigh"][1] = -25.0 * s
        a[side + "Shin"][1] = 25.0 + 20.0 * math.sin(phase + 1.0)
        a[side + "Foot"][1] = 25.0
    # the body hangs still from the hands: a turn or shift of the pelvis would move the hands
    root = (0.0, 95.0, 0.0)
    return root, a


def main():
    which = sys.argv[1] if len(sys.argv) > 1 else ""
    if which not in ("stand", "hang"):
        sys.exit("usage: make_example_hang.py stand|hang")
    pose, seconds = (stand_wave, 6.0) if which == "stand" else (hang_swing, 4.0)
    print(bvh_text(pose, seconds))


if __name__ == "__main__":
    main()
