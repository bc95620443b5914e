#!/usr/bin/env python3
"""Writes the robot models of this directory: hrp2, pendulum, planar2, tree (.urdf + .actuators.toml),
and hrp2's collision capsules (hrp2.collision.toml).

Every number of hrp2 is either a published figure of HRP-2 (marked pub in README.md) or an estimate
whose reasoning is in README.md; this script is the single place where they are typed, so the URDF,
the sidecar and the README table stay consistent. Run:  /usr/bin/python3 robots/make_models.py
Then check:  /usr/bin/python3 robots/check_models.py
"""
import math
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
D2R = math.pi / 180.0


def fmt(v):
    """~6 significant digits, no '-0'."""
    if abs(v) < 1e-15:
        return "0"
    s = "%.6g" % v
    return s


def vec(v):
    return " ".join(fmt(x) for x in v)


def box_inertia(m, sx, sy, sz):
    """Inertia about the COM of a solid box of sizes sx, sy, sz (m), axes along the box edges."""
    return np.diag([m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0,
                    m * (sx * sx + sy * sy) / 12.0])


def rot_rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


class Urdf:
    def __init__(self, name, comment):
        self.name = name
        self.comment = comment
        self.items = []  # (kind, text)

    def link(self, name, mass=None, com=(0, 0, 0), I=None, note=None, irpy=(0, 0, 0), visuals=()):
        """visuals: (geometry element, origin xyz, material name) each, drawing only (no dynamics)."""
        lines = []
        if note:
            lines.append("  <!-- %s -->" % note)
        if mass is None and not visuals:
            lines.append('  <link name="%s"/>' % name)
        else:
            lines.append('  <link name="%s">' % name)
            if mass is not None:
                I = np.asarray(I, dtype=float)
                lines.append("    <inertial>")
                lines.append('      <origin xyz="%s" rpy="%s"/>' % (vec(com), vec(irpy)))
                lines.append('      <mass value="%s"/>' % fmt(mass))
                lines.append('      <inertia ixx="%s" ixy="%s" ixz="%s" iyy="%s" iyz="%s" izz="%s"/>'
                             % tuple(fmt(x) for x in (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])))
                lines.append("    </inertial>")
            for geometry, xyz, material in visuals:
                lines.append("    <visual>")
                lines.append('      <origin xyz="%s" rpy="0 0 0"/>' % vec(xyz))
                lines.append("      <geometry>%s</geometry>" % geometry)
                lines.append('      <material name="%s"/>' % material)
                lines.append("    </visual>")
            lines.append("  </link>")
        self.items.append("\n".join(lines))

    def material(self, name, rgba):
        self.items.append('  <material name="%s"><color rgba="%s"/></material>' % (name, vec(rgba)))

    def joint(self, name, parent, child, xyz, axis=None, rpy=(0, 0, 0), lower=None, upper=None,
              velocity=None, effort=None, friction=0.0, damping=0.0, jtype="revolute", note=None):
        lines = []
        if note:
            lines.append("  <!-- %s -->" % note)
        lines.append('  <joint name="%s" type="%s">' % (name, jtype))
        lines.append('    <parent link="%s"/>' % parent)
        lines.append('    <child link="%s"/>' % child)
        lines.append('    <origin xyz="%s" rpy="%s"/>' % (vec(xyz), vec(rpy)))
        if jtype != "fixed":
            lines.append('    <axis xyz="%s"/>' % vec(axis))
            lines.append('    <limit lower="%s" upper="%s" velocity="%s" effort="%s"/>'
                         % (fmt(lower), fmt(upper), fmt(velocity), fmt(effort)))
            lines.append('    <dynamics damping="%s" friction="%s"/>' % (fmt(damping), fmt(friction)))
        lines.append("  </joint>")
        self.items.append("\n".join(lines))

    def section(self, title):
        self.items.append("\n  <!-- ===== %s ===== -->" % title)

    def write(self, path):
        with open(path, "w") as f:
            f.write('<?xml version="1.0"?>\n')
            f.write("<!--\n%s\n-->\n" % self.comment)
            f.write('<robot name="%s">\n' % self.name)
            f.write("\n".join(self.items))
            f.write("\n</robot>\n")


def write_toml(path, header, urdf, rows):
    """rows: list of (joint, dict(gear_ratio, torque_constant, winding_resistance, stall_torque,
    no_load_speed), comment)."""
    with open(path, "w") as f:
        for line in header.strip("\n").split("\n"):
            f.write(("# " + line).rstrip() + "\n")
        f.write("\n[robot]\nurdf = \"%s\"\n" % urdf)
        for name, a, note in rows:
            f.write("\n")
            if note:
                f.write("# %s\n" % note)
            f.write("[joints.%s]\n" % name)
            f.write("gear_ratio = %s\n" % float_toml(a["gear_ratio"]))
            f.write("torque_constant = %s\n" % float_toml(a["torque_constant"]))
            f.write("winding_resistance = %s\n" % float_toml(a["winding_resistance"]))
            f.write("stall_torque = %s\n" % float_toml(a["stall_torque"]))
            f.write("no_load_speed = %s\n" % float_toml(a["no_load_speed"]))


def float_toml(v):
    s = fmt(v)
    if "e" not in s and "." not in s:
        s += ".0"
    return s


# ----------------------------------------------------------------------------------------------
# HRP-2
# ----------------------------------------------------------------------------------------------

# Published (README.md, pub): limits in degrees, velocity in deg/s, gear ratios.
# For joints with mirrored limits the RIGHT side is given; the left is (-upper, -lower).
LEG = [  # name suffix, axis, right [lo, hi], mirrored?, vel deg/s, ratio
    ("hip yaw", (0, 0, 1), (-45, 30), True, 200, 384),
    ("hip roll", (1, 0, 0), (-35, 20), True, 220, 240),
    ("hip pitch", (0, 1, 0), (-125, 42), False, 250, 180),
    ("knee", (0, 1, 0), (-2, 150), False, 230, 200),
    ("ankle pitch", (0, 1, 0), (-75, 42), False, 290, 180),
    ("ankle roll", (1, 0, 0), (-20, 35), True, 520, 100),
]
ARM = [
    ("shoulder pitch", (0, 1, 0), (-180, 60), False, 240, 219),
    ("shoulder roll", (1, 0, 0), (-95, 10), True, 140, 231),
    ("shoulder yaw", (0, 0, 1), (-92, 92), False, 240, 267),
    ("elbow", (0, 1, 0), (-137, 2), False, 130, 250),
    ("wrist yaw", (0, 0, 1), (-92, 92), False, 270, 145),
    ("wrist pitch", (0, 1, 0), (-92, 92), False, 180, 350),
    ("gripper", (1, 0, 0), (-57, 57), False, 330, 200),  # axis x: our choice (README)
]
CHEST = [("chest yaw", (0, 0, 1), (-45, 45), False, 250, 208),
         ("chest pitch", (0, 1, 0), (-5, 60), False, 140, 382)]
HEAD = [("head yaw", (0, 0, 1), (-45, 45), False, 390, 100),
        ("head pitch", (0, 1, 0), (-30, 45), False, 390, 100)]

# Motor classes (estimates, README "Actuators"): torque constant (N·m/A at the motor), winding
# resistance (Ω), peak current (A) the driver allows, reduction efficiency, input-side dry friction
# (N·m at the motor shaft: motor brushes/bearings + harmonic-drive wave generator).
ETA = 0.7
MOTOR = {
    "150W": dict(kt=0.065, R=1.1, ipk=33.0, fric=0.007),
    "90W": dict(kt=0.065, R=1.5, ipk=16.0, fric=0.007),
    "40W": dict(kt=0.065, R=3.5, ipk=6.0, fric=0.004),
    "20W": dict(kt=0.025, R=2.3, ipk=3.0, fric=0.002),
}
LEG_MOTOR = ["40W", "90W", "150W", "150W", "150W", "150W"]
ARM_MOTOR = ["40W", "40W", "40W", "40W", "20W", "20W", "20W"]
CHEST_MOTOR = ["90W", "90W"]
HEAD_MOTOR = ["20W", "20W"]
# Published peak torques (N·m) that override k_t·I·N·η: chest yaw, chest pitch, head (both).
PUBLISHED_TORQUE = {"CHEST_JOINT0": 151.0, "CHEST_JOINT1": 279.0, "HEAD_JOINT0": 9.6, "HEAD_JOINT1": 9.6}
NO_LOAD_FACTOR = 1.5  # no_load_speed = 1.5 × published velocity limit (README "Actuators")

# Geometry (m). Published: hip y, thigh, shank, ankle→sole, waist→chest, chest→head, arm segments.
HIP_Y = 0.095
HIP_Z = 0.0          # hip joints at the waist-origin height (gives the published 0.649 m)
THIGH = 0.30
SHANK = 0.30
ANKLE_TO_SOLE = 0.105
WAIST_TO_CHEST = (0.032, 0.0, 0.351)
CHEST_TO_HEAD = (-0.007, 0.0, 0.297)
SHOULDER = (0.008, 0.25, 0.18)   # estimate, in the chest (CHEST_LINK1) frame, left side (+y)
UPPER_ARM = 0.25
FOREARM = 0.25
WRIST_TO_GRIPPER = 0.05          # estimate: gripper hinge 5 cm below the wrist point

# Link masses (kg), COM in the link frame and the solid box (sizes x, y, z) the inertia comes from.
# For left/right links the COM is given for the LEFT side; the right side mirrors y.
LINKS = {
    "BODY": (11.0, (-0.01, 0.0, 0.12), (0.22, 0.26, 0.26), "waist: hip-yaw motors, pelvis frame, batteries"),
    "CHEST_LINK0": (0.5, (0.0, 0.0, 0.0), (0.08, 0.08, 0.06), "chest yaw-pitch bracket"),
    "CHEST_LINK1": (17.0, (-0.03, 0.0, 0.16), (0.26, 0.36, 0.34), "chest: computers, backpack, chest motors"),
    "HEAD_LINK0": (0.3, (0.0, 0.0, 0.0), (0.05, 0.05, 0.05), "neck yaw-pitch bracket"),
    "HEAD_LINK1": (2.2, (0.01, 0.0, 0.10), (0.16, 0.16, 0.18), "head: cameras"),
    "LEG_LINK0": (0.5, (0.0, 0.0, 0.02), (0.08, 0.08, 0.08), "hip yaw-roll bracket"),
    "LEG_LINK1": (0.5, (0.0, 0.0, 0.0), (0.08, 0.08, 0.08), "hip roll-pitch cross, hip roll motor"),
    "LEG_LINK2": (3.7, (0.0, 0.0, -0.12), (0.11, 0.11, 0.30), "thigh: hip pitch and knee motors"),
    "LEG_LINK3": (2.5, (0.0, 0.0, -0.12), (0.10, 0.10, 0.30), "shank: ankle motors"),
    "LEG_LINK4": (0.4, (0.0, 0.0, 0.0), (0.07, 0.07, 0.07), "ankle pitch-roll cross"),
    "LEG_LINK5": (1.5, (0.015, 0.0125, -0.075), (0.19, 0.115, 0.06), "foot: force sensor, sole plate"),
    "ARM_LINK0": (0.5, (0.0, 0.0, 0.0), (0.08, 0.08, 0.08), "shoulder pitch-roll bracket"),
    "ARM_LINK1": (0.4, (0.0, 0.0, 0.0), (0.07, 0.07, 0.07), "shoulder roll-yaw bracket"),
    "ARM_LINK2": (1.5, (0.0, 0.0, -0.12), (0.08, 0.08, 0.25), "upper arm: elbow motor"),
    "ARM_LINK3": (1.0, (0.0, 0.0, -0.11), (0.07, 0.07, 0.25), "forearm: wrist motors"),
    "ARM_LINK4": (0.3, (0.0, 0.0, 0.0), (0.05, 0.05, 0.05), "wrist yaw-pitch bracket"),
    "ARM_LINK5": (0.5, (0.0, 0.0, -0.05), (0.09, 0.05, 0.10), "hand (palm), gripper motor"),
    "ARM_LINK6": (0.2, (0.0, 0.0, -0.04), (0.03, 0.04, 0.08), "gripper finger"),
}


# Visuals (drawing only, robots/README.md "Visuals"): the trunk, head, brackets, feet and hands are
# their inertia boxes (LINKS) at their COM, so a foot's box bottom is its sole plane and its
# outline the contact sole of studies/kick.toml; thigh, shank, upper arm and forearm are cylinders
# from their joint to the next one with the radius of their collision capsule. Colours per limb.
MATERIALS = [("trunk", (0.72, 0.74, 0.78, 1)), ("head", (0.9, 0.9, 0.92, 1)), ("bracket", (0.35, 0.35, 0.4, 1)),
             ("right_leg", (0.8, 0.36, 0.3, 1)), ("left_leg", (0.3, 0.5, 0.82, 1)),
             ("right_arm", (0.88, 0.6, 0.3, 1)), ("left_arm", (0.35, 0.7, 0.55, 1))]
LIMB_CYLINDERS = {"LEG_LINK2": THIGH, "LEG_LINK3": SHANK, "ARM_LINK2": UPPER_ARM, "ARM_LINK3": FOREARM}
BRACKETS = {"CHEST_LINK0", "HEAD_LINK0", "LEG_LINK0", "LEG_LINK1", "LEG_LINK4", "ARM_LINK0", "ARM_LINK1",
            "ARM_LINK4"}


def link_visuals(key, side, limb):
    """The visuals of LINKS[key] on `side` (+1 left, -1 right), in material `limb` (brackets grey)."""
    _, com, size, _ = LINKS[key]
    material = "bracket" if key in BRACKETS else limb
    if key in LIMB_CYLINDERS:
        length = LIMB_CYLINDERS[key]
        return [('<cylinder radius="%s" length="%s"/>' % (fmt(size[0] / 2.0), fmt(length)), (0, 0, -length / 2.0),
                 material)]
    return [('<box size="%s"/>' % vec(size), (com[0], com[1] * side, com[2]), material)]


def mirror(lim):
    return (-lim[1], -lim[0])


def actuator(jname, motor, ratio, vel_dps):
    m = MOTOR[motor]
    stall = m["kt"] * m["ipk"] * ratio * ETA
    if jname in PUBLISHED_TORQUE:
        stall = PUBLISHED_TORQUE[jname]
    return dict(gear_ratio=float(ratio), torque_constant=m["kt"], winding_resistance=m["R"],
                stall_torque=float(fmt(stall)), no_load_speed=float(fmt(NO_LOAD_FACTOR * vel_dps * D2R))), \
        float(fmt(m["fric"] * ratio))


def hrp2():
    u = Urdf("HRP2", """  HRP-2-like humanoid for motopt, written by robots/make_models.py (do not edit by hand).
  Not the real HRP-2 CAD model (not public): published figures of HRP-2 plus estimates, each
  documented in robots/README.md.
  Frames: x forward, y left, z up. Root link BODY = waist. At q = 0 the robot stands straight, legs
  and arms hanging straight down. Foot frame (LEG_LINK5) at the ankle; sole plane 0.105 m below it.
  Units: m, kg, kg m^2, rad, rad/s, N m. damping = viscous uv (unknown in the paper: 0),
  friction = dry ud (estimate).  Actuator data: hrp2.actuators.toml.""")
    acts = []

    def add_link(name, key, side, limb):
        m, com, size, note = LINKS[key]
        com = (com[0], com[1] * side, com[2])
        u.link(name, m, com, box_inertia(m, *size), note + " (%.3g kg)" % m, visuals=link_visuals(key, side, limb))

    def add_joint(jname, parent, child, xyz, spec, side, motor):
        label, axis, lim, mirrored, vel, ratio = spec
        if mirrored and side > 0:
            lim = mirror(lim)
        a, ud = actuator(jname, motor, ratio, vel)
        u.joint(jname, parent, child, xyz, axis, lower=lim[0] * D2R, upper=lim[1] * D2R,
                velocity=vel * D2R, effort=a["stall_torque"], friction=ud, damping=0.0,
                note="%s: [%g, %g] deg, %g deg/s, ratio %g" % (label, lim[0], lim[1], vel, ratio))
        acts.append((jname, a, "%s, %s motor class" % (label, motor) +
                     (", published torque limit" if jname in PUBLISHED_TORQUE else "")))

    u.section("materials (drawing only)")
    for name, rgba in MATERIALS:
        u.material(name, rgba)
    u.section("waist")
    add_link("BODY", "BODY", 1, "trunk")

    for prefix, side in (("RLEG", -1), ("LLEG", 1)):
        u.section(prefix)
        offs = [(0, side * HIP_Y, HIP_Z), (0, 0, 0), (0, 0, 0), (0, 0, -THIGH), (0, 0, -SHANK), (0, 0, 0)]
        for i in range(6):
            parent = "BODY" if i == 0 else "%s_LINK%d" % (prefix, i - 1)
            add_joint("%s_JOINT%d" % (prefix, i), parent, "%s_LINK%d" % (prefix, i), offs[i], LEG[i], side,
                      LEG_MOTOR[i])
            add_link("%s_LINK%d" % (prefix, i), "LEG_LINK%d" % i, side, ("left" if side > 0 else "right") + "_leg")

    u.section("CHEST")
    add_joint("CHEST_JOINT0", "BODY", "CHEST_LINK0", WAIST_TO_CHEST, CHEST[0], 1, CHEST_MOTOR[0])
    add_link("CHEST_LINK0", "CHEST_LINK0", 1, "trunk")
    add_joint("CHEST_JOINT1", "CHEST_LINK0", "CHEST_LINK1", (0, 0, 0), CHEST[1], 1, CHEST_MOTOR[1])
    add_link("CHEST_LINK1", "CHEST_LINK1", 1, "trunk")

    u.section("HEAD")
    add_joint("HEAD_JOINT0", "CHEST_LINK1", "HEAD_LINK0", CHEST_TO_HEAD, HEAD[0], 1, HEAD_MOTOR[0])
    add_link("HEAD_LINK0", "HEAD_LINK0", 1, "head")
    add_joint("HEAD_JOINT1", "HEAD_LINK0", "HEAD_LINK1", (0, 0, 0), HEAD[1], 1, HEAD_MOTOR[1])
    add_link("HEAD_LINK1", "HEAD_LINK1", 1, "head")

    for prefix, side in (("RARM", -1), ("LARM", 1)):
        u.section(prefix)
        offs = [(SHOULDER[0], side * SHOULDER[1], SHOULDER[2]), (0, 0, 0), (0, 0, 0), (0, 0, -UPPER_ARM),
                (0, 0, -FOREARM), (0, 0, 0), (0, 0, -WRIST_TO_GRIPPER)]
        for i in range(7):
            parent = "CHEST_LINK1" if i == 0 else "%s_LINK%d" % (prefix, i - 1)
            add_joint("%s_JOINT%d" % (prefix, i), parent, "%s_LINK%d" % (prefix, i), offs[i], ARM[i], side,
                      ARM_MOTOR[i])
            add_link("%s_LINK%d" % (prefix, i), "ARM_LINK%d" % i, side, ("left" if side > 0 else "right") + "_arm")

    u.write(os.path.join(HERE, "hrp2.urdf"))
    order = ["RLEG", "LLEG", "CHEST", "HEAD", "RARM", "LARM"]
    acts.sort(key=lambda r: (order.index(r[0].split("_")[0]), r[0]))
    write_toml(os.path.join(HERE, "hrp2.actuators.toml"), """
Actuator sidecar of hrp2.urdf, written by robots/make_models.py (do not edit by hand).
Units: gear_ratio (-), torque_constant N·m/A at the motor shaft, winding_resistance Ω (R_j of
eq. (20)), stall_torque N·m at the joint and no_load_speed rad/s at the joint: the two intercepts
of the linear torque–speed line of eq. (14), through (q̇ = 0, u = stall_torque) and
(q̇ = no_load_speed, u = 0).
Sources (details in README.md):
  gear_ratio       published (README.md)
  torque_constant  published 0.065 N·m/A; 0.025 estimated for the small head/wrist/gripper motors
  winding_resistance  estimated from Maxon motors of the class: 150 W 1.1 Ω, 90 W 1.5 Ω,
                   40 W 3.5 Ω, 20 W 2.3 Ω
  stall_torque     k_t · I_peak · gear_ratio · 0.7 (I_peak: 150 W 33 A, 90 W 16 A, 40 W 6 A,
                   20 W 3 A), except chest (151, 279 N·m) and head (9.6 N·m): published.
                   Classes: hip yaw 40 W, hip roll 90 W, leg pitch joints and ankle roll 150 W,
                   chest 90 W, shoulders and elbow 40 W, wrist, gripper and head 20 W.
                   Equal to the URDF <limit effort>.
  no_load_speed    1.5 × the published velocity limit (so the limit is reachable at 1/3 of stall)
""", "hrp2.urdf", acts)
    caps, pairs = hrp2_capsules()
    write_collision_toml(os.path.join(HERE, "hrp2.collision.toml"), """
Collision capsules of hrp2.urdf, written by robots/make_models.py (do not edit by hand); read by
[constraints.self_collision] capsules = "…/hrp2.collision.toml" (src/problem/README.md, M19a).
A capsule is every point within `radius` (m) of the segment a–b (m, in the frame of `link`).
Sizes (robots/README.md, "Collision capsules"): thigh, shank, upper arm and forearm join their
joints, radius half their box's side; waist, chest, foot and hand lie inside their boxes (the
hand's down to the closed gripper finger). `pairs`: the pairs a case uses unless it lists its own.
""", caps, pairs)


# Collision capsules (README "Collision capsules (`hrp2.collision.toml`)"): each the points within a
# radius of a segment a-b in its link's frame. Limbs (thigh, shank, upper arm, forearm): the segment
# joins the link's joint to the next joint (the geometry above), the radius is half the side of the
# link's box cross-section (LINKS). Trunk (waist, chest), foot and hand: the segment runs along the
# box's longest side through its centre and ends one radius inside its faces, the radius is half
# its shortest side, so the capsule lies inside the box (the hand's box extended down to the
# closed gripper finger). Left side given; the right mirrors y.


def box_capsule(key, long_axis, extra_low=0.0):
    """Capsule inscribed in LINKS[key]'s box: along `long_axis` (0, 1, 2), radius half the shortest
    side; `extra_low` lengthens the box downward (z) by that much."""
    _, com, size, _ = LINKS[key]
    size = list(size)
    centre = list(com)
    if extra_low:
        size[2] += extra_low
        centre[2] -= extra_low / 2.0
    r = min(size) / 2.0
    a, b = list(centre), list(centre)
    a[long_axis] -= size[long_axis] / 2.0 - r
    b[long_axis] += size[long_axis] / 2.0 - r
    return a, b, r


def hrp2_capsules():
    finger = LINKS["ARM_LINK6"]
    # The finger's box bottom below the palm box's: hinge 0.05 below the wrist, finger box 0.08 long.
    palm_bottom = LINKS["ARM_LINK5"][1][2] - LINKS["ARM_LINK5"][2][2] / 2.0
    finger_bottom = -WRIST_TO_GRIPPER + finger[1][2] - finger[2][2] / 2.0
    caps = [("waist", "BODY") + box_capsule("BODY", 1), ("chest", "CHEST_LINK1") + box_capsule("CHEST_LINK1", 1)]
    for side, sign in (("l", 1), ("r", -1)):
        def mirrored(a, b, r):
            return (a[0], sign * a[1], a[2]), (b[0], sign * b[1], b[2]), r
        leg, arm = side + "leg", side + "arm"
        L, A = leg.upper(), arm.upper()
        caps += [
            (leg + "_thigh", L + "_LINK2", (0, 0, 0), (0, 0, -THIGH), LINKS["LEG_LINK2"][2][0] / 2.0),
            (leg + "_shank", L + "_LINK3", (0, 0, 0), (0, 0, -SHANK), LINKS["LEG_LINK3"][2][0] / 2.0),
            (leg + "_foot", L + "_LINK5") + mirrored(*box_capsule("LEG_LINK5", 0)),
            (arm + "_upper_arm", A + "_LINK2", (0, 0, 0), (0, 0, -UPPER_ARM), LINKS["ARM_LINK2"][2][0] / 2.0),
            (arm + "_forearm", A + "_LINK3", (0, 0, 0), (0, 0, -FOREARM), LINKS["ARM_LINK3"][2][0] / 2.0),
            (arm + "_hand", A + "_LINK5") + mirrored(*box_capsule("ARM_LINK5", 2, palm_bottom - finger_bottom)),
        ]
    # Default pairs: hands and forearms against the trunk and both thighs; each part of one leg
    # against each part of the other (whichever foot is the support).
    pairs = [(arm + part, other) for arm in ("larm_", "rarm_") for part in ("hand", "forearm")
             for other in ("chest", "waist", "lleg_thigh", "rleg_thigh")]
    pairs += [("lleg_" + a, "rleg_" + b) for a in ("thigh", "shank", "foot") for b in ("thigh", "shank", "foot")]
    return caps, pairs


def write_collision_toml(path, header, caps, pairs):
    names = [c[0] for c in caps]
    assert len(set(names)) == len(names) and all(a in names and b in names for a, b in pairs)
    with open(path, "w") as f:
        for line in header.strip("\n").split("\n"):
            f.write(("# " + line).rstrip() + "\n")
        f.write("\npairs = [\n")
        for a, b in pairs:
            f.write('  ["%s", "%s"],\n' % (a, b))
        f.write("]\n")
        for name, link, a, b, r in caps:
            f.write('\n[[capsule]]\nname = "%s"\nlink = "%s"\n' % (name, link))
            f.write("a = [%s]\n" % ", ".join(float_toml(x) for x in a))
            f.write("b = [%s]\n" % ", ".join(float_toml(x) for x in b))
            f.write("radius = %s\n" % float_toml(r))


# ----------------------------------------------------------------------------------------------
# Small test robots
# ----------------------------------------------------------------------------------------------

def pendulum():
    u = Urdf("pendulum", """  Simple pendulum test robot (robots/README.md). Root link `base` is fixed to the world.
  Joint `joint` about +y at the base origin; bob: 1 kg at (0, 0, -0.5) in the bob frame, hanging
  straight down at q = 0 (inertia about its COM 1e-6 kg m^2 on the diagonal: a ~point mass).
  Positive q swings the bob toward -x. Inverse dynamics: u = (m l^2 + 1e-6) qdd + m g l sin q.""")
    u.link("base", 0.5, (0, 0, 0), np.diag([1e-3] * 3), "fixed base (its mass only enters the base wrench)")
    u.joint("joint", "base", "bob", (0, 0, 0), (0, 1, 0), lower=-math.pi, upper=math.pi, velocity=10.0,
            effort=50.0, friction=0.0, damping=0.0)
    u.link("bob", 1.0, (0, 0, -0.5), np.diag([1e-6] * 3), "point-like bob, l = 0.5 m")
    u.write(os.path.join(HERE, "pendulum.urdf"))
    write_toml(os.path.join(HERE, "pendulum.actuators.toml"), """
Actuator sidecar of pendulum.urdf (test robot). Same schema and units as hrp2.actuators.toml.
Values are round illustrative numbers: no_load_speed 20 rad/s > velocity limit 10 rad/s.
""", "pendulum.urdf", [("joint", dict(gear_ratio=100.0, torque_constant=0.05, winding_resistance=1.0,
                                         stall_torque=50.0, no_load_speed=20.0), None)])


PLANAR2 = dict(l1=1.0, l2=0.8, m1=2.0, m2=1.5)


def planar2():
    l1, l2, m1, m2 = PLANAR2["l1"], PLANAR2["l2"], PLANAR2["m1"], PLANAR2["m2"]
    I1, I2 = m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0
    u = Urdf("planar2", """  Two-link planar arm in the x-z plane (robots/README.md). Root link `base` fixed to the world.
  joint1 at the base origin, joint2 at (0, 0, -l1) in link1; both about +y. At q = 0 both links
  hang along -z. l1 = 1.0, l2 = 0.8, m1 = 2.0, m2 = 1.5, COMs at half length (lc1 = 0.5,
  lc2 = 0.4), thin-rod inertias about the COM: I1 = m1 l1^2/12 = 0.166667, I2 = m2 l2^2/12 = 0.08
  about x and y; 1e-4 about the rod axis z.""")
    u.link("base", 0.5, (0, 0, 0), np.diag([1e-3] * 3), "fixed base (its mass only enters the base wrench)")
    u.joint("joint1", "base", "link1", (0, 0, 0), (0, 1, 0), lower=-math.pi, upper=math.pi, velocity=10.0,
            effort=100.0)
    u.link("link1", m1, (0, 0, -l1 / 2), np.diag([I1, I1, 1e-4]), "rod l1 = 1.0 m along -z")
    u.joint("joint2", "link1", "link2", (0, 0, -l1), (0, 1, 0), lower=-math.pi, upper=math.pi, velocity=10.0,
            effort=100.0)
    u.link("link2", m2, (0, 0, -l2 / 2), np.diag([I2, I2, 1e-4]), "rod l2 = 0.8 m along -z")
    u.write(os.path.join(HERE, "planar2.urdf"))
    write_toml(os.path.join(HERE, "planar2.actuators.toml"), """
Actuator sidecar of planar2.urdf (test robot). Same schema and units as hrp2.actuators.toml.
Round illustrative numbers; no_load_speed > the URDF velocity limit 10 rad/s.
""", "planar2.urdf", [
        ("joint1", dict(gear_ratio=160.0, torque_constant=0.06, winding_resistance=1.2, stall_torque=120.0,
                        no_load_speed=15.0), None),
        ("joint2", dict(gear_ratio=120.0, torque_constant=0.04, winding_resistance=2.0, stall_torque=100.0,
                        no_load_speed=18.0), None)])


def pd_inertia(moments, rpy):
    """Full inertia tensor: principal moments (satisfying the triangle inequality) rotated by rpy."""
    a, b, c = moments
    assert a + b > c and b + c > a and a + c > b
    R = rot_rpy(*rpy)
    I = R @ np.diag(moments) @ R.T
    return np.round(I, 7)  # rounding keeps PD with a wide margin (moments >= 1e-3)


TREE = [
    # joint, parent, child, origin xyz, origin rpy, axis, lower, upper, vel, effort, ud, uv,
    # child mass, com, principal moments, principal-axes rpy
    ("j1", "base", "l1", (0.1, 0.0, 0.2), (0.0, 0.0, 0.3), (0, 0, 1), -2.5, 2.5, 6.0, 80.0, 0.0, 0.0,
     2.0, (0.05, 0.02, 0.15), (0.030, 0.025, 0.012), (0.2, -0.1, 0.4)),
    ("j2", "l1", "l2", (0.0, 0.05, 0.3), (0.3, -0.2, 0.1), (0, 0.6, 0.8), -2.0, 2.2, 7.0, 60.0, 0.3, 0.05,
     1.2, (0.1, -0.03, 0.05), (0.010, 0.014, 0.008), (-0.3, 0.5, 0.1)),
    ("j3", "l2", "l3", (0.25, 0.0, 0.0), (0.0, 0.4, -0.3), (1, 0, 0), -1.5, 1.8, 8.0, 40.0, 0.0, 0.0,
     0.8, (0.08, 0.02, -0.03), (0.004, 0.006, 0.005), (0.7, 0.2, -0.5)),
    ("j4", "l1", "l4", (-0.05, -0.1, 0.25), (-0.5, 0.0, 0.2), (0.48, 0.6, 0.64), -3.0, 1.0, 5.0, 50.0, 0.0, 0.0,
     1.0, (-0.04, -0.06, 0.09), (0.008, 0.005, 0.006), (0.1, 0.9, 0.3)),
    ("j5", "base", "l5", (0.0, 0.3, 0.0), (0.2, 0.1, -0.6), (0, 1, 0), -2.8, 2.8, 6.5, 90.0, 0.5, 0.1,
     1.8, (0.0, 0.1, -0.2), (0.022, 0.018, 0.009), (-0.4, 0.3, 0.8)),
    ("j6", "l5", "l6", (0.0, 0.15, -0.35), (0.0, -0.3, 0.5), (0.8, 0.0, -0.6), -1.2, 2.6, 7.5, 45.0, 0.0, 0.0,
     0.9, (0.03, 0.06, -0.1), (0.007, 0.004, 0.0055), (0.6, -0.7, 0.2)),
    ("j7", "base", "l7", (-0.2, -0.25, 0.1), (-0.3, 0.6, 0.0), (0, -0.6, 0.8), -2.2, 2.0, 5.5, 70.0, 0.0, 0.2,
     1.5, (-0.07, 0.0, 0.12), (0.015, 0.020, 0.011), (0.0, 0.4, -0.9)),
    ("j8", "l7", "l8", (0.0, 0.0, 0.3), (0.0, 0.0, 1.0), (0, 0, 1), -3.1, 3.1, 9.0, 30.0, 0.2, 0.0,
     0.6, (0.05, 0.05, 0.08), (0.003, 0.0035, 0.002), (1.1, -0.2, 0.6)),
]
TREE_FIXED = ("tool_fixed", "l6", "tool", (0.05, 0.02, -0.15), (0.4, -0.2, 0.9),
              0.3, (0.02, -0.01, -0.03), (0.0012, 0.0009, 0.0006), (0.3, 0.3, 0.3))


def tree():
    u = Urdf("tree", """  Branched test robot (robots/README.md): root link `base` (fixed to the world), 8 revolute
  joints in three branches from the root (j1 -> {j2 -> j3, j4}; j5 -> j6 -> [fixed] tool; j7 -> j8),
  oblique unit axes, non-zero rpy origins, COMs off the joint axes, full inertia tensors, one fixed
  joint (tool_fixed: link `tool` with its own mass, to be merged into l6), dry friction and
  viscous damping on some joints.""")
    u.link("base", 3.0, (0.0, 0.0, 0.05), pd_inertia((0.02, 0.025, 0.03), (0.1, 0.2, 0.3)), "root")
    acts = []
    ratios = [100, 120, 80, 150, 160, 90, 110, 60]
    for k, (j, p, c, xyz, rpy, axis, lo, hi, vel, eff, ud, uv, m, com, mom, prpy) in enumerate(TREE):
        assert abs(np.linalg.norm(axis) - 1.0) < 1e-12, j
        u.joint(j, p, c, xyz, axis, rpy=rpy, lower=lo, upper=hi, velocity=vel, effort=eff, friction=ud,
                damping=uv)
        u.link(c, m, com, pd_inertia(mom, prpy))
        acts.append((j, dict(gear_ratio=float(ratios[k]), torque_constant=0.04 + 0.005 * k,
                             winding_resistance=0.8 + 0.3 * k, stall_torque=eff * 1.25,
                             no_load_speed=vel * 1.6), None))
        if c == "l6":
            name, parent, child, fxyz, frpy, fm, fcom, fmom, fprpy = TREE_FIXED
            u.joint(name, parent, child, fxyz, rpy=frpy, jtype="fixed",
                    note="fixed joint: the loader merges `tool` into l6")
            u.link(child, fm, fcom, np.diag(fmom), irpy=fprpy,
                   note="rigidly attached tool, own mass; inertia given in a rotated <inertial><origin rpy>")
    u.write(os.path.join(HERE, "tree.urdf"))
    write_toml(os.path.join(HERE, "tree.actuators.toml"), """
Actuator sidecar of tree.urdf (test robot). Same schema and units as hrp2.actuators.toml.
Illustrative numbers: stall_torque = 1.25 × URDF effort, no_load_speed = 1.6 × URDF velocity.
The fixed joint tool_fixed has no table (only movable joints are listed).
""", "tree.urdf", acts)


if __name__ == "__main__":
    hrp2()
    pendulum()
    planar2()
    tree()
    print("wrote hrp2, pendulum, planar2, tree (.urdf, .actuators.toml), hrp2.collision.toml in", HERE)
