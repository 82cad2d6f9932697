#!/usr/bin/env python3
"""PD + gravity compensation for planar4 (Table 2.1), a hilo controller in Python.

    tau = K_P (q_d - q) - K_D qd + G(q),    K_P = w^2 M_ii(q_d), K_D = 2 w M_ii(q_d),    G_i = g sum_{k>=i} theta_{10+k} cos(q_1 + ... + q_k)

(docs/models.md, eq. 25 corrected; lc = l/2). With the exact G the set point q_d is
asymptotically stable for any K_P, K_D > 0. Run it against a plant in session S:
    hilo plant scenarios/python-pd.toml --session S &  python examples/python/pd_gravity.py --session S
"""
import sys

import numpy as np

try:
    import hilo
except ImportError:
    sys.exit("pd_gravity.py: the `hilo` Python package is missing: pip install ./python (or run scripts/test.sh)")

G = 9.81
L = np.array([1.05, 0.96, 0.94, 0.92])  # Table 2.1: link lengths, m
M = np.array([3.0, 1.75, 1.02, 0.98])  # masses, kg
LC = L / 2
# theta_11..14 = m_k lc_k + (m_{k+1} + ... + m_4) l_k
THETA_G = M * LC + np.append(np.cumsum(M[::-1])[::-1][1:], 0.0) * L
Q_DES = np.array([0.55, 0.85, 0.75, 1.0])  # set point, rad
M_DIAG = np.array([13.97, 5.96, 1.83, 0.237])  # diag M(Q_DES), kg m^2: gains per joint

p = hilo.parser("PD + gravity compensation for planar4 (Table 2.1)")
p.add_argument("--omega", type=float, default=10.0, help="closed-loop bandwidth, rad/s: K_P = w^2 M_ii, K_D = 2 w M_ii")
p.add_argument("--no-gravity", action="store_true", help="plain PD (the worse law a test compares with)")
args = p.parse_args()
gravity_on = 0.0 if args.no_gravity else 1.0
KP, KD = args.omega**2 * M_DIAG, 2 * args.omega * M_DIAG


def gravity(q):
    c = np.cos(np.cumsum(q))  # cos of the absolute angles q1, q12, q123, q1234
    return G * np.cumsum((THETA_G * c)[::-1])[::-1]


def update(s):
    return KP * (Q_DES - s.q) - KD * s.qd + gravity_on * gravity(s.q)


sys.exit(hilo.serve(update, desired=lambda t: Q_DES, args=args, name="pd-gravity"))
