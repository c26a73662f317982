"""The errata of §5.3–5.6 (soft contact, rigid bilateral contacts, the NCP and the relaxed problem, inverse
dynamics with contacts, :mod:`robokit.errata.chapter5_contacts`): every erratum is confirmed by computation
with a seeded generator, the checks are reproducible, the module's errata are merged into
``robokit.errata.ERRATA``, and the transcriptions and corrections agree with Pinocchio, ProxSuite, scipy or
closed forms where they should, so that each erratum measures the notes and not a strawman. The errata of
§5–5.2 are tested in ``test_errata_ch5.py``."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit import errata
from robokit.cli import main
from robokit.errata import chapter3 as ch3
from robokit.errata import chapter5 as ch5
from robokit.errata import chapter5_contacts as chc
from robokit.errors import InvalidArgument

SEEDS = (0, 7, 20241119)
NOTES = Path(
    os.environ.get("ROBOKIT_NOTES", Path(__file__).resolve().parents[2].parent / "shared" / "course-notes.md")
)


# -- the table ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("erratum", chc.ERRATA, ids=[f"{e.section} {e.title}" for e in chc.ERRATA])
def test_each_chapter5_contacts_erratum_is_confirmed(erratum: errata.Erratum, seed: int) -> None:
    printed, corrected = erratum.check(np.random.default_rng(seed))
    assert math.isfinite(printed) and printed > erratum.threshold, (erratum.title, printed)
    assert corrected < erratum.tolerance, (erratum.title, corrected)


def test_chapter5_contacts_errata_sections() -> None:
    """The merged table (order, counts, fields, sections in the notes) is checked in test_errata_ch2_ch3.py."""
    assert [e.section for e in chc.ERRATA] == [
        *("5.3", "5.3", "5.4.2", "5.4.2", "5.4.3", "5.4.4", "5.5.1", "5.5.1", "5.5.2"),
        *("5.6", "5.6", "5.6"),
    ]
    assert [e.kind for e in chc.ERRATA] == [
        *("error", "remark", "error", "remark", "error", "error", "error", "error", "error"),
        *("error", "error", "remark"),
    ]


@pytest.mark.parametrize("erratum", chc.ERRATA, ids=[f"{e.section} {e.title}" for e in chc.ERRATA])
def test_each_check_is_deterministic_for_a_seed(erratum: errata.Erratum) -> None:
    first = erratum.check(np.random.default_rng(11))
    np.random.default_rng(99).normal(size=10)  # unrelated draws elsewhere change nothing
    assert json.dumps(first) == json.dumps(erratum.check(np.random.default_rng(11)))


def test_errors_come_out_of_the_data() -> None:
    # printed errors that are constants of the mathematics, whatever the inputs: the printed Lagrangian's
    # gradient at the truth (2 J_cᵀλ_c: 2), the exponent of the soft contact's step limit without the max
    # (k^(−½): ½), the growth exponent of the flops a Cholesky of M counts on serial chains (n(n + 1)(2n +
    # 1)/6 whatever the chain: 2.95 over n = 16, 32, 64)
    constant = ("Lagrangian's sign", "because of k", "dense Cholesky")
    for e in chc.ERRATA:
        runs = [e.check(np.random.default_rng(seed)) for seed in range(3)]
        assert len({c for _, c in runs}) > 1, e.title
        if not any(word in e.title for word in constant):
            assert len({p for p, _ in runs}) > 1, e.title


def test_cli_lists_the_chapter5_contacts_errata(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["errata", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    for e in chc.ERRATA:
        assert e.title in out
    assert "NOT CONFIRMED" not in out


@pytest.mark.skipif(not NOTES.exists(), reason=f"course notes not found at {NOTES} (set ROBOKIT_NOTES)")
def test_quotes_are_in_the_notes() -> None:
    text = re.sub(r"\s+", " ", NOTES.read_text(encoding="utf-8"))
    for quote in (
        r"$$\ddot{e} = -K_p e - K_v \dot{e} \quad (5.6.2)$$",
        r"\min_{\ddot{q}, \tau, \lambda_c} \frac{1}{2} \|\ddot{e} + K_p \dot{e} + K_v e\|_2^2",
        "it requires a very stable integrator, since the equation is stiff (because of the max function).",
        r"\lambda_c^\top \underbrace{(J_c(q)\ddot{q} + \gamma_c(q, \dot{q}))}_{\text{equality constraint}}",
        r"\nabla_{\ddot{q}} \mathcal{L} = M(q)(\ddot{q} - \ddot{q}_f) - J_c^\top(q)\lambda_c = 0 \quad (5.4.3)",
        r"\left(G_c(q)\lambda_c + 2\lambda_c^\top a_{c,f}(q, \dot{q}, \ddot{q}_f) \right)}_{a_c(q, \dot{q}, "
        r"\ddot{q}_f)}",
        "The contact problem then corresponds to a *Nonlinear Complementarity Problem (NCP)*:",
        "This is done by removing the complementarity condition, and by regularizing the forces:",
        r"\sqrt{\lambda_{c,x}^2 + \lambda_{c,y}^2} \leq \mu \lambda_{c,n} \\ 0 \leq \lambda_{c,n} \perp a_{c,n} "
        r"\geq 0 \end{cases}$$",
        "This problem becomes convex, which makes it much easier to solve.",
        r"$$\dot{e} = v - v^*$$",
        r"\text{s.t.} \quad M(q)\ddot{q} + C(q, \dot{q}) + G(q) = \tau + J_c^\top(q) \lambda_c$$",
        "Higher values of d also mean higher energy dissipation; in the case of a trampoline, for instance, we "
        "would have a very low d to allow the robot to bounce back.",
        r"\lambda_c = \max(-k \cdot p - b \cdot \dot{p}, 0) \tag{5.3.1}",
        "Note that there might be one, multiple, or no solution to this problem. This depends on whether "
        r"$J_c(q)$ is full rank, not full rank, or if $\gamma_c(q, \dot{q})$ is not in the range space of "
        "$J_c(q)$.",
        "The bottleneck of this method is the computation and inversion of $G_c(q)$, which has a complexity of "
        "$O(n^3)$",
        "as the inversion of $M(q)$ has a complexity of $O(n^3)$. A solution is to exploit the sparsity in the "
        "Cholesky factorization of $M(q)$.",
        "This reduced the complexity to $O(n^2)$ when using a dense Cholesky decomposition.",
        "**Maximum dissipation** states that the contact forces should dissipate at most the kinetic energy:",
    ):
        assert quote in text, quote


# -- §5.6 the gains of the task-space objective --------------------------------------------------------------


def test_task_space_objective_imposes_the_swapped_profile(rng: np.random.Generator) -> None:
    J = rng.normal(size=(3, 3))
    drift, e, e_dot, a_star = rng.normal(size=(4, 3))
    Kp, Kv = 30.0, 4.0
    qdd = chc.printed_task_space_acceleration(J, drift, e, e_dot, a_star, Kp, Kv)
    e_ddot = J @ qdd + drift - a_star
    np.testing.assert_allclose(e_ddot, -Kp * e_dot - Kv * e, atol=1e-9)  # the printed objective's zero
    qdd = chc.task_space_acceleration(J, drift, e, e_dot, a_star, Kp, Kv)
    np.testing.assert_allclose(J @ qdd + drift - a_star, -Kp * e - Kv * e_dot, atol=1e-9)  # (5.6.2)
    # with equal gains the two agree: the entry is about the swap only
    np.testing.assert_allclose(
        chc.printed_task_space_acceleration(J, drift, e, e_dot, a_star, 5.0, 5.0),
        chc.task_space_acceleration(J, drift, e, e_dot, a_star, 5.0, 5.0),
        atol=1e-12,
    )


# -- §5.3–5.6 (issue 12) ---------------------------------------------------------------------------------------


def test_soft_contact_step_limit_is_two_over_omega_without_damping() -> None:
    for mass, k in ((1.0, 1e4), (0.5, 1e6)):
        assert abs(chc.linear_stable_step(mass, k, 0.0) - 2.0 * math.sqrt(mass / k)) < 1e-9 * math.sqrt(
            mass / k
        )
    np.testing.assert_allclose(
        chc.soft_contact_force(np.array([-0.1, 0.1]), np.zeros(2), 10.0, 1.0), [1.0, 0.0]
    )
    assert chc.soft_contact_force(np.array(0.1), np.array(0.0), 10.0, 1.0, clamp=False) == -1.0


def test_lagrangian_gradients_and_dual_objective_shapes(rng: np.random.Generator) -> None:
    n, m = 5, 3
    B = rng.normal(size=(n, n))
    M, J = B @ B.T + np.eye(n), rng.normal(size=(m, n))
    gamma, qdd_f, qdd, lam = rng.normal(size=m), rng.normal(size=n), rng.normal(size=n), rng.normal(size=m)
    g_printed = chc.gradient(lambda x: chc.printed_lagrangian(M, J, gamma, qdd_f, x, lam), qdd)
    g_right = chc.gradient(lambda x: chc.lagrangian(M, J, gamma, qdd_f, x, lam), qdd)
    np.testing.assert_allclose(g_printed, M @ (qdd - qdd_f) + J.T @ lam, atol=1e-9)
    np.testing.assert_allclose(g_right, M @ (qdd - qdd_f) - J.T @ lam, atol=1e-9)  # (5.4.3)
    G, a = J @ np.linalg.solve(M, J.T), rng.normal(size=m)
    assert chc.printed_dual_objective(G, a, lam).shape == (m,)  # a vector: no objective
    star = -np.linalg.solve(G, a)
    assert chc.dual_objective(G, a, star) >= chc.dual_objective(G, a, star + rng.normal(size=m))


def test_contact_problem_agrees_when_sticking_and_readings_differ_when_sliding(
    rng: np.random.Generator,
) -> None:
    B = rng.normal(size=(3, 3))
    G = B @ B.T + np.eye(3)
    a = G @ np.array([0.0, 0.0, -1.0])  # sticking: λ = [0, 0, 1] in the cone
    for lam in (
        chc.coulomb_contact(G, a, 0.5),
        chc.printed_contact_problem(G, a, 0.5, "signorini"),
        chc.printed_contact_problem(G, a, 0.5, "cone"),
        chc._pinocchio_ncp(G, a, 0.5),
    ):
        np.testing.assert_allclose(lam, [0.0, 0.0, 1.0], atol=1e-8)
    with pytest.raises(InvalidArgument):
        chc.printed_contact_problem(G, a, 0.5, "least")
    # sliding: the cone-only minimiser separates (a_n = μ‖a_T‖ > 0), Coulomb's law keeps a_n = 0 and opposes
    G, a, mu = chc._box_on_corner(np.random.default_rng(3))
    lam = chc.coulomb_contact(G, a, mu)
    sigma = G @ lam + a
    if np.linalg.norm(sigma[:2]) > 1e-3:
        assert abs(sigma[2]) < 1e-9 * np.linalg.norm(a)
        np.testing.assert_allclose(lam[:2], -mu * lam[2] * sigma[:2] / np.linalg.norm(sigma[:2]), atol=1e-9)
        cone = chc.printed_contact_problem(G, a, mu, "cone")
        s_cone = G @ cone + a
        assert s_cone[2] > 0.0
        np.testing.assert_allclose(s_cone[2], mu * np.linalg.norm(s_cone[:2]), rtol=1e-6)


def test_relaxed_solution_accelerates_the_contacts_by_minus_r_lambda() -> None:
    model, jid = chc._box(1.0, np.array([0.2, 0.2, 0.2]))
    bottom = chc._corners(np.array([0.2, 0.2, 0.2]))[::2]  # z = −0.1: the bottom face
    G, a = chc._box_contact_problem(model, jid, np.eye(3), bottom, np.zeros(3))
    for r in (1e-3, 1e-2):
        lam = chc.relaxed_forces(G, a, r * np.eye(12), 0.5)
        np.testing.assert_allclose(lam.reshape(4, 3).sum(0), [0.0, 0.0, 9.81], rtol=0.02, atol=1e-9)
        sigma = G @ lam + a
        np.testing.assert_allclose(sigma, -r * lam, atol=1e-9)
        assert chc.printed_relaxed_violation(lam, sigma, 0.5) > 0.0
    assert chc.printed_relaxed_violation(np.array([0.0, 0.0, 1.0]), np.zeros(3), 0.5) == 0.0


def test_error_rate_is_the_twist_difference_at_the_target(rng: np.random.Generator) -> None:
    M = pin.SE3(ch5._random_rotation(rng), rng.normal(size=3))
    v, v_star = rng.normal(size=6), rng.normal(size=6)
    np.testing.assert_allclose(chc.error_rate(M, M, v, v_star), chc.printed_error_rate(v, v_star), atol=1e-12)


def test_task_space_dynamics_holds_the_feet(rng: np.random.Generator) -> None:
    robot = chc._solo12()
    model, data = robot.model, robot.model.createData()
    q, v, _ = chc._solo12_state(rng)
    J, gamma = chc._point_contacts(model, data, q, v, [robot.frame_id(f) for f in chc._FEET])
    M, h = chc._mass_matrix(model, q), pin.nonLinearEffects(model, model.createData(), q, v)
    Jt, target = np.eye(model.nv)[:6], rng.normal(size=6)
    qdd, tau, lam = chc.task_space_dynamics(M, h, J, gamma, Jt, target)
    np.testing.assert_allclose(J @ qdd + gamma, 0.0, atol=1e-8)
    np.testing.assert_allclose(tau[:6], 0.0, atol=1e-8)
    np.testing.assert_allclose(M @ qdd + h, tau + J.T @ lam, atol=1e-7)
    qdd, tau, lam = chc.printed_task_space_dynamics(M, h, J, gamma, Jt, target)
    assert np.linalg.norm(J @ qdd + gamma) > 1e-3  # the printed problem lets the feet accelerate


# -- §5.3 the restitution of the soft contact, §5.4.2 redundant contacts -----------------------------------------


def test_soft_restitution_is_a_function_of_the_damping_ratio(rng: np.random.Generator) -> None:
    mass, k = 1.3, 2e4
    b_of = 2.0 * math.sqrt(k * mass)  # b of ζ = 1
    assert chc.soft_impact_restitution(mass, k, 0.0) == 1.0  # the trampoline: an elastic bounce
    assert chc.soft_impact_restitution(mass, k, b_of) == pytest.approx(math.exp(-2.0), rel=1e-14)
    zetas = np.linspace(0.0, 5.0, 101)
    e = np.array([chc.soft_impact_restitution(mass, k, z * b_of) for z in zetas])
    assert np.all(np.diff(e) < 0.0) and e[-1] < 1e-2  # more damping, more dissipation, at fixed k and m
    for z in (0.05, 0.5, 0.999, 1.001, 2.0):  # the closed form against the impact integrated with the max
        sim = chc.simulated_restitution(mass, k, z * b_of, speed=rng.uniform(0.5, 2.0))
        assert sim == pytest.approx(chc.soft_impact_restitution(mass, k, z * b_of), abs=1e-8)
    # the max ends the push at the force's zero, before p = 0: not the spring-damper's exp(−πζ/√(1 − ζ²))
    assert chc.soft_impact_restitution(mass, k, 0.5 * b_of) > 1.5 * math.exp(-math.pi * 0.5 / math.sqrt(0.75))
    # the same ζ, the same e; twice b on a contact 16 times stiffer dissipates less
    assert chc.soft_impact_restitution(4 * mass, k, 2 * 0.3 * b_of) == pytest.approx(
        chc.soft_impact_restitution(mass, k, 0.3 * b_of), rel=1e-13
    )
    assert chc.soft_impact_restitution(mass, 16 * k, 0.6 * b_of) > chc.soft_impact_restitution(
        mass, k, 0.3 * b_of
    )


def test_redundant_soles_minimum_norm_forces_are_orthogonal_to_the_null_space(
    rng: np.random.Generator,
) -> None:
    from scipy.linalg import null_space

    from robokit import contact

    robot = ch3._robot("talos")
    contacts = chc._sole_corners(0.5)
    q = robot.q0.copy()
    J = contact.jacobian(robot, q, contacts)
    assert J.shape == (24, robot.model.nv) and np.linalg.matrix_rank(J) == 12
    tau = np.concatenate([np.zeros(6), rng.normal(size=robot.model.nv - 6)])
    solution = contact.bilateral(robot, q, np.zeros(robot.model.nv), tau, contacts)
    assert solution.redundant
    N = null_space(J.T)
    assert N.shape[1] == 12
    np.testing.assert_allclose(N.T @ solution.forces, 0.0, atol=1e-8 * np.linalg.norm(solution.forces))


# -- §5.4.3 the Cholesky of M, counted --------------------------------------------------------------------------


def _legged(legs: int, rng: np.random.Generator) -> robokit.Robot:
    """A free-flyer with ``legs`` legs of 3 revolute joints about random axes: depth 6 + 3 whatever the legs."""
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, ch5._random_inertia(rng), pin.SE3.Identity())
    for leg in range(legs):
        parent = base
        for i in range(3):
            axis = rng.normal(size=3)
            parent = model.addJoint(
                parent,
                pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
                pin.SE3(np.eye(3), rng.normal(scale=0.1, size=3)),
                f"leg{leg}_{i}",
            )
            model.appendBodyToJoint(parent, ch5._random_inertia(rng), pin.SE3.Identity())
    return robokit.Robot(model, name=f"legged_{legs}")


def test_counted_dense_cholesky_is_a_third_of_n_cubed(rng: np.random.Generator) -> None:
    for n in (1, 5, 12):
        B = rng.normal(size=(n, n))
        M = B @ B.T + n * np.eye(n)
        L, flops, fill = chc.counted_cholesky(M)
        np.testing.assert_allclose(L.T @ L, M, atol=1e-12 * np.abs(M).max())
        assert np.allclose(L, np.tril(L)) and flops == n * (n + 1) * (2 * n + 1) // 6 and fill == 0


def test_tree_cholesky_has_no_fill_in_and_costs_linearly_in_the_legs(rng: np.random.Generator) -> None:
    tree, dense, sizes = [], [], []
    for legs in (2, 4, 6, 8):
        robot = _legged(legs, rng)
        q = robot.random_configuration(rng)
        M = chc._mass_matrix(robot.model, q)
        S = chc.tree_pattern(robot)
        assert not M[~S].any()  # M has the sparsity of the tree (exact zeros)
        L, flops, fill = chc.counted_cholesky(M, S)
        assert fill == 0 and not L[~np.tril(S)].any()  # L has the sparsity of M
        np.testing.assert_allclose(L, chc.pinocchio_factor(robot.model, q), atol=1e-12 * np.abs(L).max())
        assert flops == 91 + 194 * legs  # Σ (d_k + 1)²: the base's 1 … 36, then 49 + 64 + 81 per leg
        tree.append(flops)
        dense.append(chc.counted_cholesky(M)[1])
        sizes.append(robot.model.nv)
        # the order matters: eliminating from the root (a dense-style LLᵀ on this ordering) fills in
        reverse = np.arange(robot.model.nv)[::-1]
        _, root_first, root_fill = chc.counted_cholesky(
            M[np.ix_(reverse, reverse)], S[np.ix_(reverse, reverse)]
        )
        assert root_fill > 0 and root_first > flops
    # O(n) at bounded depth: every two legs added (6 coordinates) cost the same, while the dense count is cubic
    assert len(set(np.diff(sizes).tolist())) == 1 and len(set(np.diff(tree).tolist())) == 1
    assert chc.growth_exponent(np.array(sizes), np.array(dense)) > 2.5  # dense: O(n³)


def test_serial_chain_has_no_sparsity_to_exploit() -> None:
    chain = robokit.serial_chain(20, axes="random", rng=3)
    q = chain.random_configuration(np.random.default_rng(3))
    M = chc._mass_matrix(chain.model, q)
    assert chc.tree_pattern(chain).all()
    assert (
        chc.counted_cholesky(M, chc.tree_pattern(chain))[1] == chc.counted_cholesky(M)[1] == 20 * 21 * 41 // 6
    )


def test_back_substitution_gives_the_delassus_matrix(rng: np.random.Generator) -> None:
    robot = chc._solo12()
    model = robot.model
    q, v, _ = chc._solo12_state(rng)
    M = chc._mass_matrix(model, q)
    L, _, _ = chc.counted_cholesky(M, chc.tree_pattern(robot))
    J, _ = chc._point_contacts(model, model.createData(), q, v, [robot.frame_id(f) for f in chc._FEET])
    W, flops = chc.counted_back_substitution(L, J.T)
    np.testing.assert_allclose(W.T @ W, J @ np.linalg.solve(M, J.T), atol=1e-10)
    assert flops < J.shape[0] * model.nv**2  # O(m n d), d = 9 < n = 18


def test_the_complexity_erratum_cites_the_benchmark() -> None:
    (e,) = [e for e in chc.ERRATA if e.section == "5.4.3"]
    assert e.kind == "error" and "robokit bench contact" in e.metric and "Counts, not times" in e.metric
    assert "O(n²) when using a dense Cholesky" in e.printed and "n³/3" in e.corrected


# -- §5.5.1 maximum dissipation ----------------------------------------------------------------------------------


def test_friction_along_the_slip_injects_energy_yet_meets_the_printed_bound(rng: np.random.Generator) -> None:
    from robokit import contact

    robot = chc._cube()
    model = robot.model
    mu, dt = 0.5, 1e-3
    contacts = chc._cube_contacts(mu)
    q = chc._cube_resting(0.4)
    v = np.array([0.8, -0.3, 0.0, 0.0, 0.0, 1.5])
    solution = contact.unilateral(robot, q, v, np.zeros(6), contacts, dt=dt, solver="pinocchio_admm")
    p = dt * np.asarray(solution.forces)
    J = contact.jacobian(robot, q, contacts)
    M = chc._mass_matrix(model, q)
    v_free = v + dt * pin.aba(model, model.createData(), q, v, np.zeros(6))
    kinetic = 0.5 * v_free @ M @ v_free
    _, best = chc.contact_dissipation(M, J, v_free, p)
    *_, reversed_, frictionless = chc.disc_samples(rng, p, mu, 10)
    d_reversed = chc.contact_dissipation(M, J, v_free, reversed_)[1]
    d_none = chc.contact_dissipation(M, J, v_free, frictionless)[1]
    assert best > 0.0 > d_reversed and abs(d_none) < 1e-2 * best  # the normal impulses do little work
    assert best <= kinetic and d_reversed <= kinetic  # both "dissipate at most the kinetic energy"
    for sample in chc.disc_samples(rng, p, mu, 50)[:-2]:
        tangential = sample.reshape(4, 3)
        assert np.all(np.hypot(tangential[:, 0], tangential[:, 1]) <= mu * tangential[:, 2] * (1 + 1e-12))
        assert chc.contact_dissipation(M, J, v_free, sample)[1] <= best * (1 + 1e-9)
