#!/usr/bin/env python3
"""Authors the LS hanging scenario's motions (examples/hang.toml), on the skeleton of
examples/walk_wave.bvh (tools/make_example_walk.py). Tandem's own motion, no capture data.

  stand_wave.bvh  the performer: stands on the floor, feet planted, 6 s; the right arm rises and
                  waves (1.0-3.6 s), then the left arm reaches forward and up and comes back down
                  (3.4-5.6 s).
  hang_swing.bvh  the example: hangs with both arms overhead, the legs swing forward and back
                  like a pendulum with the knees bending as they swing (period 2 s, 4 s long, the
                  last frame equals the first so it loops).

For examples/hang_follow.toml (the recognizer's phase drives q_exp):
  hang_wave.bvh        the example: hangs from the left hand; the right arm waves as in
                       stand_wave.bvh, on the same clock, and the legs tuck up while it is raised.
  stand_wave_late.bvh  the performer: stand_wave.bvh begun 1.5 s later and at 0.8 times its
                       tempo (standing still until then), 9 s.

Run: python3 tools/make_example_hang.py stand > examples/stand_wave.bvh
     python3 tools/make_example_hang.py hang > examples/hang_swing.bvh
     python3 tools/make_example_hang.py hang_wave > examples/hang_wave.bvh
     python3 tools/make_example_hang.py stand_late > examples/stand_wave_late.bvh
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
    w = wave_raise(t)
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


def wave_raise(t):
    """How far stand_wave's right arm is raised at t, 0 (down) to 1 (up, waving)."""
    return smoothstep((t - 1.0) / 0.5) * (1 - smoothstep((t - 3.1) / 0.5))


def hang_wave(t):
    a = rest()
    w = wave_raise(t)
    # the left arm overhead on the bar, the right one hanging down until it waves as in
    # stand_wave (the same angles on the same clock)
    a["lShldr"][0], a["lForeArm"][2] = 82.0, 5.0
    a["rShldr"][0] = (1 - w) * 78.0 + w * -45.0
    a["rForeArm"][2] = (1 - w) * 10.0 + w * -(55.0 + 25.0 * math.sin(2 * math.pi * 2.0 * t))
    # the legs hang with a small sway and tuck up (thighs forward, knees bent) while it waves
    for side in ("r", "l"):
        a[side + "Thigh"][1] = -8.0 * math.sin(2 * math.pi * 0.5 * t) - 70.0 * w
        a[side + "Shin"][1] = 10.0 + 80.0 * w
        a[side + "Foot"][1] = 20.0
    root = (0.0, 95.0, 0.0)
    return root, a


def stand_wave_late(t):
    return stand_wave(max(0.0, 0.8 * (t - 1.5)))


def main():
    motions = {
        "stand": (stand_wave, 6.0),
        "hang": (hang_swing, 4.0),
        "hang_wave": (hang_wave, 6.0),
        "stand_late": (stand_wave_late, 9.0),
    }
    which = sys.argv[1] if len(sys.argv) > 1 else ""
    if which not in motions:
        sys.exit("usage: make_example_hang.py " + "|".join(motions))
    print(bvh_text(*motions[which]))


if __name__ == "__main__":
    main()
