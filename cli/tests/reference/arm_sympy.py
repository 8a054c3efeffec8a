#!/usr/bin/env python3
"""Independent reference for the two-segment planar arm: sympy.physics.mechanics + SciPy.

What it computes
----------------
A planar arm in the sagittal plane: x forward, z up, gravity g = 9.80665 m/s^2 along -z.
The shoulder joint is fixed at the origin; two rigid segments on revolute joints.

    segment     length L   d (joint -> CoM)   mass     I about the CoM (axis normal to the plane)
    upper arm   0.335 m    0.146 m            2.10 kg  0.024 kg m^2
    forearm     0.263 m    0.179 m            1.65 kg  0.025 kg m^2

Coordinates (the default, ``--sign-convention forward``): psi is the upper arm's angle from
hanging straight down, positive forward; phi is the elbow's flexion (0 = straight). The unit
vectors along the segments are e_u = (sin psi, -cos psi) (shoulder -> elbow) and
e_f = (sin(psi+phi), -cos(psi+phi)) (elbow -> wrist); the centres of mass are at d_u e_u and
L_u e_u + d_f e_f.

``--sign-convention ccw``: each coordinate is the turn, counter-clockwise in the picture drawn
with x to the right and z up, of its segment from hanging down (upper arm: relative to the
ground; forearm: relative to the upper arm). Here the segment frames are built by sympy as
axis rotations about the plane's normal (-y, since x right and z up make -y point at the
viewer), not from the unit vectors above. For this geometry (x forward drawn to the right)
the two conventions coincide -- the program derives each independently, so the coincidence
is checked rather than assumed. ``--sign-convention cw`` is the opposite turn (a rotation
about +y): both coordinates, their rates and the torques change sign. The arm alone (no
muscle paths) is mirror-symmetric about the vertical, so its equations in the cw coordinates
are the same as in the other two and all three print the same numbers; the option matters
only for a model whose zero or sign differs in a way a mirror does not undo, and it makes
the convention explicit in a test's command line.

The equations of motion are derived by ``sympy.physics.mechanics.LagrangesMethod`` from the
two RigidBody objects (kinetic energy of translation of the CoM plus rotation about it),
gravity as the potential m g z of each CoM, and the joint torques as a force list: the
shoulder torque tau_s acts on the upper arm against the ground, the elbow torque tau_e on
the forearm against the upper arm (reaction -tau_e on the upper arm); each torque's vector
is the partial angular velocity of its joint, so that tau_s and tau_e are the generalized
forces of psi and phi (their virtual work is tau_s dpsi + tau_e dphi in the chosen
convention). M(q) and the forcing are lambdified and integrated with SciPy ``solve_ivp``
(DOP853, rtol = atol = 1e-12 by default), with a dense 2x2 solve at every evaluation.

Usage
-----
    arm_sympy.py [--psi0 RAD] [--phi0 RAD] [--psi-rate0 RAD/S] [--phi-rate0 RAD/S]
                 [--tau-shoulder TORQUE] [--tau-elbow TORQUE]
                 [--t-end S] [--dt S] [--energy] [--double-pendulum]
                 [--sign-convention forward|ccw|cw] [--rtol R] [--atol A] [--out FILE]

TORQUE (N m) is one of
    C                     a constant, e.g. 1.5 or -2e-1
    A*sin(w*t)            e.g. 2*sin(6.283185307179586*t)
    A*sin(w*t+p)          with a phase p (rad), e.g. 0.5*sin(3*t-1.2)
    C+A*sin(w*t[+p])      a constant plus a sine, e.g. 10+2*sin(3*t)
(numbers in any float syntax; no spaces needed, spaces allowed.)

Output (stdout, or FILE with --out): a CSV with the header
``t,psi,phi,psi_rate,phi_rate`` (``,T,V`` appended with --energy: kinetic and potential
energy in J, V = sum m g z_CoM, zero at the shoulder's height), one row per output step
t = 0, dt, 2 dt, ..., t_end, numbers as the shortest decimal that reads back exactly.

``--double-pendulum``: the same arm with gravity and no torques (a torque option is then an
error); with --energy its T + V is conserved.

Exit codes: 0 ok, 1 bad arguments or the integration failed.

This program does not read anything of the project; it only needs sympy, numpy and scipy.
"""

import argparse
import math
import re
import sys

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp
from sympy.physics import mechanics as me

G = 9.80665
UPPER = dict(L=0.335, d=0.146, m=2.10, I=0.024)
FORE = dict(L=0.263, d=0.179, m=1.65, I=0.025)

_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_SINE = re.compile(
    r"^(?:(?P<c>{n})\+)?(?P<a>{n})\*sin\((?P<w>{n})\*t(?P<p>[+-](?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)?\)$".format(
        n=_NUM
    )
)


def parse_torque(text):
    """A torque of time from the option syntax above; raises ValueError on anything else."""
    s = text.replace(" ", "")
    if re.fullmatch(_NUM, s):
        c = float(s)
        return lambda t: c
    m = _SINE.match(s)
    if not m:
        raise ValueError(
            "cannot read torque %r: write a constant (1.5), A*sin(w*t), A*sin(w*t+p) "
            "or C+A*sin(w*t+p)" % text
        )
    c = float(m.group("c")) if m.group("c") else 0.0
    a = float(m.group("a"))
    w = float(m.group("w"))
    p = float(m.group("p")) if m.group("p") else 0.0
    return lambda t: c + a * math.sin(w * t + p)


def derive(convention):
    """Lagrange's equations of the arm; returns lambdified (mass matrix, forcing, T, V).

    The lambdified functions take (q1, q2, u1, u2, tau1, tau2) with q, u the coordinates
    and rates in the chosen convention.
    """
    q1, q2 = me.dynamicsymbols("q1 q2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    tau1, tau2 = sp.symbols("tau1 tau2")
    N = me.ReferenceFrame("N")  # N.x forward, N.z up, N.y lateral
    O = me.Point("O")
    O.set_vel(N, 0)

    if convention == "forward":
        # Frames from the unit vectors: a segment frame's -z is along the segment
        # (e_u, e_f), its x is e_u (or e_f) turned a quarter towards +z (anterior side).
        U = me.ReferenceFrame("U")
        F = me.ReferenceFrame("F")
        for frame, a in ((U, q1), (F, q1 + q2)):
            e_seg = sp.sin(a) * N.x - sp.cos(a) * N.z  # along the segment
            x_axis = sp.cos(a) * N.x + sp.sin(a) * N.z
            z_axis = -e_seg
            y_axis = z_axis.cross(x_axis)
            # dcm: rows are the frame's unit vectors in N
            rows = [[v.dot(n) for n in (N.x, N.y, N.z)] for v in (x_axis, y_axis, z_axis)]
            dcm = sp.trigsimp(sp.Matrix(rows))
            frame.orient_explicit(N, dcm.T)
    elif convention in ("ccw", "cw"):
        normal = -N.y if convention == "ccw" else N.y
        U = N.orientnew("U", "Axis", [q1, normal])
        F = U.orientnew("F", "Axis", [q2, U.y if convention == "cw" else -U.y])
    else:
        raise ValueError(convention)

    # Segments hang along their frame's -z; positions from the frames.
    E = O.locatenew("E", -UPPER["L"] * U.z)
    Cu = O.locatenew("Cu", -UPPER["d"] * U.z)
    Cf = E.locatenew("Cf", -FORE["d"] * F.z)
    for p in (Cu, E, Cf):
        p.set_vel(N, p.pos_from(O).dt(N))

    bu = me.RigidBody("upper", Cu, U, UPPER["m"], (me.inertia(U, 0, UPPER["I"], 0), Cu))
    bf = me.RigidBody("fore", Cf, F, FORE["m"], (me.inertia(F, 0, FORE["I"], 0), Cf))
    bu.potential_energy = UPPER["m"] * G * Cu.pos_from(O).dot(N.z)
    bf.potential_energy = FORE["m"] * G * Cf.pos_from(O).dot(N.z)

    # Joint torques along the partial angular velocities (so tau are generalized forces).
    w_u = U.ang_vel_in(N)
    w_fu = F.ang_vel_in(U)
    axis_s = w_u.diff(q1d, N)
    axis_e = w_fu.diff(q2d, N)
    forces = [(U, tau1 * axis_s - tau2 * axis_e), (F, tau2 * axis_e)]

    L = me.Lagrangian(N, bu, bf)
    lm = me.LagrangesMethod(L, [q1, q2], forcelist=forces, frame=N)
    lm.form_lagranges_equations()
    Mm = sp.simplify(lm.mass_matrix)
    Fo = sp.simplify(lm.forcing)

    u1, u2, s1, s2 = sp.symbols("u1 u2 s1 s2")
    subs = {q1d: u1, q2d: u2}
    subs_q = {q1: s1, q2: s2}

    def clean(e):
        return e.subs(subs).subs(subs_q)

    T = clean(bu.kinetic_energy(N) + bf.kinetic_energy(N))
    V = clean(bu.potential_energy + bf.potential_energy)
    args = (s1, s2, u1, u2, tau1, tau2)
    return (
        sp.lambdify(args, clean(Mm), "numpy"),
        sp.lambdify(args, clean(Fo), "numpy"),
        sp.lambdify(args, T, "numpy"),
        sp.lambdify(args, V, "numpy"),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Two-segment arm under gravity and joint torques: sympy + SciPy reference.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("Usage")[1] if "Usage" in __doc__ else None,
    )
    ap.add_argument("--psi0", type=float, default=0.0, help="initial shoulder angle, rad")
    ap.add_argument("--phi0", type=float, default=0.0, help="initial elbow angle, rad")
    ap.add_argument("--psi-rate0", type=float, default=0.0, help="initial shoulder rate, rad/s")
    ap.add_argument("--phi-rate0", type=float, default=0.0, help="initial elbow rate, rad/s")
    ap.add_argument("--tau-shoulder", default=None, help="shoulder torque (N m), see TORQUE")
    ap.add_argument("--tau-elbow", default=None, help="elbow torque (N m), see TORQUE")
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=1e-2, help="output step, s")
    ap.add_argument("--energy", action="store_true", help="add columns T, V")
    ap.add_argument("--double-pendulum", action="store_true", help="gravity only, no torques")
    ap.add_argument("--sign-convention", choices=("forward", "ccw", "cw"), default="forward")
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--atol", type=float, default=1e-12)
    ap.add_argument("--out", default=None, help="write the CSV here instead of stdout")
    a = ap.parse_args(argv)

    def fail(msg):
        print("arm_sympy.py: error: " + msg, file=sys.stderr)
        return 1

    if not (a.t_end > 0 and math.isfinite(a.t_end)):
        return fail("--t-end must be a positive number, got %r" % a.t_end)
    if not (a.dt > 0 and math.isfinite(a.dt)):
        return fail("--dt must be a positive number, got %r" % a.dt)
    if a.double_pendulum and (a.tau_shoulder is not None or a.tau_elbow is not None):
        return fail("--double-pendulum has no torques; drop --tau-shoulder/--tau-elbow")
    try:
        tau_s = parse_torque(a.tau_shoulder) if a.tau_shoulder is not None else (lambda t: 0.0)
        tau_e = parse_torque(a.tau_elbow) if a.tau_elbow is not None else (lambda t: 0.0)
    except ValueError as e:
        return fail(str(e))

    mass, forcing, kin, pot = derive(a.sign_convention)

    def rhs(t, x):
        q1, q2, u1, u2 = x
        ts, te = tau_s(t), tau_e(t)
        M = np.array(mass(q1, q2, u1, u2, ts, te), dtype=float)
        f = np.array(forcing(q1, q2, u1, u2, ts, te), dtype=float).reshape(2)
        acc = np.linalg.solve(M, f)
        return [u1, u2, acc[0], acc[1]]

    n = int(math.floor(a.t_end / a.dt + 1e-9))
    t_eval = [k * a.dt for k in range(n + 1)]
    if t_eval[-1] < a.t_end - 1e-12 * a.t_end:
        t_eval.append(a.t_end)
    x0 = [a.psi0, a.phi0, a.psi_rate0, a.phi_rate0]
    sol = solve_ivp(
        rhs, (0.0, t_eval[-1]), x0, method="DOP853", t_eval=t_eval, rtol=a.rtol, atol=a.atol
    )
    if not sol.success:
        return fail("solve_ivp failed: " + sol.message)

    out = open(a.out, "w") if a.out else sys.stdout
    cols = ["t", "psi", "phi", "psi_rate", "phi_rate"] + (["T", "V"] if a.energy else [])
    out.write(",".join(cols) + "\n")
    for k, t in enumerate(sol.t):
        x = sol.y[:, k]
        row = [t, x[0], x[1], x[2], x[3]]
        if a.energy:
            args = (x[0], x[1], x[2], x[3], 0.0, 0.0)
            row += [float(kin(*args)), float(pot(*args))]
        out.write(",".join(repr(float(v)) for v in row) + "\n")
    if a.out:
        out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
