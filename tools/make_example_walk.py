#!/usr/bin/env python3
"""Authors examples/walk_wave.bvh: a procedural humanoid that walks forward and waves.

Tandem's own example motion (no capture data). A 22-joint skeleton with CMU-style names, in
centimetres, Y up as BVH files are; 30 fps, 4 s. The walk is a sinusoidal gait (hip sway and
bob, thigh swing, knee bend on the swing phase, counter-swinging arms); in the last 1.5 s the
right arm rises and waves. Run: python3 tools/make_example_walk.py > examples/walk_wave.bvh
"""
import math

FPS = 30
SECONDS = 4.0
STRIDE_HZ = 0.9          # full gait cycles per second
SPEED_CM = 110.0         # forward speed [cm/s], along +Z (the file's forward)

# name, parent, offset (cm, Y up), has End Site offset
JOINTS = [
    ("hip", None, (0, 95, 0)),
    ("abdomen", "hip", (0, 10, 0)),
    ("chest", "abdomen", (0, 18, 0)),
    ("neck", "chest", (0, 22, 0)),
    ("head", "neck", (0, 8, 0)),
    ("rCollar", "chest", (-3, 18, 0)),
    ("rShldr", "rCollar", (-14, 0, 0)),
    ("rForeArm", "rShldr", (-28, 0, 0)),
    ("rHand", "rForeArm", (-25, 0, 0)),
    ("lCollar", "chest", (3, 18, 0)),
    ("lShldr", "lCollar", (14, 0, 0)),
    ("lForeArm", "lShldr", (28, 0, 0)),
    ("lHand", "lForeArm", (25, 0, 0)),
    ("rThigh", "hip", (-9, -4, 0)),
    ("rShin", "rThigh", (0, -43, 0)),
    ("rFoot", "rShin", (0, -42, 0)),
    ("rToe", "rFoot", (0, -6, 13)),
    ("lThigh", "hip", (9, -4, 0)),
    ("lShin", "lThigh", (0, -43, 0)),
    ("lFoot", "lShin", (0, -42, 0)),
    ("lToe", "lFoot", (0, -6, 13)),
]
END_SITES = {"head": (0, 16, 0), "rHand": (-18, 0, 0), "lHand": (18, 0, 0),
             "rToe": (0, 0, 6), "lToe": (0, 0, 6)}
ORDER = ("Zrotation", "Xrotation", "Yrotation")


def children(name):
    return [j for j in JOINTS if j[1] == name]


def hierarchy(joint, depth, out):
    name, parent, offset = joint
    pad = "\t" * depth
    out.append(f"{pad}{'ROOT' if parent is None else 'JOINT'} {name}")
    out.append(f"{pad}{{")
    out.append(f"{pad}\tOFFSET {offset[0]:.2f} {offset[1]:.2f} {offset[2]:.2f}")
    channels = ("Xposition", "Yposition", "Zposition") + ORDER if parent is None else ORDER
    out.append(f"{pad}\tCHANNELS {len(channels)} {' '.join(channels)}")
    for child in children(name):
        hierarchy(child, depth + 1, out)
    if name in END_SITES:
        e = END_SITES[name]
        out += [f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {e[0]:.2f} {e[1]:.2f} {e[2]:.2f}",
                f"{pad}\t}}"]
    out.append(f"{pad}}}")


def smoothstep(x):
    x = min(max(x, 0.0), 1.0)
    return x * x * (3 - 2 * x)


def pose(t):
    """Per joint (z, x, y) Euler angles in degrees, and the root position."""
    phase = 2 * math.pi * STRIDE_HZ * t
    s, c = math.sin(phase), math.cos(phase)
    angles = {name: [0.0, 0.0, 0.0] for name, _, _ in JOINTS}
    # legs: thighs swing about X, knees bend only while the leg swings forward
    for side, sign in (("r", 1.0), ("l", -1.0)):
        swing = sign * s
        angles[side + "Thigh"][1] = -28.0 * swing
        angles[side + "Shin"][1] = 55.0 * max(0.0, sign * math.sin(phase + 1.2)) ** 1.5
        angles[side + "Foot"][1] = -10.0 * swing
    # arms hang down (collar frame points along X) and counter-swing the legs
    angles["rShldr"][0] = 75.0
    angles["lShldr"][0] = -75.0
    angles["rShldr"][2] = 20.0 * s
    angles["lShldr"][2] = 20.0 * s
    angles["rForeArm"][2] = 15.0
    angles["lForeArm"][2] = -15.0
    # torso: counter-rotation and a little lean
    angles["abdomen"][1] = 4.0
    angles["chest"][2] = -6.0 * s
    angles["hip"][2] = 5.0 * s
    angles["hip"][0] = 3.0 * c
    # wave: the right arm lifts, then the forearm swings side to side
    w = smoothstep((t - 2.4) / 0.4)
    angles["rShldr"][0] = (1 - w) * angles["rShldr"][0] + w * -50.0
    angles["rShldr"][2] *= 1 - w
    angles["rForeArm"][2] = (1 - w) * angles["rForeArm"][2] + w * -(60.0 + 25.0 * math.sin(
        2 * math.pi * 2.0 * t))
    root = (2.0 * c, 95.0 + 2.5 * math.cos(2 * phase), SPEED_CM * t)
    return root, angles


def bvh_text(pose_at, seconds):
    """The BVH of this skeleton playing pose_at(t) -> (root position, angles) for `seconds`."""
    out = ["HIERARCHY"]
    hierarchy(JOINTS[0], 0, out)
    frames = int(seconds * FPS) + 1
    out += ["MOTION", f"Frames: {frames}", f"Frame Time: {1.0 / FPS:.7f}"]
    for f in range(frames):
        root, angles = pose_at(f / FPS)
        values = list(root)
        for name, _, _ in JOINTS:
            values += angles[name]
        # root position channels add to the root OFFSET: write the motion relative to it
        values[1] -= JOINTS[0][2][1]
        out.append(" ".join(f"{v:.4f}" for v in values))
    return "\n".join(out)


def main():
    print(bvh_text(pose, SECONDS))


if __name__ == "__main__":
    main()
