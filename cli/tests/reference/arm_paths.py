#!/usr/bin/env python3
"""Independent reference for the six muscle paths of the two-segment arm (numpy only).

What it computes
----------------
The arm lies in the sagittal plane: x forward, z up; the shoulder joint at the origin.
psi is the upper arm's angle from hanging down (positive forward), phi the elbow's flexion:

    e_u = (sin psi, -cos psi)              shoulder -> elbow,  elbow = L_u e_u, L_u = 0.335
    e_f = (sin(psi+phi), -cos(psi+phi))    elbow -> wrist,     L_f = 0.263

Muscle points are fixed in one of three frames, given as (x, z) in that frame:
  * trunk ("shoulder"): the world frame itself (the joint at (0, 0));
  * upper arm: origin at its centre of mass d_u e_u (d_u = 0.146), z axis -e_u (pointing
    back to the shoulder), x axis (cos psi, sin psi) (the anterior side);
  * forearm: origin at its centre of mass L_u e_u + d_f e_f (d_f = 0.179), z axis -e_f,
    x axis (cos(psi+phi), sin(psi+phi)).

Each muscle runs from an origin r0 over two deflection points E1, E2 to an insertion rI:

    muscle  r0                    E1 (wraps)                 E2 (wraps)                 rI
    MEF     upper (0.010, 0.038)   upper (0.000, -0.132) elb  fore (0.010, 0.135) elb    fore (0.010, 0.120)
    MEE     upper (-0.022,0.0605)  upper (-0.0225,-0.165) elb fore (0.000, 0.1975) elb   fore (-0.0225,0.1925)
    MSA     trunk (0.000, 0.050)   trunk (0.025, 0.040) sho   upper (0.020, 0.100) sho   upper (0.010, 0.045)
    MSR     trunk (-0.030, 0.050)  trunk (-0.040,-0.010) sho  upper (-0.020, 0.100) sho  upper (-0.010, 0.045)
    BEFSA   trunk (0.020, 0.030)   upper (0.018,-0.1425) elb  fore (0.012, 0.125) elb    fore (0.012, 0.120)
    BEESR   trunk (-0.020,-0.030)  upper (-0.0225,-0.165) elb fore (0.000, 0.1975) elb   fore (-0.0225,0.1925)

Conditional via points: walking from r0 towards rI, a deflection point P that belongs to
joint J (the shoulder at the origin, or the elbow at L_u e_u) is used exactly when the
straight line from the last point used so far, A (r0 at the start), to B = rI would pass
between P and J, where J's side of that line is the side it lies on in the zero
configuration (psi = phi = 0, the arm hanging straight), not the side it lies on now. With
s(X) = sign((B - A) x (X - A)): P is used iff s(P) = -s0(J), s0(J) the same sign computed
with A, B and J all placed at psi = phi = 0 (A being the same point of the model). The path
is the polyline r0, the used points, rI; its length l(psi, phi) is the sum of the segment
lengths. (A point exactly on the line is not used; the length is the same either way.)
Should J lie on the line in the zero configuration the side is undefined and this program
stops with an error; it never does for these six muscles.

Moment arms r_j = -dl/dq_j, q = (psi, phi); positive means the muscle's tension drives q_j
positive. Two ways, which must agree:
  * analytic: dl/dq = sum over segments of u_k . (dp_{k+1}/dq - dp_k/dq), u_k the unit vector
    of segment k, with the derivatives of the point positions written out by hand
    (de_u/dpsi = x_u, dx_u/dpsi = -e_u, and likewise for the forearm with psi+phi), for the
    set of used points at that posture;
  * central differences: (l(q + h e_j) - l(q - h e_j)) / (2 h), h = 1e-6 rad by default,
    the rule re-evaluated at each displaced posture.

Usage
-----
    arm_paths.py [--degrees] < postures.csv       # rows "psi,phi" (rad; deg with --degrees);
                                                  # a header line "psi,phi" is allowed
    arm_paths.py --random N [--seed S]            # N postures, uniform in psi in [-30, 150] deg,
                                                  # phi in [0, 150] deg (numpy default_rng(S))
    arm_paths.py --self-check                     # the reference figures at (57 deg, 70 deg)
    arm_paths.py --switches phi --at PSI_DEG [--range LO,HI] [--steps N]
    arm_paths.py --switches psi --at PHI_DEG [--range LO,HI] [--steps N]
                                                  # where the used via points change
    options: --h H (central-difference step, rad), --out FILE, --muscles MEF,MSA,...

Output (CSV, stdout or FILE): header
    psi,phi,muscle,length,r_psi,r_phi,r_psi_fd,r_phi_fd,e1,e2
one row per posture and muscle (in the table's order): the posture in rad, the length in m,
the analytic moment arms, the central-difference ones (m), and e1, e2 = 1 if E1, E2 is used.
Numbers as the shortest decimal that reads back exactly.

--self-check prints, at psi = 57 deg, phi = 70 deg, each muscle's length, the ratio
l / (lCEopt + l_SEE0) with the optimal CE lengths and SEE rest lengths of the muscle table
(MEF 0.092/0.182, MEE 0.093/0.187, MSA 0.134/0.039, MSR 0.140/0.066, BEFSA 0.151/0.245,
BEESR 0.152/0.260 m), its moment arms, and compares against the expected figures:
ratios MEF 0.89, MEE 0.95, MSA 0.78, MSR 0.93, BEFSA 0.87, BEESR 0.86 (to 2 decimals),
MEF's elbow moment arm about +5.5 cm, MEE's about -2.1 cm, MSA's shoulder one about
+4.4 cm (to 0.1 cm). Exit 0 if all agree, else 1 with each failing figure named.

--switches scans one coordinate (the other held at --at, degrees; range in degrees, by
default the posture range above) on a grid of --steps intervals, bisects every change of
the used via points to machine precision and writes
    muscle,coord,at_deg,switch_rad,switch_deg,before,after,jump_m,cause
with before/after the flags as e<E1><E2> (e10: E1 used, E2 not), jump_m = l(after) -
l(before), and cause "point" when the via point crosses the tested line (the length is
continuous there) or "joint" when a flag changed while the point is off the line. Under the
rule above only "point" switches occur (the joint's side is fixed); --rule current selects
the first version of the reconstruction (J's side at the current posture), kept as a
regression reference: it switches where the joint crosses the line and the length jumps
there -- MSA at psi = -5.654 deg (+19.6 mm), MSR at psi = 36.618 deg (-21.2 mm), MEE at
phi = 126.003 deg (-7.5 mm), BEESR at phi = 120.6 ... 127.1 deg.

Exit codes: 0 ok, 1 bad input or a failed self-check.
This program does not read anything of the project; it only needs numpy.
"""

import argparse
import math
import sys

import numpy as np

L_U, D_U = 0.335, 0.146
L_F, D_F = 0.263, 0.179

TRUNK, UPPER, FORE = "trunk", "upper", "fore"
SHOULDER, ELBOW = "shoulder", "elbow"

# (name, r0, [(E, joint), (E, joint)], rI); a point is (frame, x, z).
MUSCLES = [
    ("MEF", (UPPER, 0.010, 0.038),
     [((UPPER, 0.000, -0.132), ELBOW), ((FORE, 0.010, 0.135), ELBOW)],
     (FORE, 0.010, 0.120)),
    ("MEE", (UPPER, -0.022, 0.0605),
     [((UPPER, -0.0225, -0.165), ELBOW), ((FORE, 0.000, 0.1975), ELBOW)],
     (FORE, -0.0225, 0.1925)),
    ("MSA", (TRUNK, 0.000, 0.050),
     [((TRUNK, 0.025, 0.040), SHOULDER), ((UPPER, 0.020, 0.100), SHOULDER)],
     (UPPER, 0.010, 0.045)),
    ("MSR", (TRUNK, -0.030, 0.050),
     [((TRUNK, -0.040, -0.010), SHOULDER), ((UPPER, -0.020, 0.100), SHOULDER)],
     (UPPER, -0.010, 0.045)),
    ("BEFSA", (TRUNK, 0.020, 0.030),
     [((UPPER, 0.018, -0.1425), ELBOW), ((FORE, 0.012, 0.125), ELBOW)],
     (FORE, 0.012, 0.120)),
    ("BEESR", (TRUNK, -0.020, -0.030),
     [((UPPER, -0.0225, -0.165), ELBOW), ((FORE, 0.000, 0.1975), ELBOW)],
     (FORE, -0.0225, 0.1925)),
]

# Optimal CE length and SEE rest length (m) of each muscle.
LENGTHS = {
    "MEF": (0.092, 0.182),
    "MEE": (0.093, 0.187),
    "MSA": (0.134, 0.039),
    "MSR": (0.140, 0.066),
    "BEFSA": (0.151, 0.245),
    "BEESR": (0.152, 0.260),
}
# MSR: 0.93 under the zero-configuration rule (it keeps both via points behind the shoulder
# at 57 deg); the first version's 0.76 was its straight path in front of the joint.
EXPECTED_RATIO = {"MEF": 0.89, "MEE": 0.95, "MSA": 0.78, "MSR": 0.93, "BEFSA": 0.87, "BEESR": 0.86}
# (muscle, coordinate index, expected moment arm in cm)
EXPECTED_ARM = [("MEF", 1, 5.5), ("MEE", 1, -2.1), ("MSA", 0, 4.4)]


def unit(a):
    return np.array([math.sin(a), -math.cos(a)])


def side(a):
    return np.array([math.cos(a), math.sin(a)])


def point(p, psi, phi):
    """World position of point p and its derivatives d/dpsi, d/dphi."""
    frame, x, z = p
    if frame == TRUNK:
        return np.array([x, z]), np.zeros(2), np.zeros(2)
    e_u, x_u = unit(psi), side(psi)
    if frame == UPPER:
        pos = D_U * e_u + x * x_u - z * e_u
        d_psi = D_U * x_u - x * e_u - z * x_u
        return pos, d_psi, np.zeros(2)
    e_f, x_f = unit(psi + phi), side(psi + phi)
    pos = L_U * e_u + D_F * e_f + x * x_f - z * e_f
    d_rel = D_F * x_f - x * e_f - z * x_f  # derivative of the forearm part by psi + phi
    return pos, L_U * x_u + d_rel, d_rel


def joint(j, psi):
    return np.zeros(2) if j == SHOULDER else L_U * unit(psi)


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


# "zero": J's side of the line in the zero configuration (the project's rule);
# "current": J's side at the posture itself (the first reconstruction, which jumps).
RULE = "zero"


class UndefinedSide(Exception):
    """A joint lies on its tested line in the zero configuration."""


def joint_side(j, last_spec, ri, psi):
    """The sign of (B - A) x (J - A) that the rule compares with: at q = 0 under "zero"."""
    if RULE == "zero":
        a = point(last_spec, 0.0, 0.0)[0]
        b = point(ri, 0.0, 0.0)[0]
        s = cross(b - a, joint(j, 0.0) - a)
        scale = math.hypot(*(b - a)) * math.hypot(*(joint(j, 0.0) - a))
        if not abs(s) > 1e-9 * scale:
            raise UndefinedSide("joint %s on the line from %r to %r at q = 0" % (j, last_spec, ri))
        return s
    return None


def path(muscle, psi, phi):
    """(length, dl/dpsi, dl/dphi, used flags) of one muscle at one posture."""
    _, r0, vias, ri = muscle
    p_i = point(ri, psi, phi)
    last = point(r0, psi, phi)
    last_spec = r0
    pts = [last]
    used = []
    for e, j in vias:
        p_e = point(e, psi, phi)
        line = p_i[0] - last[0]
        s_p = cross(line, p_e[0] - last[0])
        s_j = joint_side(j, last_spec, ri, psi)
        if s_j is None:
            s_j = cross(line, joint(j, psi) - last[0])
        use = s_p * s_j < 0.0
        used.append(use)
        if use:
            pts.append(p_e)
            last = p_e
            last_spec = e
    pts.append(p_i)
    length = 0.0
    dl = np.zeros(2)
    for a, b in zip(pts, pts[1:]):
        seg = b[0] - a[0]
        n = math.hypot(seg[0], seg[1])
        length += n
        u = seg / n
        dl[0] += u @ (b[1] - a[1])
        dl[1] += u @ (b[2] - a[2])
    return length, dl[0], dl[1], used


def evaluate(muscles, psi, phi, h):
    rows = []
    for m in muscles:
        length, dpsi, dphi, used = path(m, psi, phi)
        fd_psi = (path(m, psi + h, phi)[0] - path(m, psi - h, phi)[0]) / (2 * h)
        fd_phi = (path(m, psi, phi + h)[0] - path(m, psi, phi - h)[0]) / (2 * h)
        rows.append((m[0], length, -dpsi, -dphi, -fd_psi, -fd_phi, used))
    return rows


def read_postures(stream, degrees):
    out = []
    for n, raw in enumerate(stream, 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if n == 1 and fields[:2] == ["psi", "phi"]:
            continue
        if len(fields) < 2:
            raise ValueError("line %d: expected 'psi,phi', got %r" % (n, line))
        try:
            psi, phi = float(fields[0]), float(fields[1])
        except ValueError:
            raise ValueError("line %d: not two numbers: %r" % (n, line)) from None
        if not (math.isfinite(psi) and math.isfinite(phi)):
            raise ValueError("line %d: non-finite posture %r" % (n, line))
        if degrees:
            psi, phi = math.radians(psi), math.radians(phi)
        out.append((psi, phi))
    return out


def via_distances(muscle, psi, phi):
    """Signed distances of each via point and of its joint from the line tested for it."""
    _, r0, vias, ri = muscle
    p_i = point(ri, psi, phi)[0]
    last = point(r0, psi, phi)[0]
    last_spec = r0
    out = []
    for e, j in vias:
        p_e = point(e, psi, phi)[0]
        line = p_i - last
        n = math.hypot(line[0], line[1])
        d_p = cross(line, p_e - last) / n
        d_j = cross(line, joint(j, psi) - last) / n
        s_j = joint_side(j, last_spec, ri, psi)
        out.append((d_p, d_j))
        if d_p * (d_j if s_j is None else s_j) < 0.0:
            last = p_e
            last_spec = e
    return out


def switches(muscles, coord, at, lo, hi, steps):
    """Postures along one coordinate where a muscle's set of used via points changes.

    coord 0 = psi, 1 = phi; `at` is the other coordinate; lo, hi, at in rad. Each change
    found on a grid of `steps` intervals is bisected to machine precision. Returns rows
    (muscle, switch (rad), used before, used after, length jump (m), cause), cause being
    "point" when the via point crosses the line (the length is continuous there) and
    "joint" when the joint does (the length jumps).
    """
    def q(x):
        return (x, at) if coord == 0 else (at, x)

    rows = []
    xs = np.linspace(lo, hi, steps + 1)
    for m in muscles:
        prev = path(m, *q(xs[0]))[3]
        for a, b in zip(xs, xs[1:]):
            cur = path(m, *q(b))[3]
            if cur == prev:
                continue
            before = prev
            for _ in range(200):
                c = 0.5 * (a + b)
                if c <= a or c >= b:
                    break
                if path(m, *q(c))[3] == before:
                    a = c
                else:
                    b = c
            after = path(m, *q(b))[3]
            jump = path(m, *q(b))[0] - path(m, *q(a))[0]
            # which test flipped: the smallest |distance| at the switch names the cause
            dists = via_distances(m, *q(0.5 * (a + b)))
            d_p, d_j = min(dists, key=lambda d: min(abs(d[0]), abs(d[1])))
            cause = "point" if abs(d_p) <= abs(d_j) else "joint"
            rows.append((m[0], float(0.5 * (a + b)), before, after, float(jump), cause))
            prev = cur
    return rows


def self_check(h, out):
    psi, phi = math.radians(57.0), math.radians(70.0)
    rows = {r[0]: r for r in evaluate(MUSCLES, psi, phi, h)}
    failures = []
    out.write("posture psi = 57 deg, phi = 70 deg\n")
    out.write("muscle   length_m   ratio  (want)  r_psi_cm  r_phi_cm  E1 E2\n")
    for name, _, _, _ in MUSCLES:
        _, length, r_psi, r_phi, fd_psi, fd_phi, used = rows[name]
        lce, lsee = LENGTHS[name]
        ratio = length / (lce + lsee)
        want = EXPECTED_RATIO[name]
        ok = round(ratio, 2) == want
        out.write(
            "%-6s %10.6f  %6.4f  (%.2f)  %+8.3f  %+8.3f   %d  %d %s\n"
            % (name, length, ratio, want, 100 * r_psi, 100 * r_phi,
               used[0], used[1], "" if ok else "  <-- FAIL")
        )
        if not ok:
            failures.append(
                "%s: l/(lCEopt+l_SEE0) = %.4f (l = %.6f m, lCEopt + l_SEE0 = %.3f m) rounds to "
                "%.2f, expected %.2f" % (name, ratio, length, lce + lsee, round(ratio, 2), want)
            )
        worst = max(abs(r_psi - fd_psi), abs(r_phi - fd_phi))
        if worst > 1e-8:
            failures.append("%s: analytic and central-difference moment arms differ by %.3g m"
                            % (name, worst))
    for name, j, want_cm in EXPECTED_ARM:
        got_cm = 100 * rows[name][2 + j]
        ok = abs(got_cm - want_cm) <= 0.05 + 1e-12
        out.write("%s moment arm about %s: %+.3f cm (want about %+.1f cm)%s\n"
                  % (name, ("psi", "phi")[j], got_cm, want_cm, "" if ok else "  <-- FAIL"))
        if not ok:
            failures.append("%s: moment arm about %s is %+.3f cm, expected %+.1f cm"
                            % (name, ("psi", "phi")[j], got_cm, want_cm))
    if failures:
        out.write("self-check FAILED:\n" + "".join("  " + f + "\n" for f in failures))
        return 1
    out.write("self-check ok\n")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="The arm's six muscle paths: lengths, moment arms, used via points.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--random", type=int, metavar="N", help="N random postures")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--degrees", action="store_true", help="stdin postures are in degrees")
    ap.add_argument("--self-check", action="store_true")
    ap.add_argument("--h", type=float, default=1e-6, help="central-difference step, rad")
    ap.add_argument("--muscles", default=None, help="comma-separated subset, e.g. MEF,MSA")
    ap.add_argument("--out", default=None)
    ap.add_argument("--switches", choices=("psi", "phi"), default=None,
                    help="list where the used via points change along this coordinate")
    ap.add_argument("--at", type=float, default=None,
                    help="with --switches: the other coordinate, deg")
    ap.add_argument("--range", default=None,
                    help="with --switches: LO,HI in deg (default the posture range)")
    ap.add_argument("--steps", type=int, default=20000, help="with --switches: grid intervals")
    ap.add_argument("--rule", choices=("zero", "current"), default="zero",
                    help="the joint's side at q = 0 (default) or at the posture (first version)")
    a = ap.parse_args(argv)
    global RULE
    RULE = a.rule

    def fail(msg):
        print("arm_paths.py: error: " + msg, file=sys.stderr)
        return 1

    if not (a.h > 0 and math.isfinite(a.h)):
        return fail("--h must be a positive number")
    muscles = MUSCLES
    if a.muscles:
        names = [s.strip() for s in a.muscles.split(",") if s.strip()]
        known = {m[0]: m for m in MUSCLES}
        bad = [n for n in names if n not in known]
        if bad:
            return fail("unknown muscle(s) %s; known: %s" % (", ".join(bad), ", ".join(known)))
        muscles = [known[n] for n in names]

    out = open(a.out, "w") if a.out else sys.stdout
    try:
        if a.self_check:
            return self_check(a.h, out)
        if a.switches:
            coord = 0 if a.switches == "psi" else 1
            if a.at is None:
                return fail("--switches needs --at DEG (the other coordinate)")
            if a.range:
                try:
                    lo, hi = (float(v) for v in a.range.split(","))
                except ValueError:
                    return fail("--range must be LO,HI in degrees, got %r" % a.range)
            else:
                lo, hi = (-30.0, 150.0) if coord == 0 else (0.0, 150.0)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or a.steps < 1:
                return fail("--range needs LO < HI and --steps a positive count")
            rows = switches(muscles, coord, math.radians(a.at), math.radians(lo),
                            math.radians(hi), a.steps)
            out.write("muscle,coord,at_deg,switch_rad,switch_deg,before,after,jump_m,cause\n")
            for name, x, before, after, jump, cause in rows:
                flags = ["".join(str(int(u)) for u in f) for f in (before, after)]
                out.write("%s,%s,%r,%r,%.6f,e%s,e%s,%r,%s\n" % (
                    name, a.switches, a.at, x, math.degrees(x), flags[0], flags[1], jump, cause))
            return 0
        if a.random is not None:
            if a.random < 1:
                return fail("--random needs a positive count")
            rng = np.random.default_rng(a.seed)
            psis = rng.uniform(math.radians(-30.0), math.radians(150.0), a.random)
            phis = rng.uniform(0.0, math.radians(150.0), a.random)
            postures = list(zip(psis.tolist(), phis.tolist()))
        else:
            try:
                postures = read_postures(sys.stdin, a.degrees)
            except ValueError as e:
                return fail("stdin " + str(e))
        out.write("psi,phi,muscle,length,r_psi,r_phi,r_psi_fd,r_phi_fd,e1,e2\n")
        for psi, phi in postures:
            for name, length, r_psi, r_phi, fd_psi, fd_phi, used in evaluate(muscles, psi, phi, a.h):
                nums = ",".join(repr(float(v)) for v in (length, r_psi, r_phi, fd_psi, fd_phi))
                out.write("%r,%r,%s,%s,%d,%d\n" % (psi, phi, name, nums, used[0], used[1]))
        return 0
    finally:
        if a.out:
            out.close()


if __name__ == "__main__":
    sys.exit(main())
