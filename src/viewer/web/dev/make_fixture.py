#!/usr/bin/python3
"""A stand-in MOTOPT_VIEW object (format motopt-view v1) for developing the page before
`motopt view` exists: from an existing motopt binary's `export --csv/--links` and `query`.

    /usr/bin/python3 make_fixture.py MOTOPT DB CASE [CASE...] --out DATA.json [--rate HZ]

Only for development (tests use the real `motopt view`). Link poses carry the exported origins;
their orientations are fitted (Kabsch) to carry each link's children's origins from t = 0 to t,
leaves take their parent's, the feet stay level; visuals are capsules (cylinders for the legs)
from each link origin to its children's origins at t = 0; power is u·q̇ (no Joule losses); sole, targets and instants are those of the kick
(studies/kick.toml) with the case's number of constraint instants read from its case TOML.
"""
import argparse, csv, json, os, subprocess, sys, tempfile, tomllib
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("motopt"); p.add_argument("db"); p.add_argument("cases", nargs="+")
p.add_argument("--out", required=True); p.add_argument("--rate", type=float, default=60.0)
a = p.parse_args()


def query(sql):
    r = subprocess.run([a.motopt, "query", a.db, sql, "--format", "json"], check=True,
                       capture_output=True, text=True)
    return json.loads(r.stdout)


def quat(R):   # [x, y, z, w] of a rotation matrix
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return [x, y, z, w]


def fit(P, Q):   # the rotation R minimizing |R P − Q| (columns: vectors); one vector: the shortest arc
    if P.shape[1] == 1:
        a, b = P[:, 0] / np.linalg.norm(P[:, 0]), Q[:, 0] / np.linalg.norm(Q[:, 0])
        v, c = np.cross(a, b), float(a @ b)
        if c < -1 + 1e-9: return np.eye(3)
        V = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        return np.eye(3) + V + V @ V / (1 + c)
    U, _, Vt = np.linalg.svd(Q @ P.T)
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) if v != "" else None for v in r] for r in rows[1:]]


cases = []
tmp = tempfile.mkdtemp()
for key in a.cases:
    cid = int(key)
    info = query(f"SELECT c.hash, c.fields, c.case_toml, r.ipopt_status, r.energy, r.objective, "
                 f"r.iterations, r.tf FROM cases c JOIN results r ON r.case_id = c.id WHERE c.id = {cid}")[0]
    case = tomllib.loads(info["case_toml"])
    traj, links = os.path.join(tmp, f"{cid}.csv"), os.path.join(tmp, f"{cid}.links.csv")
    subprocess.run([a.motopt, "export", a.db, key, "--csv", traj, "--links", links, "--rate", str(a.rate)],
                   check=True, capture_output=True)
    th, tr = read_csv(traj)
    lh, lr = read_csv(links)
    parents = json.load(open(links + ".parents.json"))
    joints = [h.split(" ")[0][2:] for h in th if h.startswith("q_")]
    col = {h.split(" ")[0]: i for i, h in enumerate(th)}
    names = [h[:-2] for h in lh[1:] if h.endswith("_x")]
    pos0 = {n: lr[0][1 + 3 * i: 4 + 3 * i] for i, n in enumerate(names)}
    children = {n: [c for c in names if parents.get(c) == n] for n in names}
    link_list = []
    for n in names:
        vis = []
        for c in children[n]:
            d = [pos0[c][k] - pos0[n][k] for k in range(3)]
            L = float(np.linalg.norm(d))
            if L < 1e-3:
                continue
            if "LEG" in n:   # a cylinder along the segment: its z axis onto d, centred on it
                R = fit(np.array([[0.0], [0.0], [1.0]]), np.array(d).reshape(3, 1))
                vis.append({"origin": [d[0] / 2, d[1] / 2, d[2] / 2] + quat(R), "color": [0.55, 0.6, 0.68, 1],
                            "type": "cylinder", "radius": 0.04, "length": L})
            else:
                vis.append({"origin": [0, 0, 0, 0, 0, 0, 1], "color": None, "type": "capsule",
                            "radius": 0.035, "from": [0, 0, 0], "to": d})
        if n.endswith("LEG_LINK5"):
            vis.append({"origin": [0.015, 0.0, -0.095, 0, 0, 0, 1], "color": [0.3, 0.3, 0.35, 1],
                        "type": "box", "size": [0.19, 0.115, 0.02]})
        if n == "BODY":
            vis.append({"origin": [0, 0, 0.05, 0, 0, 0, 1], "color": None, "type": "box",
                        "size": [0.15, 0.25, 0.15]})
        if n == "HEAD_LINK1":
            vis.append({"origin": [0, 0, 0.1, 0, 0, 0, 1], "color": None, "type": "sphere", "radius": 0.1})
        if not vis:
            vis.append({"origin": [0, 0, 0, 0, 0, 0, 1], "color": None, "type": "sphere", "radius": 0.04})
        link_list.append({"name": n, "parent": parents.get(n), "visuals": vis})
    t = [r[0] for r in tr]
    pos = np.array([[r[1 + 3 * i: 4 + 3 * i] for i in range(len(names))] for r in lr])   # [n][links][3]
    ix = {nm: i for i, nm in enumerate(names)}
    poses = []
    for k in range(len(lr)):
        Rs = {}
        for nm in names:
            ch = [c for c in children[nm] if np.linalg.norm(pos[0, ix[c]] - pos[0, ix[nm]]) > 1e-3]
            if ch and not nm.endswith("LEG_LINK5"):
                P = np.array([pos[0, ix[c]] - pos[0, ix[nm]] for c in ch]).T
                Q = np.array([pos[k, ix[c]] - pos[k, ix[nm]] for c in ch]).T
                Rs[nm] = fit(P, Q)
        row = []
        for nm in names:
            R = Rs.get(nm)
            if R is None and not nm.endswith("LEG_LINK5"):
                R = Rs.get(parents.get(nm), np.eye(3))
            row += list(pos[k, ix[nm]]) + quat(np.eye(3) if R is None else R)
        poses.append([float(v) for v in row])
    q = [[r[col["q_" + j]] for j in joints] for r in tr]
    qd = [[r[col["qd_" + j]] for j in joints] for r in tr]
    u = [[r[col["u_" + j]] for j in joints] for r in tr]
    wrench = [[r[col[k]] for k in ("m_x", "m_y", "m_z", "f_x", "f_y", "f_z")] for r in tr]
    cop = [[r[col["cop_x"]], r[col["cop_y"]]] for r in tr]
    power = [sum(ui * qi for ui, qi in zip(uu, qq)) for uu, qq in zip(u, qd)]
    tf = info["tf"]
    ct = case.get("contact", {})
    feet_links = sorted({c["link"] for c in case["constraints"].get("position", [])})
    fi = {n: i for i, n in enumerate(names)}
    feet = [{"link": f, "path": [r[1 + 3 * fi[f]: 4 + 3 * fi[f]] for r in lr]} for f in feet_links]
    targets = [{"link": c["link"], "t": c["at"] * tf, "position": c["position"]}
               for c in case["constraints"].get("position", [])]
    ni = case["discretization"]["constraint_instants"]
    instants = [tf * k / (ni - 1) for k in range(ni)]
    it = query(f"SELECT iter, restoration, objective, inf_pr, inf_du, mu, alpha_pr FROM iterations "
               f"WHERE case_id = {cid} ORDER BY iter")
    conv = {k: [r[k] for r in it] for k in ("iter", "objective", "inf_pr", "inf_du", "mu", "alpha_pr", "restoration")}
    fields = json.loads(info["fields"])
    label = f"case {key} · {info['hash'][:12]} · " + ", ".join(f"{k} = {v}" for k, v in fields.items())
    cases.append({
        "key": key, "label": label, "study": "ci-small", "status": "done",
        "ipopt_status": info["ipopt_status"], "energy": info["energy"], "objective": info["objective"],
        "iterations": info["iterations"], "tf": tf, "joints": joints, "links": link_list,
        "frames": {"rate": a.rate, "t": t, "link_poses": poses},
        "series": {"q": q, "qd": qd, "u": u, "base_wrench": wrench, "cop": cop, "power": power},
        "sole": {"link": case["robot"]["support_link"], "x": ct["sole_x"], "y": ct["sole_y"],
                 "z": -ct["z_surf"]},
        "feet": feet, "targets": targets, "instants": instants, "convergence": conv})

view = {"format": "motopt-view", "version": 1,
        "title": f"{a.db}: cases {', '.join(a.cases)}", "cases": cases}
with open(a.out, "w") as f:
    json.dump(view, f, separators=(",", ":"))
print(f"wrote {a.out} ({len(cases)} cases, {os.path.getsize(a.out)} bytes)")
