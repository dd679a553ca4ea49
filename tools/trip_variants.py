#!/usr/bin/env python3
"""Issue 16's trip statistics: randomized variants of examples/trip.toml, run by `tandem run`.

Each variant authors its own walk (tools/make_example_walk.py at a random speed), turns it to a
random heading and puts a ball of random size and mass on its path at a random distance and
lateral offset. It runs the scene with the protective controller and without it, and reports per
variant and in total:
  tripped   the ball switched the walker to dynamic control (K->D)
  fell      the character went down (summary.json's `fell`)
  hands     of the falls, the hands or forearms touched the ground before the head (or the head
            never did)
  head off  of the falls, the head did not hit the ground in the fall (not within 0.5 s of the
            hands' first touch; a head laid down later, rolling over at rest, is no hit)
  got up    the run ends under the walk, the pelvis back at >= 90 % of its height at the start
            (a kinematic clip standing upright: the trunk within 15 degrees by construction)

Usage: python3 tools/trip_variants.py build/release/apps/tandem [--variants 20] [--seed 1]
       [--out DIR] [--mocap ../shared/data/mocap] [--require 0.9]
With --require, exits 1 unless the falls' hands-first, head-off and got-up shares with the
protective controller each reach it (a test: ctest's trip_variants).
"""
import argparse
import contextlib
import csv
import io
import json
import math
import os
import random
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import make_example_walk  # noqa: E402


def author_walk(path, speed):
    """The project's procedural walk at `speed` [m/s], the stride length kept."""
    base_speed, base_hz = 110.0, 0.9
    make_example_walk.SPEED_CM = 100.0 * speed
    make_example_walk.STRIDE_HZ = base_hz * (100.0 * speed) / base_speed
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        make_example_walk.main()
    make_example_walk.SPEED_CM, make_example_walk.STRIDE_HZ = base_speed, base_hz
    with open(path, "w") as f:
        f.write(out.getvalue())


def scene_text(walk, getups, yaw, ball, protect):
    radius, mass, distance, lateral = ball
    # the walk heads along -Y in the world (the file's forward); the scene turns it by yaw
    x, y = lateral, -distance
    c, s = math.cos(yaw), math.sin(yaw)
    px, py = c * x - s * y, s * x + c * y
    # without the protective reflex the same controller takes the fall, limp
    protect_table = (
        '  [[character.controllers]]\n  name = "protect"\n  type = "protective"\n'
        f"  settle_time = 0.5\n  reach = {'true' if protect else 'false'}\n")
    clips = ", ".join(json.dumps(g) for g in getups)
    return f"""duration = 14.0

[[character]]
name = "walker"
motion = {json.dumps(walk)}
yaw = {yaw:.4f}
controller = "kd"
  [character.kd]
  alpha = 0.5
  [character.supervisor]
  start = "walk"
  [[character.controllers]]
  name = "walk"
  loop = true
  threshold = 0.5
{protect_table}  [[character.controllers]]
  name = "getup"
  clips = [{clips}]
  threshold = 0.8

[[object]]
name = "ball"
shape = "sphere"
radius = {radius:.3f}
mass = {mass:.2f}
position = [{px:.3f}, {py:.3f}, {radius:.3f}]
"""


def measure(out_dir):
    events = [json.loads(l) for l in open(os.path.join(out_dir, "events.jsonl"))]
    summary = json.load(open(os.path.join(out_dir, "summary.json")))
    walker = summary["characters"][0]
    switches = [e["detail"] for e in events if e["kind"] == "controller_switch"]
    hands = head = None
    for e in events:
        d = e["detail"]
        if e["kind"] != "contact_begin" or not d.endswith("touches ground"):
            continue
        if hands is None and (d.startswith("hand_") or d.startswith("forearm_")):
            hands = e["time_s"]
        if head is None and d.startswith("head "):
            head = e["time_s"]
    rows = list(csv.DictReader(open(os.path.join(out_dir, "metrics.csv"))))
    start, last = rows[0], rows[-1]
    got_up = (last["walker.controller"] == "walk" and float(last["walker.root_height_m"])
              >= 0.9 * float(start["walker.root_height_m"]))
    return {
        "head_off": hands is not None and (head is None or head > hands + 0.5),
        "tripped": any(s.startswith("K->D") for s in switches),
        "fell": bool(walker["fell"]),
        "hands_first": hands is not None and (head is None or hands < head),
        "got_up": got_up,
        "switches": len(switches),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("tandem")
    p.add_argument("--variants", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=None)
    p.add_argument("--mocap", default=os.path.join(HERE, "..", "..", "shared", "data", "mocap"))
    p.add_argument("--require", type=float, default=None)
    a = p.parse_args()
    mocap = os.path.abspath(a.mocap)
    getups = [os.path.join(mocap, f) for f in
              ("cmu_140_09_getup_30fps.bvh", "cmu_140_02_getup_prone_30fps.bvh")]
    for g in getups:
        if not os.path.exists(g):
            sys.exit(f"trip_variants: no get-up capture at {g} (give --mocap)")
    out = a.out or tempfile.mkdtemp(prefix="tandem-trips-")
    os.makedirs(out, exist_ok=True)
    rng = random.Random(a.seed)
    results = {True: [], False: []}
    print(f"{'#':>3} {'speed':>5} {'yaw':>6} {'r':>5} {'kg':>4} {'dist':>5} {'lat':>5}   "
          f"{'protect: trip fell hands head-off up':<37} {'limp: fell hands head-off':<22}")
    for i in range(a.variants):
        speed = rng.uniform(0.8, 1.4)
        yaw = rng.uniform(-math.pi, math.pi)
        ball = (rng.uniform(0.10, 0.18), rng.uniform(2.0, 5.0), rng.uniform(1.0, 2.0),
                rng.uniform(-0.12, 0.12))
        walk = os.path.join(out, f"walk_{i:02d}.bvh")
        author_walk(walk, speed)
        line = f"{i:3d} {speed:5.2f} {yaw:6.2f} {ball[0]:5.2f} {ball[1]:4.1f} {ball[2]:5.2f} " \
               f"{ball[3]:5.2f}  "
        for protect in (True, False):
            scene = os.path.join(out, f"trip_{i:02d}{'' if protect else '_noprotect'}.toml")
            with open(scene, "w") as f:
                f.write(scene_text(walk, getups, yaw, ball, protect))
            run_dir = scene[:-5]
            r = subprocess.run([a.tandem, "run", scene, "-o", run_dir, "--quiet"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"trip_variants: {scene}: {r.stderr.strip()}")
            m = measure(run_dir)
            results[protect].append(m)
            if protect:
                line += f" {m['tripped']:d}    {m['fell']:d}    {m['hands_first']:d}     " \
                        f"{m['head_off']:d}        {m['got_up']:d}          "
            else:
                line += f" {m['fell']:d}    {m['hands_first']:d}     {m['head_off']:d}"
        print(line, flush=True)

    def share(rows, key, of="fell"):
        base = [r for r in rows if r[of]]
        return sum(r[key] for r in base), len(base)

    on, off = results[True], results[False]
    h_on, n_on = share(on, "hands_first")
    h_off, n_off = share(off, "hands_first")
    g_on, _ = share(on, "got_up")
    k_on, _ = share(on, "head_off")
    k_off, _ = share(off, "head_off")
    print(f"tripped {sum(r['tripped'] for r in on)}/{len(on)}, fell {n_on}/{len(on)}")
    print(f"hands before head: {h_on}/{n_on} of the falls with the protective controller, "
          f"{h_off}/{n_off} without")
    print(f"head kept off the ground in the fall: {k_on}/{n_on} with it, {k_off}/{n_off} limp")
    print(f"got up and walked on: {g_on}/{n_on} of the falls")
    print(f"outputs in {out}")
    if a.require is not None:
        low = [name for name, k in (("hands first", h_on), ("head off", k_on), ("got up", g_on))
               if n_on == 0 or k < a.require * n_on]
        if low:
            sys.exit(f"trip_variants: under {a.require:.0%} of the falls: {', '.join(low)}")


if __name__ == "__main__":
    main()
