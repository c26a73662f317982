// robokit.simulation._step — the compiled step of robokit.simulation.Simulator's rigid NCP model (§5.5.1 at
// the velocity level, §7 intro: detect → resolve → integrate), an accelerator of its Python loop.
//
// One step is Simulator._step with model="ncp" (robokit/simulation/simulator.py), written again
// with Eigen in place of numpy and the same Pinocchio and Coal calls. Read the Python first: it states the
// model. Per step:
//
//   1. detect (robokit/contact/detection.py, _Detector.run): pinocchio::computeCollisions(model, data,
//      geometry model, geometry data, q) on the detector's own GeometryData (its per-pair requests, with
//      enable_contact and the security margin that Python set), then computeContactPatches; per colliding pair,
//      the points of its patches (or Coal's contacts without patches) in Coal's order: witness points x₁, x₂,
//      C = (x₁ + x₂)/2, penetration (x₁ − x₂)·n₁₂ (> 0: overlap), normal ±n₁₂ into the body; non-finite
//      points dropped;
//   2. J_c rows R_cᵀ(J_C − J_O) (robokit/contact/kinematics.py, the SPEC's convention) with R_c = [t₁ t₂ n] by
//      robokit._conventions.contact_rotation's rule, from the WORLD joint Jacobians of computeJointJacobians:
//      row i of a contact at p is [tᵢ | p × tᵢ] applied to the columns of the body's joints minus those of the
//      other side's;
//   3. v_f = v + dt·ABA(q, v, τ); G = dt J_c M⁻¹ J_cᵀ (computeMinverse, symmetrised) and g = J_c v_f plus the
//      shift of the normal rows, (φ if φ > 0 else β φ)/dt with the gap φ = −penetration;
//   4. the NCP, by solver="pinocchio_pgs" (the default: Pinocchio's PGS loop and its own Coulomb-cone step,
//      pinocchio::PGSConstraintProjectionStepOnSet, on the impulses as Simulator._ncp_solve hands them) or
//      solver="pgs" (robokit.contact.ncp._pgs, step "cone", ω = 1: warm start projected on the cones, then
//      sweeps λᵢ ← P_{K_μ}(λᵢ − σ̃ᵢ / λ_max(G_ii)), σ̃ᵢ = σᵢ + μ‖σ_{i,T}‖ e_n, stopping when the NCP residual —
//      the worst of the cone violation, the distance of σ̃ to K_μ* and |λᵢᵀσ̃ᵢ| — is at most the tolerance);
//      the warm start of a point is the previous step's λ of the nearest previous point of the same pair within
//      kWarmRadius (2 mm) whose normal is within 0.1 rad of its own (0 when none), Simulator's rule (_warm_start);
//   5. v⁺ = v_f + dt M⁻¹J_cᵀλ, q⁺ = integrate(q, dt v⁺) (normalised), with the Python loop's failure rules: a
//      solver that did not converge (when the run stops on failures), |v⁺| > max_speed or non-finite, a
//      non-finite q⁺ leave the state where it was and say why.
//
// Sparsity: contacts only couple through M⁻¹ within one kinematic tree (a free box is its own tree), so G is
// kept as 3×3 blocks between contacts whose bodies share a tree (the upper ones computed, the lower ones their
// transposes), and M⁻¹J_cᵀ only on their trees' columns. The products are therefore summed in another order
// than numpy's: the two backends agree to rounding, and are tested on outcomes
// (tests/simulation/test_compiled_step.py).
//
// Built as an optional extension (setup.py, flags from Pinocchio's CMake package for a consumer of
// pinocchio::pinocchio_collision): when it is missing the simulator runs its Python loop. It resolves
// libpinocchio_default, libpinocchio_collision and libcoal from the process (`import pinocchio` loads them);
// robokit.simulation._compiled refuses it when its Pinocchio version or API_VERSION differs.
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <boost/python/converter/registered.hpp>
#include <boost/python/converter/from_python.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/collision/collision.hpp>
#include <pinocchio/algorithm/solvers/pgs-solver.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

namespace bpc = boost::python::converter;
using Model = pinocchio::Model;
using Data = pinocchio::Data;
using GeometryModel = pinocchio::GeometryModel;
using GeometryData = pinocchio::GeometryData;
using VectorXd = Eigen::VectorXd;
using MatrixXd = Eigen::MatrixXd;
using Vector3d = Eigen::Vector3d;
using Matrix3d = Eigen::Matrix3d;
using Clock = std::chrono::steady_clock;

constexpr int kApiVersion = 2;  // robokit/simulation/_compiled.py's _CORE_API (2: the warm start by position)
constexpr const char* kCapsule = "robokit.simulation._step.Stepper";
constexpr int kPerStep = 7, kPerContact = 10;  // numbers per step and per contact in run()'s output

// what a step ends with (robokit/simulation/_compiled.py: STATUS)
enum Status { kOk = 0, kNotConverged = 1, kTooFast = 2, kNonFiniteVelocity = 3, kNonFiniteState = 4, kError = 5 };
// why the solver stopped (robokit/simulation/_compiled.py: SOLVER_REASONS)
enum SolverReason { kConverged = 0, kMaxIterations = 1, kDiverged = 2, kNoContact = 3, kNonFiniteForces = 4 };
// the NCP solvers (robokit/simulation/_compiled.py: SOLVERS)
enum Solver { kPGS = 0, kPinocchioPGS = 1 };

// -- a collision pair as the detector prepared it (robokit.contact.detection._Detector.pairs) --------------

struct Pair {
  int cpair = 0;          // index in the geometry model's collisionPairs
  double sign = 1.0;      // turns Coal's normal (shape 1 → shape 2) into the normal into the body
  std::vector<int> cols;  // J_c's columns: the body's joints' dofs minus the other side's ...
  std::vector<double> col_sign;  // ... with +1 (body) or −1 (other side)
  std::vector<int> trees;        // the kinematic trees (child joints of the universe) the two sides sit on
  std::vector<int> tree_cols;    // all columns of those trees (where M⁻¹J_cᵀ can be non-zero)
};

// -- one step's output ----------------------------------------------------------------------------------------

struct StepOut {
  std::vector<int> pair, index;          // per contact: the pair n and the point k within the pair
  std::vector<Vector3d> point, normal;   // world C and normal into the body
  std::vector<double> penetration;
  VectorXd lam;                          // (3K,) λ per contact [t₁, t₂, n]
  long long iterations = 0;
  bool converged = true;
  double complementarity = 0.0, penetration_max = 0.0, speed = 0.0;
  int status = kOk, solver_reason = kNoContact;
  std::string message;

  void clear() {  // keeps the buffers' capacity
    pair.clear();
    index.clear();
    point.clear();
    normal.clear();
    penetration.clear();
    lam.resize(0);
    iterations = 0;
    converged = true;
    complementarity = penetration_max = speed = 0.0;
    status = kOk;
    solver_reason = kNoContact;
    message.clear();
  }
};

// -- the exact cone projection (robokit.contact.cones.project3) -------------------------------------------

inline Vector3d project3(double t1, double t2, double n, double mu) {
  const double t = std::hypot(t1, t2);
  if (t <= mu * n) return Vector3d(t1, t2, n);
  if (mu * t <= -n) return Vector3d::Zero();
  const double alpha = (mu * t + n) / (1.0 + mu * mu);
  if (t == 0.0) return Vector3d(0.0, 0.0, std::max(n, 0.0));
  const double scale = alpha * mu / t;
  return Vector3d(scale * t1, scale * t2, alpha);
}

// robokit.contact.cones._project_rows on one row (the vectorised form of the residual)
inline Vector3d project_row(const Vector3d& x, double mu) {
  const double t = std::hypot(x[0], x[1]), n = x[2];
  if (t <= mu * n) return x;
  if (mu * t <= -n) return Vector3d::Zero();
  const double alpha = (mu * t + n) / (1.0 + mu * mu);
  const double scale = t > 0.0 ? alpha * mu / t : 0.0;
  return Vector3d(scale * x[0], scale * x[1], alpha);
}

// -- the NCP on 3×3 blocks --------------------------------------------------------------------------------

struct Blocks {
  int K = 0;
  std::vector<std::vector<std::pair<int, Matrix3d>>> rows;  // per contact i: (j, G_ij) for coupled j
  std::vector<double> mu;

  // σ = G λ + g
  void sigma(const VectorXd& lam, const VectorXd& g, VectorXd& out) const {
    out = g;
    for (int i = 0; i < K; ++i)
      for (const auto& [j, B] : rows[i]) out.segment<3>(3 * i).noalias() += B * lam.segment<3>(3 * j);
  }
};

// robokit.contact.ncp._residual (unilateral blocks with De Saxcé's correction): the worst of the three
double residual(const Blocks& P, const VectorXd& lam, const VectorXd& sigma) {
  double cone = 0.0, dual = 0.0, comp = 0.0;
  for (int i = 0; i < P.K; ++i) {
    const double mu = P.mu[i];
    const Vector3d L = lam.segment<3>(3 * i);
    Vector3d S = sigma.segment<3>(3 * i);
    S[2] += mu * std::hypot(S[0], S[1]);
    cone = std::max(cone, (L - project_row(L, mu)).norm());
    dual = std::max(dual, project_row(-S, mu).norm());
    comp = std::max(comp, std::abs(L[0] * S[0] + L[1] * S[1] + L[2] * S[2]));
  }
  return std::max(cone, std::max(dual, comp));
}

// robokit.contact.ncp._pgs with step="cone", ω = 1: λ (warm start in, answer out), the sweeps, the reason
int pgs(const Blocks& P, const VectorXd& g, VectorXd& lam, double tol, long long iters, long long& sweeps) {
  const int K = P.K;
  std::vector<double> h(K, 0.0);
  for (int i = 0; i < K; ++i) {
    for (const auto& [j, B] : P.rows[i]) {
      if (j != i) continue;
      Eigen::SelfAdjointEigenSolver<Matrix3d> eig(B, Eigen::EigenvaluesOnly);
      const double top = eig.eigenvalues()[2];
      h[i] = top > 0.0 ? 1.0 / top : 0.0;
    }
  }
  for (int i = 0; i < K; ++i)  // the warm start inside the cones
    lam.segment<3>(3 * i) = project3(lam[3 * i], lam[3 * i + 1], lam[3 * i + 2], P.mu[i]);
  VectorXd sigma;
  P.sigma(lam, g, sigma);
  sweeps = 0;
  if (residual(P, lam, sigma) <= tol) return kConverged;
  VectorXd last = lam;
  for (long long sweep = 1; sweep <= iters; ++sweep) {
    for (int i = 0; i < K; ++i) {
      Vector3d si = g.segment<3>(3 * i);
      for (const auto& [j, B] : P.rows[i]) si.noalias() += B * lam.segment<3>(3 * j);
      const double m = P.mu[i];
      const double sn = si[2] + m * std::hypot(si[0], si[1]);
      lam.segment<3>(3 * i) =
          project3(lam[3 * i] - h[i] * si[0], lam[3 * i + 1] - h[i] * si[1], lam[3 * i + 2] - h[i] * sn, m);
    }
    sweeps = sweep;
    if (!lam.allFinite()) {
      lam = last;
      return kDiverged;
    }
    P.sigma(lam, g, sigma);
    if (residual(P, lam, sigma) <= tol) return kConverged;
    last = lam;
  }
  return kMaxIterations;
}

// Pinocchio's PGSConstraintSolverTpl::solveImpl (what Simulator's solver="pinocchio_pgs" calls through
// pin.PGSConstraintSolver on pin.DelassusOperatorDense(G / dt)), on the blocks of the point contacts, in the
// units Simulator._ncp_solve hands it: the impulses p = dt λ (warm start dt λ₀), the Delassus matrix G/dt made
// symmetric, ½(G + Gᵀ)/dt, as the dense operator does, the feasibility tolerances tol and the complementarity
// tolerance tol·dt; per sweep and contact the velocity σᵢ = gᵢ + Σⱼ G_ij λⱼ and
// Pinocchio's own projection step on its Coulomb cone (normal, then tangential update, and the block's
// feasibility); stop when the absolute criteria (primal, dual feasibility, complementarity ≤ tol) or the
// relative one (‖Δλ‖∞ ≤ tol · max(‖λ‖∞, ‖λ_prev‖∞)) hold, after at most max_iterations + 1 sweeps.
int pinocchio_pgs(const Blocks& P, const VectorXd& g, VectorXd& lam, double dt, double tol, long long max_iter,
                  long long& iterations) {
  using Cone = pinocchio::CoulombFrictionConeTpl<double>;
  using StepOnCone = pinocchio::PGSConstraintProjectionStepOnSet<Cone>;
  const int K = P.K;
  std::vector<std::vector<std::pair<int, Matrix3d>>> rows(K);
  std::vector<Matrix3d> diag(K, Matrix3d::Zero());
  {
    std::vector<const Matrix3d*> at(static_cast<size_t>(K) * K, nullptr);  // G_ij by (i, j)
    for (int i = 0; i < K; ++i)
      for (const auto& [j, B] : P.rows[i]) at[static_cast<size_t>(i) * K + j] = &B;
    for (int i = 0; i < K; ++i) {
      rows[i].reserve(P.rows[i].size());
      for (const auto& [j, B] : P.rows[i]) {
        const Matrix3d S = (0.5 / dt) * (B + at[static_cast<size_t>(j) * K + i]->transpose());
        rows[i].emplace_back(j, S);
        if (j == i) diag[i] = S;
      }
    }
  }
  VectorXd x = dt * lam, x_previous;  // the impulses p = dt λ
  double x_previous_norm_inf = x.lpNorm<Eigen::Infinity>();
  bool abs_reached = false, rel_reached = false;
  long long it = 0;
  for (; it <= max_iter; ++it) {
    x_previous = x;
    double complementarity = 0.0, dual = 0.0, primal = 0.0;
    for (int i = 0; i < K; ++i) {
      Vector3d velocity = g.segment<3>(3 * i);
      for (const auto& [j, B] : rows[i]) velocity.noalias() += B * x.segment<3>(3 * j);
      const double mu = P.mu[i];
      const Cone cone(mu);
      StepOnCone step(1.0, cone);
      auto impulse = x.segment<3>(3 * i);
      step.project(diag[i], impulse, velocity);
      step.computeFeasibility(impulse, velocity);
      complementarity = std::max(complementarity, step.complementarity);
      dual = std::max(dual, step.dual_feasibility);
      primal = std::max(primal, step.primal_feasibility);
    }
    abs_reached = primal <= tol && dual <= tol && complementarity <= tol * dt;
    const double proximal = (x - x_previous).lpNorm<Eigen::Infinity>();
    const double x_norm_inf = x.lpNorm<Eigen::Infinity>();
    rel_reached = proximal <= tol * std::max(x_norm_inf, x_previous_norm_inf);
    if (abs_reached || rel_reached) break;
    x_previous_norm_inf = x_norm_inf;
  }
  iterations = it;
  lam = x / dt;
  if (!lam.allFinite()) {  // Simulator._ncp_solve: non-finite forces are zeros and a failed solve
    lam.setZero();
    return kNonFiniteForces;
  }
  return abs_reached || rel_reached ? kConverged : kMaxIterations;
}

// -- one step ---------------------------------------------------------------------------------------------

struct Workspace {
  VectorXd v_free, v_next, q_next, g, sigma;
  MatrixXd Minv;
  std::vector<double> Jv;   // per contact row r: the values on its pair's columns (3 rows per contact)
  MatrixXd MJt;              // nv × 3K: M⁻¹J_cᵀ (non-zero on the contact's trees' columns only)
  Blocks P;
};

struct Stepper {
  int nq = 0, nv = 0;
  std::vector<Pair> pairs;
  double dt = 0.0, tol = 0.0, beta = 0.0, max_speed = 0.0;
  long long max_iter = 0;
  bool patches = true, stop = true, normalize = false;
  int solver = kPGS;
  // the previous step's contacts (pair, point, normal, λ): the warm start by position
  std::vector<int> warm_pair;
  std::vector<Vector3d> warm_point, warm_normal, warm_lam;
  StepOut out;     // the buffers of the steps, kept between calls
  Workspace work;
  VectorXd q_next, v_next;
};

// The warm start's rule, robokit.simulation.simulator.WARM_RADIUS and WARM_ANGLE: a point takes the λ of the
// nearest previous point of its pair within 2 mm whose normal is within 0.1 rad of its own.
constexpr double kWarmRadius = 2e-3;
const double kWarmCos = std::cos(0.1);

void clear_warm(Stepper& S) {
  S.warm_pair.clear();
  S.warm_point.clear();
  S.warm_normal.clear();
  S.warm_lam.clear();
}

void destroy(PyObject* capsule) {
  delete static_cast<Stepper*>(PyCapsule_GetPointer(capsule, kCapsule));
}


// R_c's tangents by robokit._conventions.contact_rotation's rule
inline void tangents(const Vector3d& n, Vector3d& t1, Vector3d& t2) {
  int idx = 0;
  double best = std::abs(n[0]);
  for (int k = 1; k < 3; ++k) {
    if (std::abs(n[k]) < best) {  // the first of equal ones, as numpy's argmin
      best = std::abs(n[k]);
      idx = k;
    }
  }
  t1 = n * (-n[idx]);
  t1[idx] += 1.0;
  t1 /= std::sqrt(t1.dot(t1));
  t2 = n.cross(t1);
}

bool share_tree(const Pair& a, const Pair& b) {
  for (int x : a.trees)
    for (int y : b.trees)
      if (x == y) return true;
  return false;
}

void step(Stepper& S, Workspace& W, const Model& model, Data& data, const GeometryModel& gm, GeometryData& gd,
          const VectorXd& q, const VectorXd& v, const VectorXd& tau, const double* mu_pair, StepOut& out,
          VectorXd& q_out, VectorXd& v_out) {
  out.clear();
  // 1. detection
  pinocchio::computeCollisions(model, data, gm, gd, q, false);
  if (S.patches) pinocchio::computeContactPatches(gm, gd);
  const int npairs = static_cast<int>(S.pairs.size());
  for (int n = 0; n < npairs; ++n) {
    const Pair& pr = S.pairs[n];
    const coal::CollisionResult& res = gd.collisionResults[pr.cpair];
    if (!res.isCollision()) continue;
    int count = 0;
    auto add = [&](const Vector3d& p1, const Vector3d& p2, const Vector3d& N) {
      const double pen = (p1 - p2).dot(N);
      const Vector3d normal = N * pr.sign, point = 0.5 * (p1 + p2);
      const int k = count++;
      if (!(std::isfinite(pen) && point.allFinite() && normal.allFinite())) return;  // a degenerate pair
      out.pair.push_back(n);
      out.index.push_back(k);
      out.point.push_back(point);
      out.normal.push_back(normal);
      out.penetration.push_back(pen);
    };
    if (S.patches) {
      const coal::ContactPatchResult& patches = gd.contactPatchResults[pr.cpair];
      for (size_t c = 0; c < patches.numContactPatches(); ++c) {
        const coal::ContactPatch& patch = patches.getContactPatch(c);
        const Vector3d N = patch.getNormal();
        for (size_t i = 0; i < patch.size(); ++i) add(patch.getPointShape1(i), patch.getPointShape2(i), N);
      }
    } else {
      for (size_t c = 0; c < res.numContacts(); ++c) {
        const coal::Contact& ct = res.getContact(c);
        add(ct.nearest_points[0], ct.nearest_points[1], ct.normal);
      }
    }
  }
  const int K = static_cast<int>(out.pair.size());
  for (double p : out.penetration) out.penetration_max = std::max(out.penetration_max, p);

  // 2.–3. free motion, J_c, G, g
  const double dt = S.dt;
  W.v_free = v + dt * pinocchio::aba(model, data, q, v, tau);
  if (K == 0) {
    W.v_next = W.v_free;
    out.lam.resize(0);
    out.solver_reason = kNoContact;
  } else {
    pinocchio::computeJointJacobians(model, data, q);
    pinocchio::computeMinverse(model, data, q);
    W.Minv = data.Minv;
    W.Minv.triangularView<Eigen::StrictlyLower>() = W.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    const int m = 3 * K;
    W.Jv.clear();
    std::vector<int> offset(K + 1, 0);
    for (int k = 0; k < K; ++k) offset[k + 1] = offset[k] + 3 * static_cast<int>(S.pairs[out.pair[k]].cols.size());
    W.Jv.assign(offset[K], 0.0);
    W.g.setZero(m);
    W.MJt.setZero(S.nv, m);
    for (int k = 0; k < K; ++k) {
      const Pair& pr = S.pairs[out.pair[k]];
      const Vector3d& N = out.normal[k];
      const Vector3d& p = out.point[k];
      Vector3d t1, t2;
      tangents(N, t1, t2);
      const Vector3d axes[3] = {t1, t2, N};
      const int nc = static_cast<int>(pr.cols.size());
      for (int i = 0; i < 3; ++i) {
        const Vector3d moment = p.cross(axes[i]);  // row [tᵢ | p × tᵢ] on the WORLD joint Jacobian
        double* row = &W.Jv[offset[k] + i * nc];
        double gi = 0.0;
        for (int c = 0; c < nc; ++c) {
          const int col = pr.cols[c];
          const auto Jcol = data.J.col(col);
          row[c] = pr.col_sign[c] * (axes[i].dot(Jcol.head<3>()) + moment.dot(Jcol.tail<3>()));
          gi += row[c] * W.v_free[col];
        }
        W.g[3 * k + i] = gi;
        auto out_col = W.MJt.col(3 * k + i);
        for (int r : pr.tree_cols) {
          double s = 0.0;
          for (int c = 0; c < nc; ++c) s += W.Minv(r, pr.cols[c]) * row[c];
          out_col[r] = s;
        }
      }
      const double gap = -out.penetration[k];
      W.g[3 * k + 2] += (gap > 0.0 ? gap : S.beta * gap) / dt;
    }
    // G's blocks between contacts on a common tree, G_ij for j ≥ i and G_ji = G_ijᵀ (G is symmetric)
    Blocks& P = W.P;
    P.K = K;
    if (static_cast<int>(P.rows.size()) < K) P.rows.resize(K);
    for (int i = 0; i < K; ++i) P.rows[i].clear();  // keeps their capacity
    P.mu.resize(K);
    for (int i = 0; i < K; ++i) {
      const Pair& pi = S.pairs[out.pair[i]];
      P.mu[i] = mu_pair[out.pair[i]];
      const int nc = static_cast<int>(pi.cols.size());
      for (int j = i; j < K; ++j) {
        if (!share_tree(pi, S.pairs[out.pair[j]])) continue;
        Matrix3d B;
        for (int a = 0; a < 3; ++a) {
          const double* row = &W.Jv[offset[i] + a * nc];
          for (int b = 0; b < 3; ++b) {
            const double* col = W.MJt.col(3 * j + b).data();
            double s = 0.0;
            for (int c = 0; c < nc; ++c) s += row[c] * col[pi.cols[c]];
            B(a, b) = dt * s;
          }
        }
        P.rows[i].emplace_back(j, B);
        if (j != i) P.rows[j].emplace_back(i, B.transpose());
      }
    }
    // 4. the NCP by PGS, warm-started by position (the nearest previous point of the pair, see kWarmRadius)
    out.lam.setZero(m);
    for (int k = 0; k < K; ++k) {
      double best = kWarmRadius * kWarmRadius;
      int found = -1;
      for (size_t w = 0; w < S.warm_pair.size(); ++w) {
        if (S.warm_pair[w] != out.pair[k] || S.warm_normal[w].dot(out.normal[k]) < kWarmCos) continue;
        const double d = (S.warm_point[w] - out.point[k]).squaredNorm();
        if (d < best) {
          best = d;
          found = static_cast<int>(w);
        }
      }
      if (found >= 0) out.lam.segment<3>(3 * k) = S.warm_lam[found];
    }
    out.solver_reason = S.solver == kPinocchioPGS
                            ? pinocchio_pgs(P, W.g, out.lam, dt, S.tol, S.max_iter, out.iterations)
                            : pgs(P, W.g, out.lam, S.tol, S.max_iter, out.iterations);
    out.converged = out.solver_reason == kConverged;
    // 5. v⁺, σ, complementarity, the warm start of the next step
    W.v_next = W.v_free;
    for (int k = 0; k < K; ++k) {
      const Pair& pr = S.pairs[out.pair[k]];
      for (int i = 0; i < 3; ++i) {
        const double l = dt * out.lam[3 * k + i];
        const auto col = W.MJt.col(3 * k + i);
        for (int r : pr.tree_cols) W.v_next[r] += col[r] * l;
      }
    }
    P.sigma(out.lam, W.g, W.sigma);
    for (int k = 0; k < K; ++k) {
      const double s1 = W.sigma[3 * k], s2 = W.sigma[3 * k + 1], sn = W.sigma[3 * k + 2];
      const double slip = std::sqrt(s1 * s1 + s2 * s2);
      const double c = std::abs(out.lam[3 * k] * s1 + out.lam[3 * k + 1] * s2 + out.lam[3 * k + 2] * (sn + P.mu[k] * slip));
      out.complementarity = std::max(out.complementarity, c);
    }
    S.warm_pair.assign(out.pair.begin(), out.pair.end());
    S.warm_point.assign(out.point.begin(), out.point.end());
    S.warm_normal.assign(out.normal.begin(), out.normal.end());
    S.warm_lam.resize(K);
    for (int k = 0; k < K; ++k) S.warm_lam[k] = out.lam.segment<3>(3 * k);
  }
  // the failure rules of Simulator._step
  if (!out.converged && S.stop) {
    out.status = kNotConverged;
    return;
  }
  double speed = 0.0;
  bool finite = true;
  for (int i = 0; i < S.nv; ++i) {
    const double a = std::abs(W.v_next[i]);
    if (!std::isfinite(a)) finite = false;
    speed = std::max(speed, a);
  }
  out.speed = speed;
  if (!finite) {
    out.status = kNonFiniteVelocity;
    return;
  }
  if (!(speed <= S.max_speed)) {
    out.status = kTooFast;
    return;
  }
  W.q_next.resize(S.nq);
  pinocchio::integrate(model, q, dt * W.v_next, W.q_next);
  if (S.normalize) pinocchio::normalize(model, W.q_next);
  if (!W.q_next.allFinite()) {
    out.status = kNonFiniteState;
    return;
  }
  q_out = W.q_next;
  v_out = W.v_next;
}

// -- Python -----------------------------------------------------------------------------------------------

template <class T>
T* lvalue(PyObject* obj, const char* what) {
  void* p = bpc::get_lvalue_from_python(obj, bpc::registered<T>::converters);
  if (!p) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "expected a %s, received %s", what, Py_TYPE(obj)->tp_name);
  }
  return static_cast<T*>(p);
}

struct Buffer {
  Py_buffer view{};
  bool held = false;
  ~Buffer() {
    if (held) PyBuffer_Release(&view);
  }
  bool get(PyObject* obj, Py_ssize_t n, const char* name) {
    if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return false;
    held = true;
    const char* f = view.format ? view.format : "B";
    if (view.itemsize != 8 || !(f[0] == 'd' || (f[0] == '<' && f[1] == 'd') || (f[0] == '=' && f[1] == 'd'))) {
      PyErr_Format(PyExc_TypeError, "%s: expected a contiguous float64 array", name);
      return false;
    }
    if (n >= 0 && view.len != n * 8) {
      PyErr_Format(PyExc_ValueError, "%s: expected %zd numbers, received %zd", name, n, view.len / 8);
      return false;
    }
    return true;
  }
  const double* data() const { return static_cast<const double*>(view.buf); }
  Py_ssize_t size() const { return view.len / 8; }
};

std::vector<int> column_mask_support(const Model& model, int joint) {
  std::vector<int> cols;
  if (joint <= 0) return cols;
  for (auto s : model.supports[joint]) {
    if (s == 0) continue;
    const auto& jm = model.joints[s];
    for (int c = 0; c < jm.nv(); ++c) cols.push_back(jm.idx_v() + c);
  }
  return cols;
}

int tree_of(const Model& model, int joint) {
  if (joint <= 0) return -1;
  const auto& sup = model.supports[joint];  // [0, root child, ..., joint]
  return sup.size() > 1 ? static_cast<int>(sup[1]) : joint;
}

const char* make_doc =
    "make(model, pairs, options) -> capsule\n\n"
    "The stepper of one robot: pairs (n × 4 float64, C-contiguous): per pair of the detector (robokit.contact."
    "detection._Detector.pairs) its collision-pair index, the sign turning Coal's normal into the body's, the body's"
    " joint and the other side's joint (0: the world); options (9 float64): dt, tolerance, max_iterations, β,"
    " max_speed, patches (0/1), stop on failure (0/1), normalize (0/1), solver (0: robokit's pgs, 1: Pinocchio's"
    " PGS).";

PyObject* make(PyObject*, PyObject* args) {
  PyObject *pmodel, *ppairs, *popts;
  if (!PyArg_ParseTuple(args, "OOO", &pmodel, &ppairs, &popts)) return nullptr;
  Model* model = lvalue<Model>(pmodel, "pinocchio.Model");
  if (!model) return nullptr;
  Buffer pairs, opts;
  if (!pairs.get(ppairs, -1, "pairs") || !opts.get(popts, 9, "options")) return nullptr;
  if (pairs.size() % 4 != 0) {
    PyErr_SetString(PyExc_ValueError, "make: pairs must have 4 columns");
    return nullptr;
  }
  const double* o = opts.data();
  if (!(o[0] > 0.0) || !(o[1] > 0.0) || !(o[2] >= 1.0) || !(o[3] >= 0.0 && o[3] <= 1.0) || !(o[4] > 0.0)) {
    PyErr_SetString(PyExc_ValueError, "make: options out of range");
    return nullptr;
  }
  auto* S = new Stepper();
  S->nq = model->nq;
  S->nv = model->nv;
  S->dt = o[0];
  S->tol = o[1];
  S->max_iter = static_cast<long long>(o[2]);
  S->beta = o[3];
  S->max_speed = o[4];
  S->patches = o[5] != 0.0;
  S->stop = o[6] != 0.0;
  S->normalize = o[7] != 0.0;
  S->solver = o[8] == 1.0 ? kPinocchioPGS : kPGS;
  S->q_next.resize(S->nq);
  S->v_next.resize(S->nv);
  const double* p = pairs.data();
  const Py_ssize_t n = pairs.size() / 4;
  // the columns of each tree
  std::unordered_map<int, std::vector<int>> tree_columns;
  for (int j = 1; j < model->njoints; ++j) {
    const auto& jm = model->joints[j];
    auto& cols = tree_columns[tree_of(*model, j)];
    for (int c = 0; c < jm.nv(); ++c) cols.push_back(jm.idx_v() + c);
  }
  for (Py_ssize_t k = 0; k < n; ++k) {
    const int joint = static_cast<int>(p[4 * k + 2]), other = static_cast<int>(p[4 * k + 3]);
    if (joint < 1 || joint >= model->njoints || other < 0 || other >= model->njoints || p[4 * k] < 0) {
      delete S;
      PyErr_SetString(PyExc_ValueError, "make: joint index out of range");
      return nullptr;
    }
    Pair pr;
    pr.cpair = static_cast<int>(p[4 * k]);
    pr.sign = p[4 * k + 1];
    std::vector<double> mask(model->nv, 0.0);
    for (int c : column_mask_support(*model, joint)) mask[c] += 1.0;
    for (int c : column_mask_support(*model, other)) mask[c] -= 1.0;
    for (int c = 0; c < model->nv; ++c) {
      if (mask[c] != 0.0) {
        pr.cols.push_back(c);
        pr.col_sign.push_back(mask[c]);
      }
    }
    pr.trees.push_back(tree_of(*model, joint));
    if (other > 0 && tree_of(*model, other) != pr.trees[0]) pr.trees.push_back(tree_of(*model, other));
    for (int t : pr.trees) {
      const auto& cols = tree_columns[t];
      pr.tree_cols.insert(pr.tree_cols.end(), cols.begin(), cols.end());
    }
    std::sort(pr.tree_cols.begin(), pr.tree_cols.end());
    S->pairs.push_back(std::move(pr));
  }
  return PyCapsule_New(S, kCapsule, destroy);
}

const char* reset_doc = "reset(stepper) -> None\n\nForget the warm starts (Simulator.reset).";

PyObject* reset(PyObject*, PyObject* capsule) {
  auto* S = static_cast<Stepper*>(PyCapsule_GetPointer(capsule, kCapsule));
  if (!S) return nullptr;
  clear_warm(*S);
  Py_RETURN_NONE;
}

PyObject* bytes_of(const void* p, size_t n) {
  return PyBytes_FromStringAndSize(static_cast<const char*>(p), static_cast<Py_ssize_t>(n));
}

const char* run_doc =
    "run(stepper, model, data, geometry_model, geometry_data, q, v, tau, mu, steps) -> tuple\n\n"
    "Up to `steps` steps from (q, v) with the torque tau held (float64 arrays; mu: μ per pair of the stepper);"
    " stops at the first failed step. Returns (done, status, message, speed, states, per_step, ids, contacts):"
    " done good steps; status, message and speed (max |v⁺|) of the last step tried; bytes of float64: states"
    " ((done + 1) × (nq + nv): [q, v] from the start), per_step (tried × 7: contacts K, iterations, converged,"
    " max complementarity, max penetration (≥ 0), time [s], solver reason), contacts (ΣK × 10: C, normal,"
    " penetration, λ = [λ_t1, λ_t2, λ_n]); bytes of int64: ids (ΣK × 2: pair n, point k). The failed step is"
    " included in per_step, ids and contacts.";

PyObject* run(PyObject*, PyObject* args) {
  PyObject *cap, *pmodel, *pdata, *pgm, *pgd, *pq, *pv, *ptau, *pmu;
  long long steps = 0;
  if (!PyArg_ParseTuple(args, "OOOOOOOOOL", &cap, &pmodel, &pdata, &pgm, &pgd, &pq, &pv, &ptau, &pmu, &steps))
    return nullptr;
  auto* S = static_cast<Stepper*>(PyCapsule_GetPointer(cap, kCapsule));
  if (!S) return nullptr;
  Model* model = lvalue<Model>(pmodel, "pinocchio.Model");
  if (!model) return nullptr;
  Data* data = lvalue<Data>(pdata, "pinocchio.Data");
  if (!data) return nullptr;
  GeometryModel* gm = lvalue<GeometryModel>(pgm, "pinocchio.GeometryModel");
  if (!gm) return nullptr;
  GeometryData* gd = lvalue<GeometryData>(pgd, "pinocchio.GeometryData");
  if (!gd) return nullptr;
  if (model->nq != S->nq || model->nv != S->nv) {
    PyErr_SetString(PyExc_ValueError, "run: the stepper was made for another model");
    return nullptr;
  }
  if (gd->collisionResults.size() != gm->collisionPairs.size()) {
    PyErr_SetString(PyExc_ValueError, "run: geometry data of another geometry model");
    return nullptr;
  }
  for (const Pair& pr : S->pairs) {
    if (pr.cpair >= static_cast<int>(gm->collisionPairs.size())) {
      PyErr_SetString(PyExc_ValueError, "run: the stepper was made for another geometry model");
      return nullptr;
    }
  }
  if (steps < 1) {
    PyErr_SetString(PyExc_ValueError, "run: steps must be at least 1");
    return nullptr;
  }
  Buffer bq, bv, btau, bmu;
  if (!bq.get(pq, S->nq, "q") || !bv.get(pv, S->nv, "v") || !btau.get(ptau, S->nv, "tau") ||
      !bmu.get(pmu, static_cast<Py_ssize_t>(S->pairs.size()), "mu"))
    return nullptr;
  VectorXd q = Eigen::Map<const VectorXd>(bq.data(), S->nq);
  VectorXd v = Eigen::Map<const VectorXd>(bv.data(), S->nv);
  const VectorXd tau = Eigen::Map<const VectorXd>(btau.data(), S->nv);
  std::vector<double> mu(bmu.data(), bmu.data() + bmu.size());
  for (double x : mu) {
    if (!(x >= 0.0) || !std::isfinite(x)) {
      PyErr_SetString(PyExc_ValueError, "run: mu must be finite and non-negative");
      return nullptr;
    }
  }
  if (!q.allFinite() || !v.allFinite() || !tau.allFinite()) {
    PyErr_SetString(PyExc_ValueError, "run: q, v and tau must be finite");
    return nullptr;
  }

  std::vector<double> X(q.data(), q.data() + S->nq);  // the states, q then v, per good step and the start
  X.insert(X.end(), v.data(), v.data() + S->nv);
  std::vector<double> per_step;    // per step tried: kPerStep numbers
  std::vector<long long> ids;      // per contact: pair n, point k
  std::vector<double> contacts;    // per contact: kPerContact numbers
  long long done = 0;
  StepOut& out = S->out;
  Workspace& W = S->work;
  VectorXd& q_next = S->q_next;
  VectorXd& v_next = S->v_next;
  Py_BEGIN_ALLOW_THREADS;
  for (long long k = 0; k < steps; ++k) {
    const auto start = Clock::now();
    try {
      step(*S, W, *model, *data, *gm, *gd, q, v, tau, mu.data(), out, q_next, v_next);
    } catch (const std::exception& exc) {
      out.clear();
      out.status = kError;
      out.converged = false;
      out.message = exc.what();
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const int K = static_cast<int>(out.pair.size());
    const double row[kPerStep] = {static_cast<double>(K),
                                  static_cast<double>(out.iterations),
                                  out.converged ? 1.0 : 0.0,
                                  out.complementarity,
                                  std::max(out.penetration_max, 0.0),
                                  elapsed,
                                  static_cast<double>(out.solver_reason)};
    per_step.insert(per_step.end(), row, row + kPerStep);
    for (int c = 0; c < K; ++c) {
      ids.push_back(out.pair[c]);
      ids.push_back(out.index[c]);
      const Vector3d f = out.status == kError ? Vector3d::Zero() : Vector3d(out.lam.segment<3>(3 * c));
      const double x[kPerContact] = {out.point[c][0],  out.point[c][1],  out.point[c][2], out.normal[c][0],
                                     out.normal[c][1], out.normal[c][2], out.penetration[c], f[0], f[1], f[2]};
      contacts.insert(contacts.end(), x, x + kPerContact);
    }
    if (out.status != kOk) break;
    q = q_next;
    v = v_next;
    X.insert(X.end(), q.data(), q.data() + S->nq);
    X.insert(X.end(), v.data(), v.data() + S->nv);
    ++done;
  }
  Py_END_ALLOW_THREADS;
  return Py_BuildValue("(LisdNNNN)", done, out.status, out.message.c_str(), out.speed,
                       bytes_of(X.data(), X.size() * 8), bytes_of(per_step.data(), per_step.size() * 8),
                       bytes_of(ids.data(), ids.size() * 8), bytes_of(contacts.data(), contacts.size() * 8));
}

PyMethodDef methods[] = {
    {"make", make, METH_VARARGS, make_doc},
    {"reset", reset, METH_O, reset_doc},
    {"run", run, METH_VARARGS, run_doc},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_step", "The compiled step of robokit.simulation.Simulator (model ncp, solver pgs).",
    -1, methods, nullptr, nullptr, nullptr, nullptr};

}  // namespace

// API_VERSION: the interface of make/reset/run; robokit.simulation._compiled uses a core whose number it expects.
// WARM_RADIUS, WARM_COS: the warm start's rule (tests/simulation/test_compiled_step.py checks it is the Python
// loop's).
PyMODINIT_FUNC PyInit__step(void) {
  PyObject* mod = PyModule_Create(&module);
  if (mod && (PyModule_AddStringConstant(mod, "PINOCCHIO_VERSION", PINOCCHIO_VERSION) < 0 ||
              PyModule_AddIntConstant(mod, "API_VERSION", kApiVersion) < 0 ||
              PyModule_AddObject(mod, "WARM_RADIUS", PyFloat_FromDouble(kWarmRadius)) < 0 ||
              PyModule_AddObject(mod, "WARM_COS", PyFloat_FromDouble(kWarmCos)) < 0)) {
    Py_DECREF(mod);
    return nullptr;
  }
  return mod;
}
