#!/usr/bin/env python3
"""Sanity checks of the robot models of this directory (numpy only, no build needed).

  /usr/bin/python3 robots/check_models.py

- every URDF: inertias symmetric positive definite with the triangle inequality, unit axes,
  sidecar lists exactly the movable joints, effort ≤ stall_torque, velocity < no_load_speed;
- hrp2: 30 joints with the required names, total mass, pose at q = 0, half-sitting waist height
  above the soles and foot flatness (forward kinematics), centre of mass in half sitting, static
  gravity torques of one support leg;
- hrp2.collision.toml: capsule keys, unique names on links of the URDF, pairs of known capsules;
- planar2: mass matrix and gravity vector against the closed form written in README.md.
Exits non-zero on a failed check.
"""
import math
import os
import sys
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
G = 9.81
FAIL = []


def check(cond, msg):
    if not cond:
        FAIL.append(msg)
        print("FAIL:", msg)


def rpy_R(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def axis_R(a, q):
    a = np.asarray(a, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def floats(s, n=3):
    v = [float(x) for x in s.split()]
    assert len(v) == n
    return np.array(v)


class Robot:
    def __init__(self, path):
        self.path = path
        root = ET.parse(path).getroot()
        self.links = {}
        for l in root.findall("link"):
            inn = l.find("inertial")
            if inn is None:
                self.links[l.get("name")] = None
                continue
            o = inn.find("origin")
            com = floats(o.get("xyz")) if o is not None else np.zeros(3)
            rpy = floats(o.get("rpy", "0 0 0")) if o is not None else np.zeros(3)
            m = float(inn.find("mass").get("value"))
            i = inn.find("inertia")
            I = np.array([[float(i.get("ixx")), float(i.get("ixy")), float(i.get("ixz"))],
                          [float(i.get("ixy")), float(i.get("iyy")), float(i.get("iyz"))],
                          [float(i.get("ixz")), float(i.get("iyz")), float(i.get("izz"))]])
            R = rpy_R(*rpy)
            self.links[l.get("name")] = (m, com, R @ I @ R.T)
        self.joints = {}
        self.children = {}
        for j in root.findall("joint"):
            o = j.find("origin")
            d = dict(name=j.get("name"), type=j.get("type"), parent=j.find("parent").get("link"),
                     child=j.find("child").get("link"),
                     xyz=floats(o.get("xyz", "0 0 0")), R=rpy_R(*floats(o.get("rpy", "0 0 0"))))
            if d["type"] != "fixed":
                d["axis"] = floats(j.find("axis").get("xyz"))
                lim = j.find("limit")
                for k in ("lower", "upper", "velocity", "effort"):
                    d[k] = float(lim.get(k))
                dyn = j.find("dynamics")
                d["ud"] = float(dyn.get("friction", 0)) if dyn is not None else 0.0
                d["uv"] = float(dyn.get("damping", 0)) if dyn is not None else 0.0
            self.joints[d["name"]] = d
            self.children.setdefault(d["parent"], []).append(d["name"])
        childs = {d["child"] for d in self.joints.values()}
        roots = [l for l in self.links if l not in childs]
        assert len(roots) == 1, roots
        self.root = roots[0]
        self.movable = [n for n, d in self.joints.items() if d["type"] != "fixed"]

    def fk(self, q=None):
        """World poses (R, p) of every link, root at the identity. q: dict joint -> angle."""
        q = q or {}
        poses = {self.root: (np.eye(3), np.zeros(3))}
        jframes = {}
        stack = [self.root]
        while stack:
            l = stack.pop()
            Rl, pl = poses[l]
            for jn in self.children.get(l, []):
                d = self.joints[jn]
                Rj, pj = Rl @ d["R"], pl + Rl @ d["xyz"]
                jframes[jn] = (Rj, pj)
                if d["type"] != "fixed":
                    Rj = Rj @ axis_R(d["axis"] / np.linalg.norm(d["axis"]), q.get(jn, 0.0))
                poses[d["child"]] = (Rj, pj)
                stack.append(d["child"])
        return poses, jframes

    def mass(self):
        return sum(v[0] for v in self.links.values() if v)

    def com(self, poses, links=None):
        m, c = 0.0, np.zeros(3)
        for l, v in self.links.items():
            if v and (links is None or l in links):
                R, p = poses[l]
                m += v[0]
                c += v[0] * (p + R @ v[1])
        return m, c / m

    def descendants(self, link):
        out, stack = set(), [link]
        while stack:
            l = stack.pop()
            out.add(l)
            stack += [self.joints[j]["child"] for j in self.children.get(l, [])]
        return out


def check_common(name):
    r = Robot(os.path.join(HERE, name + ".urdf"))
    for l, v in r.links.items():
        if v is None:
            continue
        m, c, I = v
        check(m > 0, "%s %s: mass must be > 0" % (name, l))
        check(np.allclose(I, I.T), "%s %s: inertia not symmetric" % (name, l))
        ev = np.linalg.eigvalsh(I)
        check(ev.min() > 0, "%s %s: inertia not positive definite %s" % (name, l, ev))
        a, b, cc = sorted(ev)
        check(a + b >= cc * (1 - 1e-9), "%s %s: triangle inequality %s" % (name, l, ev))
    for jn in r.movable:
        d = r.joints[jn]
        check(abs(np.linalg.norm(d["axis"]) - 1) < 1e-9, "%s %s: axis not unit" % (name, jn))
        check(d["lower"] < d["upper"], "%s %s: lower >= upper" % (name, jn))
    toml_path = os.path.join(HERE, name + ".actuators.toml")
    with open(toml_path, "rb") as f:
        doc = tomllib.load(f)
    check(set(doc) == {"robot", "joints"}, "%s: toml top-level keys %s" % (name, set(doc)))
    check(doc["robot"] == {"urdf": name + ".urdf"}, "%s: [robot] table" % name)
    check(set(doc["joints"]) == set(r.movable), "%s: sidecar joints != movable joints" % name)
    keys = {"gear_ratio", "torque_constant", "winding_resistance", "stall_torque", "no_load_speed"}
    for jn, a in doc["joints"].items():
        check(set(a) == keys, "%s %s: sidecar keys %s" % (name, jn, set(a)))
        check(all(isinstance(v, float) and v > 0 for v in a.values()), "%s %s: values must be > 0" % (name, jn))
        if jn in r.joints:
            d = r.joints[jn]
            check(d["effort"] <= a["stall_torque"] + 1e-9, "%s %s: effort > stall_torque" % (name, jn))
            check(d["velocity"] < a["no_load_speed"], "%s %s: velocity >= no_load_speed" % (name, jn))
    print("%-9s links %2d  movable joints %2d  fixed %d  total mass %.3f kg  root %s" % (
        name, len(r.links), len(r.movable), len(r.joints) - len(r.movable), r.mass(), r.root))
    return r, doc


def check_hrp2(r, doc):
    names = (["RLEG_JOINT%d" % i for i in range(6)] + ["LLEG_JOINT%d" % i for i in range(6)] +
             ["CHEST_JOINT0", "CHEST_JOINT1", "HEAD_JOINT0", "HEAD_JOINT1"] +
             ["RARM_JOINT%d" % i for i in range(7)] + ["LARM_JOINT%d" % i for i in range(7)])
    check(sorted(r.movable) == sorted(names), "hrp2: joint names")
    check(r.root == "BODY", "hrp2: root must be BODY")
    for jn in names:
        check(r.joints[jn]["child"] == jn.replace("JOINT", "LINK"), "hrp2: child link of " + jn)
    m = r.mass()
    check(abs(m - 58.0) < 1.0, "hrp2: total mass %.2f" % m)

    # q = 0: legs straight down
    poses, _ = r.fk()
    sole = {s: poses[s + "LEG_LINK5"][1] + np.array([0, 0, -0.105]) for s in "RL"}
    print("  q=0: soles at", np.round(sole["R"], 4), np.round(sole["L"], 4),
          " waist height %.4f" % -sole["R"][2])
    check(np.allclose(sole["R"], [0, -0.095, -0.705]), "hrp2: q=0 right sole position")
    hand = poses["RARM_LINK5"][1]
    print("  q=0: right wrist at", np.round(hand, 4), " head joint at", np.round(poses["HEAD_LINK1"][1], 4))

    # half sitting
    hs = {}
    for s in "RL":
        for i, v in enumerate((0, 0, -26, 50, -24, 0)):
            hs["%sLEG_JOINT%d" % (s, i)] = math.radians(v)
    for s, roll in (("R", -10), ("L", 10)):
        for i, v in enumerate((15, roll, 0, -30, 0, 0)):
            hs["%sARM_JOINT%d" % (s, i)] = math.radians(v)
        hs["%sARM_JOINT6" % s] = 0.1
    poses, jf = r.fk(hs)
    for s in "RL":
        Rf, pf = poses[s + "LEG_LINK5"]
        ps = pf + Rf @ np.array([0, 0, -0.105])
        check(np.allclose(Rf, np.eye(3), atol=1e-12), "hrp2: half-sitting %s foot not flat" % s)
        knee = jf[s + "LEG_JOINT3"][1]
        print("  half sitting %s: sole centre-of-ankle %s, knee at x = %+.4f (forward > 0), ankle x = %+.4f"
              % (s, np.round(ps, 4), knee[0], pf[0]))
        check(knee[0] > 0.1, "hrp2: knee must go forward in half sitting")
    zs = -(poses["RLEG_LINK5"][1][2] - 0.105)
    print("  half sitting: waist height above the soles = %.4f m (expected 0.3cos26+0.3cos24+0.105 = %.4f)"
          % (zs, 0.3 * math.cos(math.radians(26)) + 0.3 * math.cos(math.radians(24)) + 0.105))
    check(abs(zs - 0.649) < 0.001, "hrp2: half-sitting waist height")
    mt, c = r.com(poses)
    ank = poses["RLEG_LINK5"][1]
    print("  half sitting: COM in the waist frame %s, %.4f m above the soles; COM x - ankle x = %+.4f"
          % (np.round(c, 4), c[2] + zs, c[0] - ank[0]))
    check(-0.08 < c[0] - ank[0] < 0.11, "hrp2: half-sitting COM over the soles")

    # static gravity torques of the right (support) leg in half sitting, whole weight on it
    print("  half sitting, all weight on the right foot: gravity torque to hold (N·m) / stall_torque:")
    for i in range(6):
        jn = "RLEG_JOINT%d" % i
        Rj, pj = jf[jn]
        axis = Rj @ r.joints[jn]["axis"]
        below = r.descendants(r.joints[jn]["child"])
        above = set(r.links) - below
        ma, ca = r.com(poses, above)
        tau = axis @ np.cross(ca - pj, np.array([0, 0, -ma * G]))
        print("    %s  %7.1f  / %6.1f" % (jn, abs(tau), doc["joints"][jn]["stall_torque"]))
        check(abs(tau) < 0.5 * doc["joints"][jn]["stall_torque"], "hrp2: %s static torque margin" % jn)


def check_planar2(r):
    l1, l2, m1, m2, lc1, lc2 = 1.0, 0.8, 2.0, 1.5, 0.5, 0.4
    I1, I2 = m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12
    rng = np.random.default_rng(1)
    for _ in range(5):
        q1, q2 = rng.uniform(-3, 3, 2)
        q = {"joint1": q1, "joint2": q2}
        # numeric M from link Jacobians and G from the potential energy gradient
        def pot(qq):
            poses, _ = r.fk(qq)
            return sum(v[0] * G * (poses[l][1] + poses[l][0] @ v[1])[2] for l, v in r.links.items()
                       if v and l != "base")
        def com_and_R(qq):
            poses, _ = r.fk(qq)
            return {l: (poses[l][1] + poses[l][0] @ v[1], poses[l][0]) for l, v in r.links.items()
                    if v and l != "base"}
        h = 1e-6
        M = np.zeros((2, 2))
        base = com_and_R(q)
        Jv, Jw = {}, {}
        for k, jn in enumerate(("joint1", "joint2")):
            qp = dict(q)
            qp[jn] += h
            pp = com_and_R(qp)
            for l in base:
                Jv.setdefault(l, np.zeros((3, 2)))[:, k] = (pp[l][0] - base[l][0]) / h
                dR = (pp[l][1] - base[l][1]) / h @ base[l][1].T
                Jw.setdefault(l, np.zeros((3, 2)))[:, k] = [dR[2, 1], dR[0, 2], dR[1, 0]]
        for l, (m, c, I) in ((l, r.links[l]) for l in base):
            Rl = base[l][1]
            M += m * Jv[l].T @ Jv[l] + Jw[l].T @ (Rl @ I @ Rl.T) @ Jw[l]
        Gn = np.array([(pot({**q, jn: q[jn] + h}) - pot({**q, jn: q[jn] - h})) / (2 * h)
                       for jn in ("joint1", "joint2")])
        c2 = math.cos(q2)
        Mc = np.array([[I1 + I2 + m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * c2),
                        I2 + m2 * (lc2 ** 2 + l1 * lc2 * c2)],
                       [I2 + m2 * (lc2 ** 2 + l1 * lc2 * c2), I2 + m2 * lc2 ** 2]])
        Gc = np.array([(m1 * lc1 + m2 * l1) * G * math.sin(q1) + m2 * lc2 * G * math.sin(q1 + q2),
                       m2 * lc2 * G * math.sin(q1 + q2)])
        check(np.allclose(M, Mc, atol=1e-4), "planar2: M %s vs closed form %s" % (M, Mc))
        check(np.allclose(Gn, Gc, atol=1e-5), "planar2: G %s vs closed form %s" % (Gn, Gc))
    print("  planar2: mass matrix and gravity match the closed form of README.md")


def check_collision(r, name):
    """The collision sidecar: known keys, unique names on links of the URDF, positive radii, pairs of
    two different known capsules on different links."""
    with open(os.path.join(HERE, name + ".collision.toml"), "rb") as f:
        doc = tomllib.load(f)
    check(set(doc) == {"pairs", "capsule"}, "%s.collision: top-level keys %s" % (name, set(doc)))
    caps = {}
    for c in doc["capsule"]:
        check(set(c) == {"name", "link", "a", "b", "radius"}, "%s.collision: capsule keys %s" % (name, set(c)))
        check(c["name"] not in caps, "%s.collision: duplicate capsule %s" % (name, c["name"]))
        check(c["link"] in r.links, "%s.collision: %s on unknown link %s" % (name, c["name"], c["link"]))
        check(len(c["a"]) == 3 and len(c["b"]) == 3 and c["radius"] > 0, "%s.collision: capsule %s" % (name, c["name"]))
        caps[c["name"]] = c
    for a, b in doc["pairs"]:
        check(a in caps and b in caps and caps[a]["link"] != caps[b]["link"], "%s.collision: pair %s, %s" % (name, a, b))
    print("  %s.collision.toml: %d capsules, %d pairs" % (name, len(caps), len(doc["pairs"])))


def main():
    r, doc = check_common("hrp2")
    check_hrp2(r, doc)
    check_collision(r, "hrp2")
    check_common("pendulum")
    r, _ = check_common("planar2")
    check_planar2(r)
    check_common("tree")
    print("FAILED: %d" % len(FAIL) if FAIL else "all checks passed")
    return 1 if FAIL else 0


if __name__ == "__main__":
    sys.exit(main())
