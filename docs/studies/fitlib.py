"""Weighted nonlinear least squares (Levenberg-Marquardt) with parameter standard errors, in
plain Python (the study scripts run where only the standard library is installed)."""
import math


def solve(a, b):
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        if m[c][c] == 0:
            raise ZeroDivisionError("singular")
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                for k in range(c, n + 1):
                    m[r][k] -= f * m[c][k]
    return [m[i][n] / m[i][i] for i in range(n)]


def inverse(a):
    n = len(a)
    cols = [solve(a, [1.0 if i == j else 0.0 for i in range(n)]) for j in range(n)]
    return [[cols[j][i] for j in range(n)] for i in range(n)]


def fit(model, x, y, sigma, p0, iters=200):
    """Minimises sum ((y - model(x, p)) / sigma)^2. Returns (p, errors, chi2, dof); the errors
    are scaled by sqrt(chi2/dof) when chi2/dof > 1 (scatter beyond the stated errors)."""
    p = list(p0)
    lam = 1e-3

    def residuals(q):
        return [(yi - model(xi, q)) / si for xi, yi, si in zip(x, y, sigma)]

    def jac(q):
        J = []
        for xi, si in zip(x, sigma):
            row = []
            for k in range(len(q)):
                h = 1e-6 * max(abs(q[k]), 1e-6)
                qp = q[:]; qp[k] += h
                qm = q[:]; qm[k] -= h
                row.append((model(xi, qp) - model(xi, qm)) / (2 * h) / si)
            J.append(row)
        return J

    chi2 = sum(r * r for r in residuals(p))
    for _ in range(iters):
        r = residuals(p)
        J = jac(p)
        n = len(p)
        A = [[sum(J[i][a] * J[i][b] for i in range(len(x))) for b in range(n)] for a in range(n)]
        g = [sum(J[i][a] * r[i] for i in range(len(x))) for a in range(n)]
        while True:
            Al = [[A[a][b] * (1 + lam if a == b else 1) for b in range(n)] for a in range(n)]
            try:
                step = solve(Al, g)
            except ZeroDivisionError:
                lam *= 10
                continue
            q = [pi + si for pi, si in zip(p, step)]
            c2 = sum(v * v for v in residuals(q))
            if c2 <= chi2:
                lam = max(lam / 10, 1e-12)
                break
            lam *= 10
            if lam > 1e12:
                break
        if lam > 1e12:
            break
        done = abs(chi2 - c2) < 1e-12 * max(chi2, 1e-300)
        p, chi2 = q, c2
        if done:
            break
    J = jac(p)
    n = len(p)
    A = [[sum(J[i][a] * J[i][b] for i in range(len(x))) for b in range(n)] for a in range(n)]
    cov = inverse(A)
    dof = max(1, len(x) - n)
    scale = max(1.0, chi2 / dof)
    return p, [math.sqrt(cov[k][k] * scale) for k in range(n)], chi2, dof
