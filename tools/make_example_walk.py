#!/usr/bin/env python3
"""Authors examples/walk_wave.bvh: a procedural humanoid that walks forward and waves.

Tandem's own example motion (no capture data). A 22-joint skeleton with CMU-style names, in
centimetres, Y up as BVH files are; 30 fps, 4 s. The walk's feet rest flat on the floor through
each stance and swing between footfalls, the legs reaching them by a two-bone solve (hip sway and
bob, counter-swinging arms); in the last 1.5 s the right arm rises and waves.
Run: python3 tools/make_example_walk.py > examples/walk_wave.bvh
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


# --- small 3x3 rotation helpers (row-major lists) ---------------------------------------------
def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_t(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def rot_x(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def rot_y(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def zxy(angles):
    """The rotation of BVH channels Zrotation Xrotation Yrotation: Rz Rx Ry."""
    return mat_mul(rot_z(angles[0]), mat_mul(rot_x(angles[1]), rot_y(angles[2])))


def euler_zxy(r):
    """(z, x, y) degrees of a rotation Rz Rx Ry."""
    x = math.asin(max(-1.0, min(1.0, r[2][1])))
    y = math.atan2(-r[2][0], r[2][2])
    z = math.atan2(-r[0][1], r[1][1])
    return [math.degrees(z), math.degrees(x), math.degrees(y)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def scale(a, k):
    return [a[i] * k for i in range(3)]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    return math.sqrt(dot(a, a))


def unit(a):
    return scale(a, 1.0 / norm(a))


def frame(lateral, down, forward):
    """The rotation taking the rest axes X (lateral), -Y (down the bone), Z (forward) to these."""
    up = scale(down, -1.0)
    return [[lateral[i], up[i], forward[i]] for i in range(3)]


# --- the gait ---------------------------------------------------------------------------------
# A walk whose feet stand: each foot rests flat on the floor for STANCE of the cycle (its heel
# rising about the toe joint at the end), swings to its next footfall, and the legs reach their
# feet by a two-bone solve from the hips. What a simulated character can walk on: its feet bear
# it where they rest, as a performer's would.
CYCLE = 1.0 / STRIDE_HZ          # [s] one stride of each foot
STANCE = 0.62                    # share of the cycle a foot rests
STRIDE = SPEED_CM * CYCLE        # [cm] travel of one cycle
THIGH, SHIN = 43.0, 42.0         # [cm] the skeleton's
TOE = (0.0, -6.0, 13.0)          # [cm] ankle to toe joint at rest
CLEARANCE = 7.0                  # [cm] the swinging toe's height at mid swing
HEEL_RISE = 25.0                 # [deg] the heel's lift about the toe at push-off


def foot_state(side_phase, footfall):
    """Where the foot's toe joint is and its pitch [deg] (+ raises the heel), at the side's phase
    in [0, 1) (0: the foot lands flat), and its footfall z [cm] of this stance."""
    if side_phase < STANCE:
        s = side_phase / STANCE
        lift = HEEL_RISE * smoothstep((s - 0.7) / 0.3)
        return [0.0, 0.0, footfall], lift
    u = (side_phase - STANCE) / (1 - STANCE)  # swing, to the next footfall a stride on
    z = footfall + STRIDE * smoothstep(u)
    y = CLEARANCE * math.sin(math.pi * u)
    lift = HEEL_RISE * (1 - smoothstep(u / 0.6))
    return [0.0, y, z], lift


def leg_angles(hip_w, pelvis_r, toe_w, lift, lateral):
    """Local (z, x, y) angles of thigh, shin and foot putting the toe joint at toe_w with the
    heel lifted by `lift` degrees, the knee bending forward."""
    foot_r = rot_x(-lift)  # a flat foot is the rest orientation; the heel up turns it about X
    ankle = sub(toe_w, mat_vec(foot_r, list(TOE)))
    reach = sub(ankle, hip_w)
    d = min(norm(reach), THIGH + SHIN - 0.05)
    down = unit(reach)
    forward = unit(sub([0.0, 0.0, 1.0], scale(down, down[2])))
    bend = math.acos(max(-1.0, min(1.0, (THIGH ** 2 + d ** 2 - SHIN ** 2) / (2 * THIGH * d))))
    knee = add(hip_w, scale(add(scale(down, math.cos(bend)), scale(forward, math.sin(bend))),
                            THIGH))
    ankle = add(hip_w, scale(down, d))
    lateral_axis = unit(cross(forward, down))
    thigh_down = unit(sub(knee, hip_w))
    shin_down = unit(sub(ankle, knee))
    thigh_w = frame(lateral_axis, thigh_down, unit(cross(thigh_down, lateral_axis)))
    shin_w = frame(lateral_axis, shin_down, unit(cross(shin_down, lateral_axis)))
    return (euler_zxy(mat_mul(mat_t(pelvis_r), thigh_w)),
            euler_zxy(mat_mul(mat_t(thigh_w), shin_w)),
            euler_zxy(mat_mul(mat_t(shin_w), foot_r)))


def pose(t):
    """Per joint (z, x, y) Euler angles in degrees, and the root position."""
    phase = 2 * math.pi * STRIDE_HZ * t
    s, c = math.sin(phase), math.cos(phase)
    angles = {name: [0.0, 0.0, 0.0] for name, _, _ in JOINTS}
    # the pelvis: steady forward, a little sway and a bob that peaks in each mid-stance
    root = [2.0 * c, 87.0 + 1.5 * math.cos(2 * phase - 2 * math.pi * STANCE), SPEED_CM * t]
    angles["hip"][2] = 4.0 * s
    angles["hip"][0] = 2.0 * c
    pelvis_r = zxy(angles["hip"])
    # the legs: the right foot lands at phase 0, the left half a cycle later; a foot rests where
    # the body will be over it half way through its stance
    for side, offset, hip_offset in (("r", 0.0, (-9.0, -4.0, 0.0)), ("l", 0.5, (9.0, -4.0, 0.0))):
        cycle = t / CYCLE + offset
        side_phase = cycle - math.floor(cycle)
        start = math.floor(cycle) - offset  # the cycle's landing time, in cycles
        footfall = SPEED_CM * (start + 0.5 * STANCE) * CYCLE + TOE[2] - 4.0
        toe, lift = foot_state(side_phase, footfall)
        toe[0] = hip_offset[0] * 1.05
        hip_w = add(root, mat_vec(pelvis_r, list(hip_offset)))
        thigh, shin, foot = leg_angles(hip_w, pelvis_r, toe, lift, hip_offset[0])
        angles[side + "Thigh"], angles[side + "Shin"], angles[side + "Foot"] = thigh, shin, foot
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
    # wave: the right arm lifts, then the forearm swings side to side
    w = smoothstep((t - 2.4) / 0.4)
    angles["rShldr"][0] = (1 - w) * angles["rShldr"][0] + w * -50.0
    angles["rShldr"][2] *= 1 - w
    angles["rForeArm"][2] = (1 - w) * angles["rForeArm"][2] + w * -(60.0 + 25.0 * math.sin(
        2 * math.pi * 2.0 * t))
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
