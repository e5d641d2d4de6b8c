#!/usr/bin/env python3
"""ε force-closure quality from first principles, for grasp/tests/force_closure.rs: builds the
friction cones and wrenches of contact sets with numpy alone, from the numbers of a grasp-set
header (μ, cone edges k, centre c, torque scale ρ) and the contacts (points, outward normals),
following docs/force-closure.md, and takes ε from scipy.spatial.ConvexHull (Qhull).

Convention (docs/force-closure.md, "The quality measure"):
  n = normal / |normal| (outward);  edges f_j = −n + μ (cos θ_j t₁ + sin θ_j t₂), θ_j = 2πj/k,
  j = 0..k−1, not renormalised (μ = 0: the one force −n);  wrench w = [f; (p − c) × f / ρ];
  tangent basis: t₁ = the normalised component orthogonal to n of the world x axis when
  |n_x| < 0.9, else of the world y axis; t₂ = n × t₁;
  ε = distance from the origin to the nearest hull facet (−offset of Qhull's unit outward
  facet normals) when the origin is inside by more than 1e-12, else 0; a wrench set whose
  affine dimension is below 6 (singular values of the centred 6×N matrix below 1e-9 σ_max) has
  ε = 0 and no hull.

Input (text file, argv[1]): first line "mu cone_edges cx cy cz rho"; then one line per contact
set: "[h] N px py pz nx ny nz ..." (N contacts, each point then outward normal; with the
leading "h", epsilon_half_step is computed too, else it is reported as nan: it is a
diagnostic, and computing it for every set would double the run).
Output (stdout): one line per set: "epsilon hull_dim epsilon_half_step q12 w..." where q12 is 1
when the hull needed Qhull option Q12 (see epsilon()), else 0, w are the
set's wrenches, 6 numbers each, in order (contact by contact, edge j = 0..k−1), and
epsilon_half_step is ε with every cone turned by half an edge step (π/k), to show how much the
tangent-basis convention matters (nan when Qhull refuses that set).
"""
import sys

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def tangent_basis(n):
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = a - n * a.dot(n)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def wrenches(contacts, mu, k, c, rho, phase=0.0):
    out = []
    for p, n in contacts:
        n = n / np.linalg.norm(n)
        if mu > 0:
            t1, t2 = tangent_basis(n)
            forces = [
                -n + mu * (np.cos(th) * t1 + np.sin(th) * t2)
                for th in (2 * np.pi * j / k + phase for j in range(k))
            ]
        else:
            forces = [-n]
        for f in forces:
            out.append(np.concatenate([f, np.cross(p - c, f) / rho]))
    return np.array(out)


RETRIED = 0
SUPPORT = 0.0


def epsilon(w):
    if len(w) == 0:
        return 0.0, 0
    s = np.linalg.svd(w - w.mean(axis=0), compute_uv=False)
    hull_dim = int((s > 1e-9 * max(s.max(), 1e-300)).sum()) if s.max() > 0 else 0
    if hull_dim < 6:
        return 0.0, hull_dim
    try:
        hull = ConvexHull(w)
    except QhullError:
        # Flat-face contacts give many coplanar wrenches; this Qhull build may stop on a
        # "wide merge due to dupridge" where the project's Qhull 2020.2 does not. Qhull's own
        # advice is option Q12 (allow it); the facets, and so ε, are still Qhull's.
        global RETRIED
        RETRIED += 1
        hull = ConvexHull(w, qhull_options="Qx Q12")
    worst = hull.equations[:, -1].max()
    global SUPPORT
    # The support function along each facet normal, max_i n·w_i, from the wrenches themselves:
    # an upper bound of the true distance to the boundary, for any normal.
    SUPPORT = float((hull.equations[:, :-1] @ w.T).max(axis=1).min())
    return (float(-worst) if worst < -1e-12 else 0.0), hull_dim


def main():
    lines = open(sys.argv[1]).read().split("\n")
    head = [float(x) for x in lines[0].split()]
    mu, k, c, rho = head[0], int(head[1]), np.array(head[2:5]), head[5]
    out = []
    for line in lines[1:]:
        if not line.strip():
            continue
        tokens = line.split()
        turn = tokens[0] == "h"
        if turn:
            tokens = tokens[1:]
        v = [float(x) for x in tokens]
        m = int(v[0])
        a = np.array(v[1:]).reshape(m, 6)
        contacts = [(row[:3], row[3:]) for row in a]
        w = wrenches(contacts, mu, k, c, rho)
        before = RETRIED
        eps, dim = epsilon(w)
        retried = RETRIED - before
        support = SUPPORT
        eps_half = float("nan")
        if turn:
            try:
                eps_half, _ = epsilon(wrenches(contacts, mu, k, c, rho, phase=np.pi / k))
            except QhullError:  # the turned cones are only reported; Qhull may refuse them
                pass
        out.append(
            " ".join(
                [repr(eps), str(dim), repr(eps_half), str(retried), repr(support)]
                + [repr(float(x)) for x in w.ravel()]
            )
        )
    print("\n".join(out))
    print(f"retried with Q12: {RETRIED}", file=sys.stderr)


if __name__ == "__main__":
    main()
