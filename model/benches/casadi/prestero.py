"""The vehicle's equations written a second time, in CasADi, for the benchmark baseline.

Written from model/build/physics.rs (same equations, same order of the parameter vector, read
from model/src/vehicle/table.rs), not translated from the generated code. Emits C for

- ``cas_precompute(p) -> minv``: M^-1 (6x6, column-major), once per parameter set;
- ``cas_rhs(x, u, c, p, minv) -> dx``;
- ``cas_rk4(x, u, c, p, minv, h) -> x_next`` (one classical RK4 step);
- ``cas_jac(x, u, c, p, minv) -> (dx, dfdx, dfdu)`` with dense row-major-agnostic outputs
  (CasADi writes column-major; the bench transposes when it compares);
- ``cas_sym_precompute``, ``cas_sym_rhs``, ``cas_sym_rk4``, ``cas_sym_jac``: the same with our
  symmetric specialisation, the parameters of ``SYMMETRIC_ZERO_PARAMETERS`` (read from
  model/build.rs) folded in as constant zeros. Their ``p`` is the same full vector (the folded
  entries are not read) and ``minv`` is sparse with the block structure those zeros leave
  (CasADi's sparse layout: the bench passes ``cas_sym_precompute``'s output through);
- ``cas_sym_zero_parameters()``: the folded names, comma-separated, so the bench can check
  that they are the ones our symmetric path folds.

All other vehicle parameters are run-time inputs, as in ours. Usage:
``python prestero.py TABLE_RS BUILD_RS OUT_DIR``.
"""

import re
import sys
from pathlib import Path

import casadi as cs


def parameter_names(table_rs: str) -> list[str]:
    return re.findall(r"^\s*(\w+), \"[^\"]*\", \"", table_rs, flags=re.M)


def symmetric_zero_names(build_rs: str) -> list[str]:
    found = re.search(r"const SYMMETRIC_ZERO_PARAMETERS: &\[&str\] = &\[([^\]]*)\];", build_rs)
    if not found:
        sys.exit("SYMMETRIC_ZERO_PARAMETERS not found in build.rs")
    return re.findall(r'"(\w+)"', found.group(1))


def block_sparsity(mm):
    """The structural pattern of M^-1: rows and columns of M that are connected (through its
    structural non-zeros) share a block; M is symmetric, so its inverse has no entries outside
    those blocks."""
    n = mm.size1()
    block = list(range(n))

    def root(i):
        while block[i] != i:
            i = block[i]
        return i

    sp = mm.sparsity()
    for j in range(n):
        for k in range(sp.colind()[j], sp.colind()[j + 1]):
            i = sp.row()[k]
            if not mm[i, j].is_zero():
                block[root(i)] = root(j)
    pattern = cs.DM.zeros(n, n)
    for i in range(n):
        for j in range(n):
            if root(i) == root(j):
                pattern[i, j] = 1
    return cs.sparsify(pattern).sparsity()


def skew(a):
    return cs.vertcat(
        cs.horzcat(0, -a[2], a[1]),
        cs.horzcat(a[2], 0, -a[0]),
        cs.horzcat(-a[1], a[0], 0),
    )


def build(names: list[str], zeros: list[str], prefix: str):
    """The four functions, named ``{prefix}_precompute`` etc., with the parameters in ``zeros``
    folded in as constant zeros (none for the general vehicle)."""
    x = cs.SX.sym("x", 12)
    u_in = cs.SX.sym("u", 3)
    cur = cs.SX.sym("c", 3)
    p = cs.SX.sym("p", len(names))
    P = {n: cs.SX(0) if n in zeros else p[i] for i, n in enumerate(names)}

    def mass_matrix():
        m = P["mass"]
        r_g = cs.vertcat(P["x_g"], P["y_g"], P["z_g"])
        ms = m * skew(r_g)
        io = cs.vertcat(
            cs.horzcat(P["I_xx"], -P["I_xy"], -P["I_xz"]),
            cs.horzcat(-P["I_xy"], P["I_yy"], -P["I_yz"]),
            cs.horzcat(-P["I_xz"], -P["I_yz"], P["I_zz"]),
        )
        m_rb = cs.vertcat(cs.horzcat(m * cs.SX.eye(3), -ms), cs.horzcat(ms, io))
        m_a = cs.SX.zeros(6, 6)
        for i, j, n in [
            (0, 0, "X_udot"), (1, 1, "Y_vdot"), (1, 5, "Y_rdot"), (2, 2, "Z_wdot"),
            (2, 4, "Z_qdot"), (3, 3, "K_pdot"), (4, 2, "M_wdot"), (4, 4, "M_qdot"),
            (5, 1, "N_vdot"), (5, 5, "N_rdot"),
        ]:
            m_a[i, j] = -P[n]
        return m_rb + m_a

    m_inv = cs.inv(mass_matrix())
    if zeros:
        # The zeros decouple M; give M^-1 the structure they leave, as our generator does.
        sparsity = block_sparsity(mass_matrix())
        m_inv = cs.project(m_inv, sparsity)
        minv = cs.SX.sym("minv", sparsity)
    else:
        minv = cs.SX.sym("minv", 6, 6)

    def rhs(s):
        eta, nu = s[0:6], s[6:12]
        phi, theta, psi = eta[3], eta[4], eta[5]
        sf, cf = cs.sin(phi), cs.cos(phi)
        st, ct = cs.sin(theta), cs.cos(theta)
        sp, cp = cs.sin(psi), cs.cos(psi)
        rot = cs.vertcat(
            cs.horzcat(cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st),
            cs.horzcat(sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf),
            cs.horzcat(-st, ct * sf, ct * cf),
        )
        tt, ic = st / ct, 1 / ct
        t_mat = cs.vertcat(
            cs.horzcat(1, sf * tt, cf * tt),
            cs.horzcat(0, cf, -sf),
            cs.horzcat(0, sf * ic, cf * ic),
        )
        current_body = rot.T @ cur
        nu_r = cs.vertcat(nu[0:3] - current_body, nu[3:6])
        ur, vr, wr, pr, qr, rr = (nu_r[i] for i in range(6))
        mm = mass_matrix()
        a = mm[0:3, 0:3] @ nu_r[0:3] + mm[0:3, 3:6] @ nu_r[3:6]
        b = mm[3:6, 0:3] @ nu_r[0:3] + mm[3:6, 3:6] @ nu_r[3:6]
        c_mat = cs.vertcat(
            cs.horzcat(cs.SX.zeros(3, 3), -skew(a)), cs.horzcat(-skew(a), -skew(b))
        )
        lift = {
            "Y_uv": P["Y_uv"],
            "Y_ur": P["Y_ur"] - P["X_udot"],
            "Z_uw": P["Z_uw"],
            "Z_uq": P["Z_uq"] + P["X_udot"],
            "M_uw": P["M_uw"] - P["X_udot"] + P["Z_wdot"],
            "M_uq": P["M_uq"] + P["Z_qdot"],
            "N_uv": P["N_uv"] - P["Y_vdot"] + P["X_udot"],
            "N_ur": P["N_ur"] - P["Y_rdot"],
        }
        d = cs.SX.zeros(6, 6)
        d[0, 0] = -(P["X_uu"] * cs.fabs(ur))
        d[1, 1] = -(P["Y_vv"] * cs.fabs(vr) + lift["Y_uv"] * ur)
        d[1, 5] = -(P["Y_rr"] * cs.fabs(rr) + lift["Y_ur"] * ur)
        d[2, 2] = -(P["Z_ww"] * cs.fabs(wr) + lift["Z_uw"] * ur)
        d[2, 4] = -(P["Z_qq"] * cs.fabs(qr) + lift["Z_uq"] * ur)
        d[3, 3] = -(P["K_pp"] * cs.fabs(pr))
        d[4, 2] = -(P["M_ww"] * cs.fabs(wr) + lift["M_uw"] * ur)
        d[4, 4] = -(P["M_qq"] * cs.fabs(qr) + lift["M_uq"] * ur)
        d[5, 1] = -(P["N_vv"] * cs.fabs(vr) + lift["N_uv"] * ur)
        d[5, 5] = -(P["N_rr"] * cs.fabs(rr) + lift["N_ur"] * ur)
        k = rot.T @ cs.vertcat(0, 0, 1)
        weight = P["mass"] * P["gravity"]
        net = weight - P["buoyancy"]
        arm = cs.vertcat(*[weight * P[f"{ax}_g"] - P["buoyancy"] * P[f"{ax}_b"] for ax in "xyz"])
        g = -cs.vertcat(net * k, skew(arm) @ k)
        u2 = ur**2
        bm = cs.SX.zeros(6, 3)
        bm[0, 0] = 1
        bm[3, 0] = P["K_prop"] / P["X_prop"]
        bm[2, 1] = P["Z_uuds"] * u2
        bm[4, 1] = P["M_uuds"] * u2
        bm[1, 2] = P["Y_uudr"] * u2
        bm[5, 2] = P["N_uudr"] * u2
        tau = bm @ u_in - c_mat @ nu_r - d @ nu_r - g
        nu_r_dot = minv @ tau
        turn = skew(nu[3:6]) @ current_body
        eta_dot = cs.vertcat(rot @ nu[0:3], t_mat @ nu[3:6])
        return cs.vertcat(eta_dot, nu_r_dot[0:3] - turn, nu_r_dot[3:6])

    dx = rhs(x)
    h = cs.SX.sym("h")
    k1 = dx
    k2 = rhs(x + h / 2 * k1)
    k3 = rhs(x + h / 2 * k2)
    k4 = rhs(x + h * k3)
    x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    dfdx = cs.densify(cs.jacobian(dx, x))
    dfdu = cs.densify(cs.jacobian(dx, u_in))
    return [
        cs.Function(f"{prefix}_precompute", [p], [m_inv]),
        cs.Function(f"{prefix}_rhs", [x, u_in, cur, p, minv], [dx]),
        cs.Function(f"{prefix}_rk4", [x, u_in, cur, p, minv, h], [x_next]),
        cs.Function(f"{prefix}_jac", [x, u_in, cur, p, minv], [dx, dfdx, dfdu]),
    ]


def main():
    table_rs, build_rs, out_dir = (Path(a) for a in sys.argv[1:4])
    names = parameter_names(table_rs.read_text())
    if len(names) < 40:
        sys.exit(f"found only {len(names)} parameters in {table_rs}")
    zeros = symmetric_zero_names(build_rs.read_text())
    unknown = [n for n in zeros if n not in names]
    if not zeros or unknown:
        sys.exit(f"symmetric zeros {zeros}: not parameters {unknown}")
    out_dir.mkdir(parents=True, exist_ok=True)
    gen = cs.CodeGenerator("prestero_casadi.c", {"casadi_int": "long long int"})
    for f in build(names, [], "cas") + build(names, zeros, "cas_sym"):
        gen.add(f)
    gen.generate(str(out_dir) + "/")
    with open(out_dir / "prestero_casadi.c", "a") as c:
        c.write(
            "\nconst char *cas_sym_zero_parameters(void) {\n"
            f'  return "{",".join(zeros)}";\n}}\n'
        )
    print(
        f"CasADi {cs.__version__}: {len(names)} parameters, symmetric variant with "
        f"{', '.join(zeros)} folded -> {out_dir}/prestero_casadi.c"
    )


if __name__ == "__main__":
    main()
