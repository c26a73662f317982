// robokit.control._ddp — the compiled DDP loop of robokit.control.solve (§8), an accelerator of its Python loop.
//
// The loop of robokit/control/ddp.py (`Solver.solve`, `backward`, `_gap_terms`, `forward`, `_gap_correction`,
// `_gaps`, `box_qp`) for iLQR, FDDP and box-DDP, and the knots' evaluations of robokit/control/problem.py
// (`Knot.calc`, `Knot.calc_diff`, `ShootingProblem._cost`, `_rollout`, `_calc_diff`), the dynamics of
// robokit/control/dynamics.py (`ForwardDynamics.step` / `derivatives`: semi-implicit Euler, and RK4 on flat
// models) and the residuals and Gauss–Newton derivatives of robokit/control/costs.py, written again with Eigen
// in place of numpy and the same Pinocchio algorithms: aba, computeABADerivatives, integrate, difference,
// dIntegrate, dDifference, forwardKinematics, computeJointJacobians, computeForwardKinematicsDerivatives,
// updateFramePlacement, getFrameJacobian, getFrameVelocity(Derivatives), log6/Jlog6, centerOfMass,
// jacobianCenterOfMass. Read those modules first: they state the algorithm, its rules and its constants; this
// file follows them line by line (the same tests, in the same order, on the same quantities). DDP's
// second-order terms are not here (solver "ddp" runs in Python). Where it differs it says so:
//
// - x⁺ = f(x_t, u_t) is stepped once: the accepted trial's x⁺ (the forward pass's, before its gap is added) is
//   kept for the next derivatives, which need only ∂q̈/∂q, ∂q̈/∂v, M⁻¹ from computeABADerivatives (Python
//   steps again: the same calls on the same x, u, so the same numbers). RK4's inner stages take q̈ from
//   computeABADerivatives' own data.ddq (Python from a separate aba: the same recursion, equal to rounding).
// - k and K come from Q_uu + μI's Cholesky factor (Python: numpy's LU solve after the Cholesky test); τ = S u
//   and every product are summed in Eigen's order, not BLAS's: with an actuation matrix, a rollout made by
//   the other backend has gaps of ~1e-17, not 0. The two backends agree to rounding and are tested on
//   outcomes (the same iterations, costs and trajectories: tests/control/test_compiled_core.py).
// - Costs whose Jacobian is structured (identity, diagonal, selection, the periodic cost's two diagonals) add
//   Rᵀ A r and Rᵀ A R without forming R: the same sums without the zero terms.
// - The knots' derivatives (calc_diff) run on `threads` threads (Pool below; each knot into its own rows, the
//   costs summed in order afterwards: the same numbers whatever the threads); the forward pass and the
//   Riccati sweep are sequential, as in Python.
//
// ROBOKIT_DDP_TRACE=1 in the environment prints every trial of the line search (iteration, α, cost, trial's
// cost, the model's e1, e2) to stderr, to compare with the Python loop's.
//
// What crosses the boundary (robokit/control/_compiled.py builds it): the model; the distinct running knots,
// each (dt, integrator, lower | None, upper | None, costs), and the knot of each t; the terminal costs; the
// actuation matrix S (nv × nu) or None; x̂_0; the options; the variant; xs and us (the guess in, the answer
// out) and K (out); a callback or None. A cost is (code, frame, a w, data): a w the weight times the
// activation weights (nr,), data its reference as floats (layout in `read_cost`).
//
// Built as an optional extension (setup.py, flags from Pinocchio's CMake package): when it is missing,
// control.solve runs its Python loop. It resolves libpinocchio from the process (Python's `import pinocchio`
// loads it first); robokit.control._compiled refuses it when its Pinocchio version or API_VERSION differs.
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <boost/python/converter/registered.hpp>
#include <boost/python/converter/from_python.hpp>

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/explog.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/frames-derivatives.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/kinematics-derivatives.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace bpc = boost::python::converter;
using Model = pinocchio::Model;
using Data = pinocchio::Data;
using VectorXd = Eigen::VectorXd;
using MatrixXd = Eigen::MatrixXd;
using Matrix6x = Data::Matrix6x;
using Matrix3x = Data::Matrix3x;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Clock = std::chrono::steady_clock;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kApiVersion = 1;  // robokit/control/_compiled.py's _CORE_API

// the cost codes (robokit/control/_compiled.py's _CODES)
enum Code {
  kState = 0,
  kControl = 1,
  kFramePlacement = 2,
  kFrameTranslation = 3,
  kFrameVelocity = 4,
  kCoM = 5,
  kJointLimit = 6,
  kControlLimit = 7,
  kPeriodic = 8,
};
// the kinematics a cost reads (Cost.needs)
enum Needs { kPlacements = 1, kJacobians = 2, kVelocities = 4, kComNeed = 8 };
enum Integrator { kEuler = 0, kRK4 = 1 };
// the variants (ddp.py's switches): single shooting (iLQR), multiple shooting (FDDP), + box (box-DDP)
enum Variant { kILQR = 0, kFDDP = 1, kBoxDDP = 2 };
// why the solve stopped (robokit/control/_compiled.py's reasons)
enum Reason {
  kConverged = 0,
  kMaxIterations = 1,
  kTimeLimit = 2,
  kNotPositive = 3,
  kNoDecrease = 4,
  kNonFiniteGuess = 5,
};

// -- buffers -------------------------------------------------------------------------------------------------

// A C-contiguous float64 buffer of `n` items (n < 0: any length), read-only or writable.
struct Buffer {
  Py_buffer view{};
  bool held = false;
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() {
    if (held) PyBuffer_Release(&view);
  }
  bool get(PyObject* obj, Py_ssize_t n, bool writable, const char* name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &view, flags) < 0) return false;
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
  double* data() const { return static_cast<double*>(view.buf); }
  Py_ssize_t size() const { return view.len / 8; }
};

// `obj` as a vector of `n` floats (n < 0: any length); false with a Python error set when it is not one
bool read_vector(PyObject* obj, Py_ssize_t n, const char* name, VectorXd* out) {
  Buffer b;
  if (!b.get(obj, n, false, name)) return false;
  *out = Eigen::Map<const VectorXd>(b.data(), b.size());
  return true;
}

template <class T>
T* lvalue(PyObject* obj, const char* what) {
  void* p = bpc::get_lvalue_from_python(obj, bpc::registered<T>::converters);
  if (!p) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "expected a %s, received %s", what, Py_TYPE(obj)->tp_name);
  }
  return static_cast<T*>(p);
}

// -- Pinocchio, on the argument types libpinocchio instantiates ------------------------------------------------
//
// Eigen::Ref<const VectorXd> for q, v, τ of the algorithms and VectorXd / MatrixXd for the Lie group operations:
// with those types the calls link to the library's explicit instantiations instead of being compiled here.

using CRef = Eigen::Ref<const VectorXd>;

namespace pin {

const VectorXd& aba(const Model& m, Data& d, CRef q, CRef v, CRef tau) { return pinocchio::aba(m, d, q, v, tau); }
void aba_derivatives(const Model& m, Data& d, CRef q, CRef v, CRef tau) {
  pinocchio::computeABADerivatives(m, d, q, v, tau);
}
void forward_kinematics(const Model& m, Data& d, CRef q) { pinocchio::forwardKinematics(m, d, q); }
void forward_kinematics(const Model& m, Data& d, CRef q, CRef v) { pinocchio::forwardKinematics(m, d, q, v); }
void joint_jacobians(const Model& m, Data& d, CRef q) { pinocchio::computeJointJacobians(m, d, q); }
void kinematics_derivatives(const Model& m, Data& d, CRef q, CRef v, CRef a) {
  pinocchio::computeForwardKinematicsDerivatives(m, d, q, v, a);
}
void center_of_mass(const Model& m, Data& d, CRef q) { pinocchio::centerOfMass(m, d, q, false); }
void jacobian_center_of_mass(const Model& m, Data& d, CRef q) { pinocchio::jacobianCenterOfMass(m, d, q, false); }

// integrate, difference and their Jacobians through VectorXd buffers
struct Lie {
  const Model& model;
  VectorXd q0, q1, dv, qout;  // (nq), (nq), (nv), (nq)
  explicit Lie(const Model& m) : model(m), q0(m.nq), q1(m.nq), dv(m.nv), qout(m.nq) {}
  // q ⊕ v into out
  void integrate(CRef q, CRef v, Eigen::Ref<VectorXd> out) {
    q0 = q;
    dv = v;
    pinocchio::integrate(model, q0, dv, qout);
    out = qout;
  }
  // qb ⊖ qa into out
  void difference(CRef qa, CRef qb, Eigen::Ref<VectorXd> out) {
    q0 = qa;
    q1 = qb;
    pinocchio::difference(model, q0, q1, dv);
    out = dv;
  }
  void d_integrate(CRef q, CRef v, MatrixXd& J, pinocchio::ArgumentPosition arg) {
    q0 = q;
    dv = v;
    pinocchio::dIntegrate(model, q0, dv, J, arg);
  }
  void d_difference(CRef qa, CRef qb, MatrixXd& J, pinocchio::ArgumentPosition arg) {
    q0 = qa;
    q1 = qb;
    pinocchio::dDifference(model, q0, q1, J, arg);
  }
};

}  // namespace pin

// -- the problem --------------------------------------------------------------------------------------------

// One cost (robokit/control/costs.py): ℓ = ½ Σᵢ (w aᵢ) rᵢ² on its block.
struct Cost {
  int code = 0;
  int nr = 0;
  pinocchio::FrameIndex frame = 0;
  VectorXd aw;             // w a (nr,)
  VectorXd ref;            // x* (nx), u* (nu), p* (3), ν* (6), c* (3)
  pinocchio::SE3 Minv;     // M*⁻¹ (frame placement)
  std::vector<int> q_index, v_of_q, v_index;  // joint limits: the bounded q coordinates, their v columns, bounded v
  VectorXd lo, hi, vmax;   // their bounds; control limits: lo, hi (nu,)
  unsigned needs = 0;
  int id = 0;  // its index among the problem's costs (its workspace in each Work)
};

// A cost's evaluation workspace, sized once: r, w a ∘ r, R, (w a) ∘ R
struct CostWork {
  VectorXd r, awr;
  MatrixXd R, AR;
};

// One running knot (Knot: dynamics, costs, bounds) or the terminal knot (no dynamics, scale 1).
struct Knot {
  double dt = 0.0;
  double scale = 1.0;
  int integrator = kEuler;
  bool has_bounds = false;
  VectorXd lower, upper;
  std::vector<Cost> costs;
  unsigned needs = 0;
};

struct Problem {
  const Model* model = nullptr;
  int ncosts = 0;
  int nq = 0, nv = 0, nx = 0, ndx = 0, nu = 0, T = 0;
  bool flat = true;  // every joint a vector space or S¹ (MultibodyState.euclidean)
  bool actuated = false;
  MatrixXd S;        // τ = S u (actuated), else τ = u
  VectorXd x0;
  std::vector<Knot> knots;   // the distinct running knots
  std::vector<int> index;    // the knot of each t
  Knot terminal;
};

struct Options {
  long long max_iterations = 0;
  double tolerance = 0, regularization = 0, min_regularization = 0, max_regularization = 0, factor = 0;
  double accept = 0, small_step = 0, time_limit = kInf;
  int threads = 1;
  std::vector<double> line_search;
};

// Cost (code, frame, aw, data): data is
//   state: x* (nx)          control: u* (nu)        frame placement: M*⁻¹ as R (9, row-major), p (3)
//   frame translation: p* (3)        frame velocity: ν* (6)        CoM: c* (3)
//   joint limit: n_q, n_v, q_index (n_q), v_of_q (n_q), lower (n_q), upper (n_q), v_index (n_v), v_max (n_v)
//   control limit: lower (nu), upper (nu)        periodic state: nothing
bool read_cost(PyObject* item, Problem& P, bool terminal, Cost* c) {
  int code = 0;
  long frame = 0;
  PyObject *paw, *pdata;
  if (!PyArg_ParseTuple(item, "ilOO", &code, &frame, &paw, &pdata)) return false;
  if (code < kState || code > kPeriodic) {
    PyErr_Format(PyExc_ValueError, "solve: unknown cost code %d", code);
    return false;
  }
  if (frame < 0 || frame >= static_cast<long>(P.model->nframes)) {
    PyErr_SetString(PyExc_ValueError, "solve: frame index out of range");
    return false;
  }
  c->code = code;
  c->id = P.ncosts++;
  c->frame = static_cast<pinocchio::FrameIndex>(frame);
  VectorXd d;
  if (!read_vector(paw, -1, "cost weights", &c->aw) || !read_vector(pdata, -1, "cost data", &d)) return false;
  const int nv = P.nv, nu = P.nu;
  auto size = [&](Py_ssize_t n) {
    if (d.size() != n) {
      PyErr_Format(PyExc_ValueError, "solve: cost %d: expected %zd data, received %zd", code, n,
                   static_cast<Py_ssize_t>(d.size()));
      return false;
    }
    return true;
  };
  bool ok = true;
  switch (code) {
    case kState:
      c->nr = P.ndx;
      ok = size(P.nx);
      c->ref = d;
      break;
    case kControl:
      c->nr = nu;
      ok = size(nu);
      c->ref = d;
      break;
    case kFramePlacement:
      c->nr = 6;
      c->needs = kPlacements | kJacobians;
      ok = size(12);
      if (ok) {
        Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d.data());
        c->Minv = pinocchio::SE3(R, d.tail<3>());
      }
      break;
    case kFrameTranslation:
      c->nr = 3;
      c->needs = kPlacements | kJacobians;
      ok = size(3);
      c->ref = d;
      break;
    case kFrameVelocity:
      c->nr = 6;
      c->needs = kPlacements | kVelocities;
      ok = size(6);
      c->ref = d;
      break;
    case kCoM:
      c->nr = 3;
      c->needs = kComNeed;
      ok = size(3);
      c->ref = d;
      break;
    case kJointLimit: {
      if (d.size() < 2) {
        ok = size(2);
        break;
      }
      const int n = static_cast<int>(d[0]), m = static_cast<int>(d[1]);
      ok = n >= 0 && m >= 0 && size(2 + 4 * n + 2 * m);
      if (!ok) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "solve: joint limit: bad sizes");
        break;
      }
      c->nr = n + m;
      for (int i = 0; i < n; ++i) {
        c->q_index.push_back(static_cast<int>(d[2 + i]));
        c->v_of_q.push_back(static_cast<int>(d[2 + n + i]));
      }
      c->lo = d.segment(2 + 2 * n, n);
      c->hi = d.segment(2 + 3 * n, n);
      for (int j = 0; j < m; ++j) c->v_index.push_back(static_cast<int>(d[2 + 4 * n + j]));
      c->vmax = d.segment(2 + 4 * n + m, m);
      for (int i = 0; ok && i < n; ++i)
        ok = c->q_index[i] >= 0 && c->q_index[i] < P.nq && c->v_of_q[i] >= 0 && c->v_of_q[i] < nv;
      for (int j = 0; ok && j < m; ++j) ok = c->v_index[j] >= 0 && c->v_index[j] < nv;
      if (!ok) PyErr_SetString(PyExc_ValueError, "solve: joint limit: index out of range");
      break;
    }
    case kControlLimit:
      c->nr = nu;
      ok = size(2 * nu);
      if (ok) {
        c->lo = d.head(nu);
        c->hi = d.tail(nu);
      }
      break;
    case kPeriodic:
      c->nr = 3 * nv;
      ok = size(0);
      if (ok && P.nq != nv) {
        PyErr_SetString(PyExc_ValueError, "solve: periodic state cost on a model with nq != nv");
        ok = false;
      }
      break;
  }
  if (!ok) return false;
  if (c->aw.size() != c->nr) {
    PyErr_Format(PyExc_ValueError, "solve: cost %d: expected %d weights, received %zd", code, c->nr,
                 static_cast<Py_ssize_t>(c->aw.size()));
    return false;
  }
  if (terminal && (code == kControl || code == kControlLimit)) {
    PyErr_SetString(PyExc_ValueError, "solve: a cost on u at the terminal knot");
    return false;
  }
  return true;
}

bool read_costs(PyObject* seq, Problem& P, bool terminal, Knot* k) {
  PyObject* fast = PySequence_Fast(seq, "solve: costs must be a sequence");
  if (!fast) return false;
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
  k->costs.resize(n);
  bool ok = true;
  for (Py_ssize_t i = 0; ok && i < n; ++i) {
    ok = read_cost(PySequence_Fast_GET_ITEM(fast, i), P, terminal, &k->costs[i]);
    if (ok) k->needs |= k->costs[i].needs;
  }
  Py_DECREF(fast);
  return ok;
}

bool read_knot(PyObject* item, Problem& P, Knot* k) {
  PyObject *plo, *phi, *pcosts;
  if (!PyArg_ParseTuple(item, "diOOO", &k->dt, &k->integrator, &plo, &phi, &pcosts)) return false;
  if (!(k->dt > 0.0) || (k->integrator != kEuler && k->integrator != kRK4)) {
    PyErr_SetString(PyExc_ValueError, "solve: a knot needs dt > 0 and integrator 0 (Euler) or 1 (RK4)");
    return false;
  }
  if (k->integrator == kRK4 && !P.flat) {
    PyErr_SetString(PyExc_ValueError, "solve: RK4 on a model that is not flat");
    return false;
  }
  k->scale = k->dt;
  if ((plo == Py_None) != (phi == Py_None)) {
    PyErr_SetString(PyExc_ValueError, "solve: give both bounds of a knot, or neither");
    return false;
  }
  if (plo != Py_None) {
    k->has_bounds = true;
    if (!read_vector(plo, P.nu, "lower", &k->lower) || !read_vector(phi, P.nu, "upper", &k->upper)) return false;
  }
  return read_costs(pcosts, P, false, k);
}

// -- one evaluation's workspace -----------------------------------------------------------------------------

// The kinematics of a knot's costs live in `kin` (Kinematics.data), the dynamics in `dyn` (ForwardDynamics.data).
struct Work {
  const Problem& P;
  Data dyn, kin;
  pin::Lie lie;
  VectorXd tau, v1, dq, zero_v;
  MatrixXd Jq, Jdq, da_du, dv1_dq, dv1_dv, dv1_du, Jd;
  Matrix6x J6, dv_dq, dv_dv;
  Eigen::Matrix<double, 6, 6> Jl;
  // RK4
  std::vector<VectorXd> ks;
  std::vector<MatrixXd> dks_dx, dks_du;
  MatrixXd G, dxi_dx, dxi_du, eye_n;
  VectorXd qi, vi, kvec;
  std::vector<CostWork> cw;  // by Cost::id

  explicit Work(const Problem& p)
      : P(p), dyn(*p.model), kin(*p.model), lie(*p.model), tau(p.nv), v1(p.nv), dq(p.nv),
        zero_v(VectorXd::Zero(p.nv)), Jq(p.nv, p.nv), Jdq(p.nv, p.nv), da_du(p.nv, p.nu), Jd(p.nv, p.nv), J6(6, p.nv), dv_dq(6, p.nv),
        dv_dv(6, p.nv), cw(p.ncosts) {}

  void set_tau(CRef u) {
    if (P.actuated)
      tau.noalias() = P.S * u;
    else
      tau = u;
  }

  // ForwardDynamics.step
  void step(const Knot& k, CRef x, CRef u, Eigen::Ref<VectorXd> xn) {
    const Model& model = *P.model;
    const int nq = P.nq, nv = P.nv;
    const double dt = k.dt;
    const CRef q = x.head(nq), v = x.tail(nv);
    set_tau(u);
    if (k.integrator == kEuler) {
      v1 = v + dt * pin::aba(model, dyn, q, v, tau);
      dq = dt * v1;
      lie.integrate(q, dq, xn.head(nq));
      xn.tail(nv) = v1;
      return;
    }
    // RK4 on the tangent at x (flat joints: q ⊕ δ is exact and its Jacobians are I)
    VectorXd k1v = v, k1a = pin::aba(model, dyn, q, v, tau);
    VectorXd q2(nq), v2 = v + 0.5 * dt * k1a;
    lie.integrate(q, 0.5 * dt * k1v, q2);
    VectorXd k2v = v2, k2a = pin::aba(model, dyn, q2, v2, tau);
    VectorXd q3(nq), v3 = v + 0.5 * dt * k2a;
    lie.integrate(q, 0.5 * dt * k2v, q3);
    VectorXd k3v = v3, k3a = pin::aba(model, dyn, q3, v3, tau);
    VectorXd q4(nq), v4 = v + dt * k3a;
    lie.integrate(q, dt * k3v, q4);
    VectorXd k4v = v4, k4a = pin::aba(model, dyn, q4, v4, tau);
    VectorXd dqs = dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    VectorXd dvs = dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a);
    lie.integrate(q, dqs, xn.head(nq));
    xn.tail(nv) = v + dvs;
  }

  // ForwardDynamics._aba_derivatives into dyn (ddq, ddq_dq, ddq_dv) and da_du
  void aba_derivatives(CRef q, CRef v) {
    pin::aba_derivatives(*P.model, dyn, q, v, tau);
    if (P.actuated)
      da_du.noalias() = dyn.Minv * P.S;
    else
      da_du = dyn.Minv;
  }

  // ForwardDynamics.derivatives: Fx, Fu at (x, u), given x⁺ = f(x, u) in xn (step() or the forward pass's)
  void derivatives(const Knot& k, CRef x, CRef u, CRef xn, MatrixXd& Fx, MatrixXd& Fu) {
    if (k.integrator == kRK4) {
      rk4_derivatives(k, x, u, Fx, Fu);
      return;
    }
    const int nq = P.nq, nv = P.nv;
    const double dt = k.dt;
    const CRef q = x.head(nq), v = x.tail(nv);
    set_tau(u);
    aba_derivatives(q, v);
    dv1_dq = dt * dyn.ddq_dq;
    dv1_dv = dt * dyn.ddq_dv;
    dv1_dv.diagonal().array() += 1.0;
    dv1_du = dt * da_du;
    if (P.flat) {
      Fx.topLeftCorner(nv, nv) = dt * dv1_dq;
      Fx.topLeftCorner(nv, nv).diagonal().array() += 1.0;
      Fx.topRightCorner(nv, nv) = dt * dv1_dv;
      Fu.topRows(nv) = dt * dv1_du;
    } else {
      dq = dt * xn.tail(nv);  // Δt v⁺
      lie.d_integrate(q, dq, Jq, pinocchio::ARG0);
      lie.d_integrate(q, dq, Jdq, pinocchio::ARG1);
      Fx.topLeftCorner(nv, nv) = Jq;
      Fx.topLeftCorner(nv, nv).noalias() += dt * (Jdq * dv1_dq);
      Fx.topRightCorner(nv, nv).noalias() = dt * (Jdq * dv1_dv);
      Fu.topRows(nv).noalias() = dt * (Jdq * dv1_du);
    }
    Fx.bottomLeftCorner(nv, nv) = dv1_dq;
    Fx.bottomRightCorner(nv, nv) = dv1_dv;
    Fu.bottomRows(nv) = dv1_du;
  }

  // ForwardDynamics._rk4_derivatives (flat joints: every ⊕ has Jacobians I)
  void rk4_derivatives(const Knot& k, CRef x, CRef u, MatrixXd& Fx, MatrixXd& Fu) {
    const int nq = P.nq, nv = P.nv, n = 2 * nv, m = P.nu;
    const double dt = k.dt;
    const CRef q = x.head(nq), v = x.tail(nv);
    set_tau(u);
    if (eye_n.rows() != n) {
      eye_n = MatrixXd::Identity(n, n);
      G = MatrixXd::Zero(n, n);
      ks.assign(4, VectorXd(n));
      dks_dx.assign(4, MatrixXd(n, n));
      dks_du.assign(4, MatrixXd(n, m));
      qi.resize(nq);
      vi.resize(nv);
    }
    qi = q;
    vi = v;
    dxi_dx = eye_n;
    dxi_du = MatrixXd::Zero(n, m);
    const double cs[3] = {0.5, 0.5, 1.0};
    for (int s = 0; s < 4; ++s) {
      aba_derivatives(qi, vi);
      ks[s].head(nv) = vi;
      ks[s].tail(nv) = dyn.ddq;
      G.setZero();
      G.topRightCorner(nv, nv).setIdentity();
      G.bottomLeftCorner(nv, nv) = dyn.ddq_dq;
      G.bottomRightCorner(nv, nv) = dyn.ddq_dv;
      dks_dx[s].noalias() = G * dxi_dx;
      dks_du[s].noalias() = G * dxi_du;
      dks_du[s].bottomRows(nv) += da_du;
      if (s == 3) break;
      const double c = cs[s];
      lie.integrate(q, c * dt * ks[s].head(nv), qi);
      vi = v + c * dt * ks[s].tail(nv);
      dxi_dx = eye_n + c * dt * dks_dx[s];
      dxi_du = c * dt * dks_du[s];
    }
    Fx = eye_n + dt / 6.0 * (dks_dx[0] + 2.0 * dks_dx[1] + 2.0 * dks_dx[2] + dks_dx[3]);
    Fu = dt / 6.0 * (dks_du[0] + 2.0 * dks_du[1] + 2.0 * dks_du[2] + dks_du[3]);
  }

  // Kinematics.compute
  void kinematics(unsigned needs, CRef x, bool derivatives) {
    if (!needs) return;
    const Model& model = *P.model;
    const CRef q = x.head(P.nq), v = x.tail(P.nv);
    if ((needs & kVelocities) && derivatives)
      pin::kinematics_derivatives(model, kin, q, v, zero_v);
    else if (needs & kVelocities)
      pin::forward_kinematics(model, kin, q, v);
    else if (derivatives && (needs & kJacobians))
      pin::joint_jacobians(model, kin, q);
    else if (needs != kComNeed)  // (Python runs forwardKinematics(q) before the CoM too; the CoM does its own)
      pin::forward_kinematics(model, kin, q);
    if (needs & kComNeed) {
      if (derivatives)
        pin::jacobian_center_of_mass(model, kin, q);
      else
        pin::center_of_mass(model, kin, q);
    }
  }

  // the residual r of cost c at (x, u) (Cost.residual), after kinematics()
  void residual(const Cost& c, CRef x, const double* u) {
    const Model& model = *P.model;
    const int nq = P.nq, nv = P.nv;
    VectorXd& r = cw[c.id].r;
    r.resize(c.nr);
    switch (c.code) {
      case kState:
        lie.difference(c.ref.head(nq), x.head(nq), r.head(nv));
        r.tail(nv) = x.tail(nv) - c.ref.tail(nv);
        break;
      case kControl:
        r = Eigen::Map<const VectorXd>(u, P.nu) - c.ref;
        break;
      case kFramePlacement: {
        const pinocchio::SE3& M = pinocchio::updateFramePlacement(model, kin, c.frame);
        r = pinocchio::log6(c.Minv * M).toVector();
        break;
      }
      case kFrameTranslation:
        r = pinocchio::updateFramePlacement(model, kin, c.frame).translation() - c.ref;
        break;
      case kFrameVelocity:
        r = pinocchio::getFrameVelocity(model, kin, c.frame, pinocchio::LOCAL).toVector() - c.ref;
        break;
      case kCoM:
        r = kin.com[0] - c.ref;
        break;
      case kJointLimit: {
        const int n = static_cast<int>(c.q_index.size());
        for (int i = 0; i < n; ++i) {
          const double z = x[c.q_index[i]];
          r[i] = std::min(z - c.lo[i], 0.0) + std::max(z - c.hi[i], 0.0);
        }
        for (int j = 0; j < static_cast<int>(c.v_index.size()); ++j) {
          const double z = x[nq + c.v_index[j]];
          r[n + j] = std::min(z + c.vmax[j], 0.0) + std::max(z - c.vmax[j], 0.0);
        }
        break;
      }
      case kControlLimit:
        for (int i = 0; i < P.nu; ++i)
          r[i] = std::min(u[i] - c.lo[i], 0.0) + std::max(u[i] - c.hi[i], 0.0);
        break;
      case kPeriodic:
        for (int i = 0; i < nv; ++i) {
          r[i] = std::sin(x[i]);
          r[nv + i] = 1.0 - std::cos(x[i]);
          r[2 * nv + i] = x[nv + i];
        }
        break;
    }
  }

  // ½ Σ (w a)ᵢ rᵢ² (Cost.value_of)
  double value_of(const Cost& c) const {
    const VectorXd& r = cw[c.id].r;
    return 0.5 * c.aw.cwiseProduct(r).dot(r);
  }

  // g += w RᵀA r, H += w RᵀA R on the cost's block and return ℓ (Cost.add_derivatives); gx, Hx: the knot's
  // ∂ℓ/∂x (ndx) and ∂²ℓ/∂x² (ndx × ndx), gu, Hu: ∂ℓ/∂u, ∂²ℓ/∂u²
  double add_derivatives(const Cost& c, CRef x, const double* u,
                         Eigen::Ref<VectorXd> gx, Eigen::Ref<MatrixXd> Hx, Eigen::Ref<VectorXd> gu,
                         Eigen::Ref<MatrixXd> Hu) {
    const Model& model = *P.model;
    const int nq = P.nq, nv = P.nv;
    residual(c, x, u);
    CostWork& w = cw[c.id];
    const VectorXd& r = w.r;
    VectorXd& awr = w.awr;
    MatrixXd &R = w.R, &AR = w.AR;
    awr = c.aw.cwiseProduct(r);
    const double value = 0.5 * awr.dot(r);
    switch (c.code) {
      case kState:
        if (P.flat) {  // R = I
          gx += awr;
          Hx.diagonal() += c.aw;
        } else {  // R = diag(∂(q ⊖ q*)/∂q, I)
          lie.d_difference(c.ref.head(nq), x.head(nq), Jd, pinocchio::ARG1);
          gx.head(nv).noalias() += Jd.transpose() * awr.head(nv);
          gx.tail(nv) += awr.tail(nv);
          AR = c.aw.head(nv).asDiagonal() * Jd;
          Hx.topLeftCorner(nv, nv).noalias() += Jd.transpose() * AR;
          Hx.bottomRightCorner(nv, nv).diagonal() += c.aw.tail(nv);
        }
        break;
      case kControl:  // R = I
        gu += awr;
        Hu.diagonal() += c.aw;
        break;
      case kFramePlacement: {  // R = Jlog₆(M*⁻¹M_f) ᶠJ_f
        J6.setZero();
        pinocchio::getFrameJacobian(model, kin, c.frame, pinocchio::LOCAL, J6);
        pinocchio::Jlog6(c.Minv * kin.oMf[c.frame], Jl);
        R.noalias() = Jl * J6;
        dense(c, R, gx.head(nv), Hx.topLeftCorner(nv, nv));
        break;
      }
      case kFrameTranslation:  // R = R_f ᶠJ_f,lin
        J6.setZero();
        pinocchio::getFrameJacobian(model, kin, c.frame, pinocchio::LOCAL, J6);
        R.noalias() = kin.oMf[c.frame].rotation() * J6.topRows<3>();
        dense(c, R, gx.head(nv), Hx.topLeftCorner(nv, nv));
        break;
      case kFrameVelocity:  // R = [∂ν/∂q, ∂ν/∂v]
        dv_dq.setZero();
        dv_dv.setZero();
        pinocchio::getFrameVelocityDerivatives(model, kin, c.frame, pinocchio::LOCAL, dv_dq, dv_dv);
        R.resize(6, 2 * nv);
        R.leftCols(nv) = dv_dq;
        R.rightCols(nv) = dv_dv;
        dense(c, R, gx, Hx);
        break;
      case kCoM:  // R = J_c
        R = kin.Jcom;
        dense(c, R, gx.head(nv), Hx.topLeftCorner(nv, nv));
        break;
      case kJointLimit: {  // R: a 1 at (row, its v column) where the row is active
        const int n = static_cast<int>(c.q_index.size());
        for (int i = 0; i < n; ++i) {
          if (r[i] == 0.0) continue;
          gx[c.v_of_q[i]] += awr[i];
          Hx(c.v_of_q[i], c.v_of_q[i]) += c.aw[i];
        }
        for (int j = 0; j < static_cast<int>(c.v_index.size()); ++j) {
          if (r[n + j] == 0.0) continue;
          const int col = nv + c.v_index[j];
          gx[col] += awr[n + j];
          Hx(col, col) += c.aw[n + j];
        }
        break;
      }
      case kControlLimit:  // R = diag(r ≠ 0)
        for (int i = 0; i < P.nu; ++i) {
          if (r[i] == 0.0) continue;
          gu[i] += awr[i];
          Hu(i, i) += c.aw[i];
        }
        break;
      case kPeriodic:  // R = [[diag cos q, 0], [diag sin q, 0], [0, I]]
        for (int i = 0; i < nv; ++i) {
          const double cq = std::cos(x[i]), sq = std::sin(x[i]);
          gx[i] += cq * awr[i] + sq * awr[nv + i];
          gx[nv + i] += awr[2 * nv + i];
          Hx(i, i) += cq * (c.aw[i] * cq) + sq * (c.aw[nv + i] * sq);
          Hx(nv + i, nv + i) += c.aw[2 * nv + i];
        }
        break;
    }
    return value;
  }

  void dense(const Cost& c, const MatrixXd& Rm, Eigen::Ref<VectorXd> g, Eigen::Ref<MatrixXd> H) {
    CostWork& w = cw[c.id];
    g.noalias() += Rm.transpose() * w.awr;
    w.AR = c.aw.asDiagonal() * Rm;
    H.noalias() += Rm.transpose() * w.AR;
  }

  // Knot.calc's cost (without the dynamics: ShootingProblem._cost)
  double cost(const Knot& k, CRef x, const double* u) {
    kinematics(k.needs, x, false);
    double total = 0.0;
    for (const Cost& c : k.costs) {
      residual(c, x, u);
      total += value_of(c);
    }
    return k.scale * total;
  }

  // Knot.calc: x⁺ into xn and the knot's cost
  double calc(const Knot& k, CRef x, CRef u, Eigen::Ref<VectorXd> xn) {
    const double c = cost(k, x, u.data());
    step(k, x, u, xn);
    return c;
  }
};

// -- threads for the knots' derivatives ----------------------------------------------------------------------
//
// The derivatives of the knots are independent of one another (the forward pass and the Riccati sweep are
// sequential): `run` hands out chunks of [0, n) to the calling thread (slot 0) and to the workers (slots 1…)
// as they come, so that a worker the system does not schedule costs nothing but the chunk it holds. Every
// knot is computed by the same code whichever thread takes it, into its own rows: the results do not depend
// on the number of threads.
class Pool {
 public:
  using Body = std::function<void(int slot, int begin, int end)>;

  explicit Pool(int workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this, i] { loop(i + 1); });
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }

  // body(slot, begin, end) over [0, n) in chunks of `chunk`; rethrows a worker's exception
  void run(int n, int chunk, const Body& body) {
    Region region{&body, n, std::max(1, chunk)};
    {
      std::lock_guard<std::mutex> lock(m_);
      current_ = &region;
      ++generation_;
    }
    wake_.notify_all();
    std::exception_ptr mine;
    try {
      work(region, 0);
    } catch (...) {
      mine = std::current_exception();
      region.next.store(n);  // the others stop taking chunks
    }
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [this] { return busy_ == 0; });
    current_ = nullptr;
    if (mine) std::rethrow_exception(mine);
    if (region.error) std::rethrow_exception(region.error);
  }

 private:
  struct Region {
    const Body* body;
    int end, chunk;
    std::atomic<int> next{0};
    std::exception_ptr error;  // a worker's (under m_)
  };

  static void work(Region& r, int slot) {
    while (true) {
      const int b = r.next.fetch_add(r.chunk);
      if (b >= r.end) return;
      (*r.body)(slot, b, std::min(b + r.chunk, r.end));
    }
  }

  void loop(int slot) {
    unsigned long seen = 0;
    std::unique_lock<std::mutex> lock(m_);
    while (true) {
      wake_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (stop_) return;
      Region* r = current_;
      if (r == nullptr) continue;  // woke after the region ended
      ++busy_;
      lock.unlock();
      try {
        work(*r, slot);
      } catch (...) {
        r->next.store(r->end);
        lock.lock();
        if (!r->error) r->error = std::current_exception();
        lock.unlock();
      }
      lock.lock();
      if (--busy_ == 0) done_.notify_all();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex m_;
  std::condition_variable wake_, done_;
  Region* current_ = nullptr;
  unsigned long generation_ = 0;
  int busy_ = 0;
  bool stop_ = false;
};

// -- the solver (ddp.py's Solver) ---------------------------------------------------------------------------

struct Solver {
  const Problem& P;
  const Options& O;
  const int variant;
  const bool multiple_shooting, box;
  Work W;
  const int T, nx, ndx, nu;
  // Derivatives
  std::vector<MatrixXd> Fx, Fu, lxx, luu;
  MatrixXd xnext, lx, lu;  // columns: xnext (nx × T), lx (ndx × T+1), lu (nu × T)
  // x⁺ = f(x_t, u_t) of the trial (forward pass); xnext holds those of (xs, us) when xnext_valid: the accepted
  // trial's, so that the derivatives do not step again (the same numbers: the same calls on the same x, u)
  MatrixXd xnext_try;
  bool xnext_valid = false;
  // gains, gaps
  MatrixXd k_all, Qu_all, fs;  // k (nu × T), Q_u (nu × T), fs (ndx × T+1)
  std::vector<MatrixXd> K_all;
  // the backward pass's workspace
  VectorXd Vx, g, Qx, Qu, k, Quuk, dxv;
  MatrixXd Vxx, VFx, VFu, Qxx, Qux, Quu, Quu_r, K, kK;
  std::vector<MatrixXd> P_gap;  // the value Hessians P_t of an infeasible backward pass
  // box_qp's and the box branch's workspace
  struct BoxWork {
    VectorXd grad, dx, xn, gstep, gf, sol, Hx, step, lo, hi;
    MatrixXd Hf, Qf, Kf;
    std::vector<int> idx;
    Eigen::PartialPivLU<MatrixXd> lu;
  } bw;
  std::vector<char> free_set;
  VectorXd Pf;
  Eigen::LLT<MatrixXd> llt;
  // trajectories: columns x_t, u_t
  MatrixXd xs, us, xs_try, us_try;
  VectorXd ubuf, x_buf, xn_buf, dx_buf;
  VectorXd gu_none;   // the terminal knot's (empty) ∂ℓ/∂u and ∂²ℓ/∂u²
  MatrixXd Hu_none;
  std::vector<double> hist;  // 5 per entry: cost, step, μ, feasibility, stop

  // the knots' derivatives on `threads` threads (this one and threads − 1 workers, each with its own Work)
  std::vector<std::unique_ptr<Work>> more;
  std::unique_ptr<Pool> pool;
  std::vector<double> knot_cost;  // each knot's cost of the last calc_diff, summed in order

  Solver(const Problem& p, const Options& o, int variant_, int threads)
      : P(p), O(o), variant(variant_), multiple_shooting(variant_ != kILQR), box(variant_ == kBoxDDP), W(p),
        T(p.T), nx(p.nx), ndx(p.ndx), nu(p.nu) {
    threads = std::max(1, std::min(threads, T / 4));  // a few knots per thread at least
    for (int i = 1; i < threads; ++i) more.push_back(std::make_unique<Work>(p));
    if (threads > 1) pool = std::make_unique<Pool>(threads - 1);
    knot_cost.assign(T + 1, 0.0);
    Fx.assign(T, MatrixXd::Zero(ndx, ndx));
    Fu.assign(T, MatrixXd::Zero(ndx, nu));
    lxx.assign(T + 1, MatrixXd::Zero(ndx, ndx));
    luu.assign(T, MatrixXd::Zero(nu, nu));
    xnext = MatrixXd::Zero(nx, T);
    xnext_try = MatrixXd::Zero(nx, T);
    lx = MatrixXd::Zero(ndx, T + 1);
    lu = MatrixXd::Zero(nu, T);
    k_all = MatrixXd::Zero(nu, T);
    Qu_all = MatrixXd::Zero(nu, T);
    fs = MatrixXd::Zero(ndx, T + 1);
    K_all.assign(T, MatrixXd::Zero(nu, ndx));
    P_gap.assign(T + 1, MatrixXd::Zero(ndx, ndx));
    xs_try = MatrixXd::Zero(nx, T + 1);
    us_try = MatrixXd::Zero(nu, T);
    ubuf.resize(nu);
    dxv.resize(ndx);
    x_buf.resize(nx);
    xn_buf.resize(nx);
    dx_buf.resize(ndx);
  }

  const Knot& knot(int t) const { return P.knots[P.index[t]]; }
  bool bounded(int t) const { return box && knot(t).has_bounds; }

  // x₁ ⊖ x₀ (MultibodyState.diff)
  void diff(CRef x0, CRef x1, Eigen::Ref<VectorXd> out) {
    const int nq = P.nq, nv = P.nv;
    W.lie.difference(x0.head(nq), x1.head(nq), out.head(nv));
    out.tail(nv) = x1.tail(nv) - x0.tail(nv);
  }
  // x ⊕ δx (MultibodyState.integrate)
  void integrate(CRef x, CRef dx, Eigen::Ref<VectorXd> out) {
    const int nq = P.nq, nv = P.nv;
    W.lie.integrate(x.head(nq), dx.head(nv), out.head(nq));
    out.tail(nv) = x.tail(nv) + dx.tail(nv);
  }

  // ShootingProblem._cost
  double total_cost(const MatrixXd& X, const MatrixXd& U) {
    double total = 0.0;
    for (int t = 0; t < T; ++t)
      if (!knot(t).costs.empty()) total += W.cost(knot(t), X.col(t), U.col(t).data());
    return total + W.cost(P.terminal, X.col(T), nullptr);
  }

  // ShootingProblem._rollout: xs (rows after a non-finite state NaN) and the cost (inf then)
  double rollout() {
    xs.setConstant(kNaN);
    xs.col(0) = P.x0;
    double cost = 0.0;
    VectorXd& xn = xn_buf;
    for (int t = 0; t < T; ++t) {
      cost += W.calc(knot(t), xs.col(t), us.col(t), xn);
      if (!xn.allFinite()) return kInf;
      xs.col(t + 1) = xn;
      xnext.col(t) = xn;
    }
    xnext_valid = true;
    return cost + W.cost(P.terminal, xs.col(T), nullptr);
  }

  // Knot.calc_diff of knot t (t = T: the terminal knot) with the workspace w, its cost into knot_cost[t]
  void calc_diff_knot(Work& w, int t) {
    const Knot& kn = t < T ? knot(t) : P.terminal;
    const auto x = xs.col(t);
    auto gx = lx.col(t);
    gx.setZero();
    lxx[t].setZero();
    double c = 0.0;
    if (t == T) {
      w.kinematics(kn.needs, x, true);
      for (const Cost& cst : kn.costs) c += w.add_derivatives(cst, x, nullptr, gx, lxx[t], gu_none, Hu_none);
      knot_cost[t] = c;
      return;
    }
    const auto u = us.col(t);
    if (!xnext_valid) w.step(kn, x, u, xnext.col(t));
    w.derivatives(kn, x, u, xnext.col(t), Fx[t], Fu[t]);
    w.kinematics(kn.needs, x, true);
    auto gu = lu.col(t);
    gu.setZero();
    luu[t].setZero();
    for (const Cost& cst : kn.costs) c += w.add_derivatives(cst, x, u.data(), gx, lxx[t], gu, luu[t]);
    if (kn.scale != 1.0) {
      gx *= kn.scale;
      lxx[t] *= kn.scale;
      gu *= kn.scale;
      luu[t] *= kn.scale;
    }
    knot_cost[t] = kn.scale * c;
  }

  // Knot.calc_diff for every knot (ShootingProblem._calc_diff), the knots on the pool's threads
  double calc_diff() {
    if (pool) {
      const int n = T + 1, threads = 1 + static_cast<int>(more.size());
      pool->run(n, (n + 4 * threads - 1) / (4 * threads), [this](int slot, int begin, int end) {
        Work& w = slot == 0 ? W : *more[slot - 1];
        for (int t = begin; t < end; ++t) calc_diff_knot(w, t);
      });
    } else {
      for (int t = 0; t <= T; ++t) calc_diff_knot(W, t);
    }
    xnext_valid = true;
    double cost = 0.0;  // summed in ShootingProblem._calc_diff's order
    for (int t = 0; t < T; ++t) cost += knot_cost[t];
    return cost + knot_cost[T];
  }

  // _gaps: the defects into fs, their largest |entry|
  double gaps() {
    diff(xs.col(0), P.x0, fs.col(0));
    for (int t = 0; t < T; ++t) diff(xs.col(t + 1), xnext.col(t), fs.col(t + 1));
    return fs.cwiseAbs().maxCoeff();
  }

  // box_qp: min ½ xᵀHx + gᵀx over lower ≤ x ≤ upper by projected Newton, from x (x0) into x; the free set of
  // the last iteration into free
  void box_qp(const MatrixXd& H, const VectorXd& gq, const VectorXd& lower, const VectorXd& upper, VectorXd& x,
              std::vector<char>& free, int max_iterations = 100, double tolerance = 1e-5) {
    const int n = static_cast<int>(x.size());
    BoxWork& b = bw;
    x = x.cwiseMax(lower).cwiseMin(upper);
    free.assign(n, 1);
    for (int it = 0; it < max_iterations; ++it) {
      b.grad = gq;
      b.grad.noalias() += H * x;
      b.idx.clear();
      for (int i = 0; i < n; ++i) {
        free[i] = !((x[i] == lower[i] && b.grad[i] > 0.0) || (x[i] == upper[i] && b.grad[i] < 0.0));
        if (free[i]) b.idx.push_back(i);
      }
      const int nf = static_cast<int>(b.idx.size());
      if (nf == 0) break;
      b.gf.resize(nf);
      b.Hf.resize(nf, nf);
      for (int i = 0; i < nf; ++i) {
        b.gf[i] = b.grad[b.idx[i]];
        for (int j = 0; j < nf; ++j) b.Hf(i, j) = H(b.idx[i], b.idx[j]);
      }
      b.lu.compute(b.Hf);
      b.sol = b.lu.solve(b.gf);
      b.dx.setZero(n);
      b.gstep.setZero(n);
      for (int i = 0; i < nf; ++i) {
        b.dx[b.idx[i]] = -b.sol[i];
        b.gstep[b.idx[i]] = b.gf[i];
      }
      b.Hx.noalias() = H * x;
      const double value = 0.5 * x.dot(b.Hx) + gq.dot(x);
      double alpha = 1.0;
      for (int i = 0; i < 10; ++i, alpha *= 0.5) {  // _BOX_STEPS: 1, ½, …, 2⁻⁹
        b.xn = (x + alpha * b.dx).cwiseMax(lower).cwiseMin(upper);
        b.Hx.noalias() = H * b.xn;
        b.step = x - b.xn;
        if (value - (0.5 * b.xn.dot(b.Hx) + gq.dot(b.xn)) > 0.1 * b.gstep.dot(b.step)) {
          x = b.xn;
          break;
        }
      }
      if (b.gf.cwiseAbs().maxCoeff() <= tolerance) break;
    }
  }

  // Solver.backward: fills k, K, Q_u; false when some Q_uu + μI is not positive definite. Box-DDP solves its
  // box QPs on feasible trajectories only.
  bool backward(double mu, bool feasible, double& d1, double& d2) {
    Vx = lx.col(T);
    Vxx = lxx[T];
    Vxx.diagonal().array() += mu;
    const bool with_gaps = multiple_shooting && !feasible;
    d1 = d2 = 0.0;
    if (with_gaps) gap_terms(T, d1, d2);
    std::vector<char>& free = free_set;
    for (int t = T - 1; t >= 0; --t) {
      const MatrixXd& A = Fx[t];
      const MatrixXd& B = Fu[t];
      if (with_gaps) {
        g = Vx;
        g.noalias() += Vxx * fs.col(t + 1);
      } else {
        g = Vx;
      }
      VFx.noalias() = Vxx * A;
      VFu.noalias() = Vxx * B;
      Qx = lx.col(t);
      Qx.noalias() += A.transpose() * g;
      Qu = lu.col(t);
      Qu.noalias() += B.transpose() * g;
      Qxx = lxx[t];
      Qxx.noalias() += A.transpose() * VFx;
      Qux.noalias() = B.transpose() * VFx;
      Quu = luu[t];
      Quu.noalias() += B.transpose() * VFu;
      Quu_r = Quu;
      Quu_r.diagonal().array() += mu;
      llt.compute(Quu_r);
      if (llt.info() != Eigen::Success) return false;
      const bool bnd = feasible && bounded(t);
      if (!bnd) {  // [k K] = −Q_uu⁻¹ [Q_u Q_ux]
        kK.resize(nu, 1 + ndx);
        kK.col(0) = Qu;
        kK.rightCols(ndx) = Qux;
        llt.solveInPlace(kK);
        k = -kK.col(0);
        K = -kK.rightCols(ndx);
      } else {
        const Knot& kn = knot(t);
        BoxWork& b = bw;
        k = k_all.col(t);
        b.lo = kn.lower - us.col(t);
        b.hi = kn.upper - us.col(t);
        box_qp(Quu_r, Qu, b.lo, b.hi, k, free);
        K.setZero(nu, ndx);
        b.idx.clear();
        for (int i = 0; i < nu; ++i)
          if (free[i]) b.idx.push_back(i);
        const int nf = static_cast<int>(b.idx.size());
        if (nf) {  // the free rows' gains −Q_uu,ff⁻¹ Q_ux,f
          b.Hf.resize(nf, nf);
          b.Qf.resize(nf, ndx);
          for (int i = 0; i < nf; ++i) {
            b.Qf.row(i) = Qux.row(b.idx[i]);
            for (int j = 0; j < nf; ++j) b.Hf(i, j) = Quu_r(b.idx[i], b.idx[j]);
          }
          b.lu.compute(b.Hf);
          b.Kf = b.lu.solve(b.Qf);
          for (int i = 0; i < nf; ++i) K.row(b.idx[i]) = -b.Kf.row(i);
        }
        for (int i = 0; i < nu; ++i)  // the clamped rows of Q_u no longer count
          if (!free[i]) Qu[i] = 0.0;
      }
      k_all.col(t) = k;
      K_all[t] = K;
      Qu_all.col(t) = Qu;
      Quuk.noalias() = Quu_r * k;
      // K = −Q_uu⁻¹Q_ux (on the free rows): the terms in Q_uu k + Q_u cancel
      Vx = Qx;
      Vx.noalias() += K.transpose() * Qu;
      Vxx = Qxx;
      Vxx.noalias() += Qux.transpose() * K;
      for (int j = 0; j < ndx; ++j)  // ½ (Vxx + Vxxᵀ)
        for (int i = j + 1; i < ndx; ++i) Vxx(i, j) = Vxx(j, i) = 0.5 * (Vxx(i, j) + Vxx(j, i));
      Vxx.diagonal().array() += mu;
      d1 += k.dot(Qu);
      d2 += k.dot(Quuk);
      if (with_gaps) gap_terms(t, d1, d2);
    }
    return true;
  }

  // _gap_terms: knot t's terms of the model of the cost change, ((V_x + P_t f̄)ᵀ f̄, −f̄ᵀP_t f̄) added to
  // (d1, d2), P_t kept for the trial's correction
  void gap_terms(int t, double& d1, double& d2) {
    const auto f = fs.col(t);
    Pf.noalias() = Vxx * f;
    P_gap[t] = Vxx;
    d1 += (Vx + Pf).dot(f);
    d2 += -f.dot(Pf);
  }

  // _gap_correction: δv = −Σ_t f̄_tᵀ P_t (x̄_t ⊖ x_t^try), how far the trial moved along the gaps
  double gap_correction() {
    double dv = 0.0;
    for (int t = 0; t <= T; ++t) {
      diff(xs_try.col(t), xs.col(t), dxv);
      Pf.noalias() = P_gap[t] * dxv;
      dv += fs.col(t).dot(Pf);
    }
    return -dv;
  }

  // Solver.forward: the trial into xs_try, us_try; its cost (inf when it diverges)
  double forward(double alpha) {
    const bool with_gaps = multiple_shooting && alpha != 1.0;
    VectorXd &x = x_buf, &xn = xn_buf, &gap = dx_buf;
    if (with_gaps) {
      gap = (alpha - 1.0) * fs.col(0);
      integrate(P.x0, gap, x);
    } else {
      x = P.x0;
    }
    double cost = 0.0;
    for (int t = 0; t < T; ++t) {
      const Knot& kn = knot(t);
      xs_try.col(t) = x;
      diff(xs.col(t), x, dxv);
      ubuf = us.col(t) + alpha * k_all.col(t);
      ubuf.noalias() += K_all[t] * dxv;
      if (bounded(t)) ubuf = ubuf.cwiseMax(kn.lower).cwiseMin(kn.upper);
      us_try.col(t) = ubuf;
      cost += W.calc(kn, x, ubuf, xn);
      xnext_try.col(t) = xn;
      if (!(xn.allFinite() && std::isfinite(cost))) return kInf;
      if (with_gaps) {
        gap = (alpha - 1.0) * fs.col(t + 1);
        integrate(xn, gap, x);
      } else {
        x = xn;
      }
    }
    xs_try.col(T) = x;
    cost += W.cost(P.terminal, x, nullptr);
    return std::isfinite(cost) ? cost : kInf;
  }

  void log(double cost, double step, double mu, double feas, double stop) {
    hist.insert(hist.end(), {cost, step, mu, feas, stop});
  }

  struct Outcome {
    double cost = 0.0, feasibility = 0.0;
    long long iterations = 0;
    bool converged = false;
    int reason = kMaxIterations;
    bool interrupted = false;  // a Python error is set (a signal, or the callback raised)
  };

  // Solver.solve from (xs, us); `report(iterations, cost)` after each iteration (false: stop, error set)
  template <class Report>
  Outcome solve(Report report) {
    const auto start = Clock::now();
    Outcome out;
    if (box)
      for (int t = 0; t < T; ++t)
        if (knot(t).has_bounds) us.col(t) = us.col(t).cwiseMax(knot(t).lower).cwiseMin(knot(t).upper);
    double cost = multiple_shooting ? total_cost(xs, us) : rollout();
    double mu = O.regularization;
    if (!std::isfinite(cost)) {  // nothing to linearise: the guess, its diverged rows held finite (_held)
      log(kInf, 0.0, mu, kNaN, kNaN);
      for (int t = 1; t <= T; ++t)
        if (!xs.col(t).allFinite()) xs.col(t) = xs.col(t - 1);
      out.cost = kInf;
      out.feasibility = kNaN;
      out.reason = kNonFiniteGuess;
      return out;
    }
    bool feasible = !multiple_shooting;
    double feas = 0.0;
    int reason = kMaxIterations;
    bool converged = false;
    long long iterations = 0;
    const bool timed = std::isfinite(O.time_limit);
    const bool trace = std::getenv("ROBOKIT_DDP_TRACE") != nullptr;
    Clock::time_point deadline = start;
    if (timed) deadline += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(O.time_limit));
    for (long long it = 0; it <= O.max_iterations; ++it) {
      cost = calc_diff();
      if (!feasible) {
        feas = gaps();
        if (feas == 0.0) feasible = true;
      } else if (multiple_shooting) {
        fs.setZero();
      }
      // backward pass, regularised until every Q_uu + μI is positive definite
      double d1 = 0.0, d2 = 0.0;
      bool model = false;
      while (true) {
        model = backward(mu, feasible, d1, d2);
        if (model) break;
        mu *= O.factor;
        if (mu > O.max_regularization) break;
      }
      if (!model) {
        reason = kNotPositive;
        if (it == 0) log(cost, 0.0, mu, feas, kNaN);  // later iterations logged their entry already
        break;
      }
      const double stop = std::abs(d1 + 0.5 * d2);
      if (it == 0) log(cost, 0.0, mu, feas, stop);
      if (feasible && stop < O.tolerance) {
        reason = kConverged;
        converged = true;
        break;
      }
      if (it == O.max_iterations) break;
      if (timed && Clock::now() > deadline) {
        reason = kTimeLimit;
        break;
      }
      // line search
      double accepted = 0.0;
      for (double alpha : O.line_search) {
        const double cost_try = forward(alpha);
        if (!std::isfinite(cost_try)) continue;
        double e1 = d1, e2 = d2;
        if (!feasible) {  // corrected by how far the trial moved along the gaps
          const double dv = gap_correction();
          e1 = d1 - dv;
          e2 = d2 + 2.0 * dv;
        }
        const double expected = -(alpha * e1 + 0.5 * alpha * alpha * e2);
        const double actual = cost - cost_try;
        if (trace)
          std::fprintf(stderr, "it %lld alpha %.17g cost %.17g try %.17g e1 %.17g e2 %.17g\n", it, alpha, cost,
                       cost_try, e1, e2);
        bool ok;
        if (expected >= 0.0)
          ok = actual >= O.accept * expected || std::abs(e1) < O.tolerance * 1e-3;
        else  // closing the gaps of an infeasible trajectory may raise the cost: up to twice the predicted rise
          ok = !feasible && actual >= 2.0 * expected;
        if (ok) {
          accepted = alpha;
          xs.swap(xs_try);
          us.swap(us_try);
          xnext.swap(xnext_try);
          xnext_valid = true;
          cost = cost_try;
          if (multiple_shooting && alpha == 1.0) feasible = true;
          break;
        }
      }
      iterations = it + 1;
      if (accepted == 0.0) {
        mu *= O.factor;
        if (mu > O.max_regularization) {
          log(cost, 0.0, mu, feas, stop);
          reason = kNoDecrease;
          break;
        }
      } else if (accepted > 0.5) {
        mu = std::max(mu / O.factor, O.min_regularization);
      } else if (accepted <= O.small_step) {
        mu *= O.factor;
      }
      if (feasible) feas = 0.0;
      log(cost, accepted, mu, feas, stop);
      if (PyErr_CheckSignals() < 0 || !report(iterations, cost)) {
        out.interrupted = true;
        return out;
      }
    }
    out.cost = cost;
    out.iterations = iterations;
    out.converged = converged;
    out.reason = reason;
    out.feasibility = feasible ? 0.0 : feas;
    return out;
  }
};

// -- Python ---------------------------------------------------------------------------------------------------

bool read_options(PyObject* settings, PyObject* pline, Options* O) {
  if (!PyArg_ParseTuple(settings, "Lddddddddi", &O->max_iterations, &O->tolerance, &O->regularization,
                        &O->min_regularization, &O->max_regularization, &O->factor, &O->accept, &O->small_step,
                        &O->time_limit, &O->threads))
    return false;
  VectorXd ls;
  if (!read_vector(pline, -1, "line_search", &ls)) return false;
  if (ls.size() == 0 || O->max_iterations < 0 || !(O->factor > 1.0) || O->threads < 1 || O->threads > 64) {
    PyErr_SetString(PyExc_ValueError, "solve: bad options");
    return false;
  }
  O->line_search.assign(ls.data(), ls.data() + ls.size());
  return true;
}

const char* solve_doc =
    "solve(model, knots, index, terminal, actuation, x0, settings, line_search, variant, xs, us, K, report)"
    " -> (cost, iterations, converged, reason, feasibility, history)\n\n"
    "The loop of robokit.control.ddp.Solver.solve for variant 0 (iLQR), 1 (FDDP) or 2 (box-DDP) on the robot's"
    " model. knots: the distinct running knots, each (dt, integrator 0 Euler | 1 RK4, lower | None,"
    " upper | None, costs); index: the knot of each t (T ints); terminal: the terminal costs; a cost: (code,"
    " frame, w a (nr,), data); actuation: S (nv × nu, C-contiguous) or None; x0 (nx,); settings: (max_iterations,"
    " tolerance, regularization, min_regularization, max_regularization, regularization_factor, accept,"
    " small_step, time_limit (inf: none), threads (the knots' derivatives on that many threads)); line_search:"
    " the α's. xs ((T + 1) × nx) and us (T × nu): the guess, overwritten with the answer; K (T × nu × ndx): the gains (out). report(iterations, cost)"
    " or None after each iteration, xs and us holding the iterate. reason: 0 converged, 1 max_iterations,"
    " 2 time_limit, 3 Q_uu not positive definite, 4 no step decreases the cost, 5 non-finite guess; history:"
    " bytes of float64 (entries × 5: cost, step, regularization, feasibility, stop).";

PyObject* solve(PyObject*, PyObject* args) {
  PyObject *pmodel, *pknots, *pindex, *pterminal, *pact, *px0, *psettings, *pline, *pxs, *pus, *pK, *report;
  int variant = 0;
  if (!PyArg_ParseTuple(args, "OOOOOOOOiOOOO", &pmodel, &pknots, &pindex, &pterminal, &pact, &px0, &psettings,
                        &pline, &variant, &pxs, &pus, &pK, &report))
    return nullptr;
  Model* model = lvalue<Model>(pmodel, "pinocchio.Model");
  if (!model) return nullptr;
  if (variant < kILQR || variant > kBoxDDP) {
    PyErr_SetString(PyExc_ValueError, "solve: variant must be 0 (iLQR), 1 (FDDP) or 2 (box-DDP)");
    return nullptr;
  }
  if (report != Py_None && !PyCallable_Check(report)) {
    PyErr_SetString(PyExc_TypeError, "solve: report must be callable or None");
    return nullptr;
  }
  try {
    Problem P;
    P.model = model;
    P.nq = model->nq;
    P.nv = model->nv;
    P.nx = P.nq + P.nv;
    P.ndx = 2 * P.nv;
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model->njoints); ++j) {
      const int jq = model->joints[j].nq(), jv = model->joints[j].nv();
      if (!(jq == jv || (jq == 2 && jv == 1))) P.flat = false;
    }
    if (pact == Py_None) {
      P.nu = P.nv;
    } else {
      Buffer b;
      if (!b.get(pact, -1, false, "actuation")) return nullptr;
      if (P.nv == 0 || b.size() % P.nv != 0 || b.size() == 0) {
        PyErr_SetString(PyExc_ValueError, "solve: actuation must be nv × nu");
        return nullptr;
      }
      P.nu = static_cast<int>(b.size() / P.nv);
      P.actuated = true;
      P.S = Eigen::Map<const RowMatrix>(b.data(), P.nv, P.nu);
    }
    if (!read_vector(px0, P.nx, "x0", &P.x0)) return nullptr;
    {
      PyObject* fast = PySequence_Fast(pknots, "solve: knots must be a sequence");
      if (!fast) return nullptr;
      const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
      P.knots.resize(n);
      bool ok = true;
      for (Py_ssize_t i = 0; ok && i < n; ++i) ok = read_knot(PySequence_Fast_GET_ITEM(fast, i), P, &P.knots[i]);
      Py_DECREF(fast);
      if (!ok) return nullptr;
    }
    {
      PyObject* fast = PySequence_Fast(pindex, "solve: index must be a sequence");
      if (!fast) return nullptr;
      const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
      bool ok = n >= 1;
      if (!ok) PyErr_SetString(PyExc_ValueError, "solve: T must be at least 1");
      for (Py_ssize_t i = 0; ok && i < n; ++i) {
        long j = PyLong_AsLong(PySequence_Fast_GET_ITEM(fast, i));
        if (j == -1 && PyErr_Occurred()) {
          ok = false;
        } else if (j < 0 || j >= static_cast<long>(P.knots.size())) {
          PyErr_SetString(PyExc_ValueError, "solve: knot index out of range");
          ok = false;
        }
        P.index.push_back(static_cast<int>(j));
      }
      Py_DECREF(fast);
      if (!ok) return nullptr;
      P.T = static_cast<int>(n);
    }
    if (!read_costs(pterminal, P, true, &P.terminal)) return nullptr;
    Options O;
    if (!read_options(psettings, pline, &O)) return nullptr;
    const int T = P.T, nx = P.nx, nu = P.nu, ndx = P.ndx;
    Buffer bxs, bus, bK;
    if (!bxs.get(pxs, static_cast<Py_ssize_t>(T + 1) * nx, true, "xs") ||
        !bus.get(pus, static_cast<Py_ssize_t>(T) * nu, true, "us") ||
        !bK.get(pK, static_cast<Py_ssize_t>(T) * nu * ndx, true, "K"))
      return nullptr;

    Solver solver(P, O, variant, O.threads);
    // xs (T + 1) × nx row-major is x_t column by column in an nx × (T + 1) column-major matrix
    Eigen::Map<MatrixXd> mxs(bxs.data(), nx, T + 1), mus(bus.data(), nu, T);
    solver.xs = mxs;
    solver.us = mus;
    auto write_back = [&]() {
      mxs = solver.xs;
      mus = solver.us;
    };
    auto report_fn = [&](long long iterations, double cost) {
      if (report == Py_None) return true;
      write_back();
      PyObject* res = PyObject_CallFunction(report, "Ld", iterations, cost);
      if (!res) return false;
      Py_DECREF(res);
      return true;
    };
    Solver::Outcome out = solver.solve(report_fn);
    if (out.interrupted) return nullptr;
    write_back();
    for (int t = 0; t < T; ++t)
      Eigen::Map<RowMatrix>(bK.data() + static_cast<Py_ssize_t>(t) * nu * ndx, nu, ndx) = solver.K_all[t];
    PyObject* history = PyBytes_FromStringAndSize(reinterpret_cast<const char*>(solver.hist.data()),
                                                  static_cast<Py_ssize_t>(solver.hist.size() * sizeof(double)));
    if (!history) return nullptr;
    return Py_BuildValue("(dLNidN)", out.cost, out.iterations, PyBool_FromLong(out.converged), out.reason,
                         out.feasibility, history);
  } catch (const std::exception& exc) {
    PyErr_Format(PyExc_RuntimeError, "robokit.control._ddp.solve: %s", exc.what());
    return nullptr;
  }
}

PyMethodDef methods[] = {
    {"solve", solve, METH_VARARGS, solve_doc},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_ddp", "The compiled DDP loop of robokit.control.solve (iLQR, FDDP, box-DDP).", -1,
    methods, nullptr, nullptr, nullptr, nullptr};

}  // namespace

// API_VERSION: the interface of solve; robokit.control._compiled uses a core whose number it expects.
PyMODINIT_FUNC PyInit__ddp(void) {
  PyObject* mod = PyModule_Create(&module);
  if (mod && (PyModule_AddStringConstant(mod, "PINOCCHIO_VERSION", PINOCCHIO_VERSION) < 0 ||
              PyModule_AddIntConstant(mod, "API_VERSION", kApiVersion) < 0)) {
    Py_DECREF(mod);
    return nullptr;
  }
  return mod;
}
