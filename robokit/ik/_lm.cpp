// robokit.ik._lm — the compiled search of robokit.ik.solve (§4.1), an accelerator of its Python loop.
//
// The Levenberg–Marquardt start of robokit/ik/levenberg_marquardt.py (`LevenbergMarquardt.run`) and the
// multi-start search of robokit/ik/search.py (`multistart`: restarts, budgets, the refinement of the best
// configuration) for the three frame tasks that solve() builds (FrameTask, its decoupled form when some
// weights are zero, PositionTask, OrientationTask), with Eigen in place of numpy and the same Pinocchio
// algorithms: forwardKinematics, updateFramePlacement, the frame Jacobian, log6/Jlog6, log3/Jlog3,
// integrate. Read those modules first: they state the problem, the step, the box rule and the damping
// schedule. The errors e(q) and Jacobians below are the tasks' (robokit/ik/tasks), and the box QP is
// robokit/optimization.py's active set, written again in C++ for speed; the two backends are tested on
// outcomes (tests/ik/test_ik_compiled.py), not step for step.
//
// What crosses the boundary: the model and data, the limits (robokit.ik.limits.JointLimits, read once by
// attribute name into a capsule), the problem (robokit.ik._compiled.CoreProblem) and one settings object
// (robokit.ik.search.Settings: tolerances, damping, budgets and every constant of the search, read by
// attribute name). Restarts: on robots whose coordinates are all bounded on both sides, uniform within the
// limits from std::mt19937_64 seeded by settings.seed; else by a Python callable (numpy).
//
// Built as an optional extension (setup.py, flags from Pinocchio's CMake package): when it is missing,
// solve() runs the Python loop. It resolves libpinocchio from the process (Python's `import pinocchio` loads
// it first); robokit.ik._compiled refuses it when its Pinocchio version or API_VERSION differs.
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <boost/python/converter/registered.hpp>
#include <boost/python/converter/from_python.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <unordered_map>
#include <vector>

namespace {

namespace bpc = boost::python::converter;
using Model = pinocchio::Model;
using Data = pinocchio::Data;
using VectorXd = Eigen::VectorXd;
using MatrixXd = Eigen::MatrixXd;
// the residual (m ≤ 6 rows) and the m×m normal equations: sizes known at run time, storage on the stack
using VectorM = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using MatrixM = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using Clock = std::chrono::steady_clock;

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kApiVersion = 4;  // robokit/ik/_compiled.py's _CORE_API

enum Status { kConverged = 0, kStalled = 1, kStartCap = 2, kIterations = 3, kTime = 4 };
enum Kind { kPose = 0, kDecoupledPose = 1, kPosition = 2, kOrientation = 3 };

// -- joint limits (the lists of robokit.ik.limits.JointLimits), kept in a capsule per robot ------------------

struct Limits {
  int nq = 0, nv = 0;
  bool vector_space = false;
  std::vector<int> bq, bv;        // q and v indices of the bounded coordinates
  std::vector<double> lo_b, hi_b; // their bounds (±inf on an unbounded side)
  std::vector<char> revolute;     // bounded revolute coordinate (wrapped by ∓2π when that lands inside)
  std::vector<int> wq;            // wrapped coordinates (revolute with a range ≥ 2π)
  std::vector<double> lo_w, hi_w;
  bool any_revolute = false;
  bool uniform = false;              // restarts uniform within [lower, lower + span]
  std::vector<double> lower, span;   // (nq,)
};

// The settings of the search (robokit.ik.search.Settings, read by attribute name).
struct Settings {
  double position_tolerance, rotation_tolerance, damping;
  long long max_iterations, max_restarts, max_iterations_per_start, polish_iterations;
  double time_budget;  // seconds left, inf: none
  long long stall_steps;
  double stall_decrease, damping_floor, damping_ceiling, descent_floor;
  unsigned long long seed;
};

const char* const kLimitsCapsule = "robokit.ik._lm.Limits";

void destroy_limits(PyObject* capsule) {
  delete static_cast<Limits*>(PyCapsule_GetPointer(capsule, kLimitsCapsule));
}

// -- buffers -------------------------------------------------------------------------------------------------

// A C-contiguous float64 buffer of `n` items (n < 0: any length), read-only or writable.
struct Buffer {
  Py_buffer view{};
  bool held = false;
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

// The items of a Python sequence converted by `convert` (PyLong_AsLong, PyFloat_AsDouble); *ok = false and a
// Python error set when one fails.
template <class T, class Item>
std::vector<T> items(PyObject* seq, const char* name, bool* ok, Item (*convert)(PyObject*)) {
  std::vector<T> out;
  PyObject* fast = PySequence_Fast(seq, name);
  if (!fast) {
    *ok = false;
    return out;
  }
  Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
  out.reserve(n);
  for (Py_ssize_t i = 0; i < n; ++i) {
    Item v = convert(PySequence_Fast_GET_ITEM(fast, i));
    if (v == static_cast<Item>(-1) && PyErr_Occurred()) {
      *ok = false;
      break;
    }
    out.push_back(static_cast<T>(v));
  }
  Py_DECREF(fast);
  return out;
}

std::vector<int> int_list(PyObject* seq, const char* name, bool* ok) {
  return items<int, long>(seq, name, ok, PyLong_AsLong);
}

std::vector<double> float_list(PyObject* seq, const char* name, bool* ok) {
  return items<double, double>(seq, name, ok, PyFloat_AsDouble);
}

// obj.name (a new reference, or nullptr with a Python error set); the names are interned once
PyObject* get_attr(PyObject* obj, const char* name) {
  static std::unordered_map<const char*, PyObject*> interned;  // keyed by the literal's address
  auto it = interned.find(name);
  if (it == interned.end()) {
    PyObject* key = PyUnicode_InternFromString(name);
    if (!key) return nullptr;
    it = interned.emplace(name, key).first;
  }
  return PyObject_GetAttr(obj, it->second);
}

// obj.name converted by `convert`; false with a Python error set when it is missing or does not convert
template <class T, class Item>
bool attr(PyObject* obj, const char* name, T* out, Item (*convert)(PyObject*)) {
  PyObject* v = get_attr(obj, name);
  if (!v) return false;
  Item x = convert(v);
  Py_DECREF(v);
  if (x == static_cast<Item>(-1) && PyErr_Occurred()) return false;
  *out = static_cast<T>(x);
  return true;
}

bool attr_double(PyObject* obj, const char* name, double* out) { return attr(obj, name, out, PyFloat_AsDouble); }
bool attr_int(PyObject* obj, const char* name, long long* out) { return attr(obj, name, out, PyLong_AsLongLong); }
bool attr_bool(PyObject* obj, const char* name, bool* out) {
  PyObject* v = get_attr(obj, name);
  if (!v) return false;
  int t = PyObject_IsTrue(v);
  Py_DECREF(v);
  if (t < 0) return false;
  *out = t != 0;
  return true;
}

// the list obj.name converted item by item (int_list, float_list)
template <class T>
bool attr_list(PyObject* obj, const char* name, std::vector<T>* out,
               std::vector<T> (*convert)(PyObject*, const char*, bool*)) {
  PyObject* v = get_attr(obj, name);
  if (!v) return false;
  bool ok = true;
  *out = convert(v, name, &ok);
  Py_DECREF(v);
  return ok;
}

bool read_settings(PyObject* obj, Settings* S) {
  unsigned long long seed = 0;
  if (!(attr_double(obj, "position_tolerance", &S->position_tolerance) &&
        attr_double(obj, "rotation_tolerance", &S->rotation_tolerance) &&
        attr_double(obj, "damping", &S->damping) && attr_int(obj, "max_iterations", &S->max_iterations) &&
        attr_int(obj, "max_restarts", &S->max_restarts) &&
        attr_int(obj, "max_iterations_per_start", &S->max_iterations_per_start) &&
        attr_int(obj, "polish_iterations", &S->polish_iterations) &&
        attr_double(obj, "time_budget", &S->time_budget) && attr_int(obj, "stall_steps", &S->stall_steps) &&
        attr_double(obj, "stall_decrease", &S->stall_decrease) &&
        attr_double(obj, "damping_floor", &S->damping_floor) &&
        attr_double(obj, "damping_ceiling", &S->damping_ceiling) &&
        attr_double(obj, "descent_floor", &S->descent_floor) &&
        attr(obj, "seed", &seed, PyLong_AsUnsignedLongLong)))
    return false;
  S->seed = seed;
  if (S->max_iterations < 1 || S->max_restarts < 0 || S->max_iterations_per_start < 1 ||
      S->polish_iterations < 0) {
    PyErr_SetString(PyExc_ValueError, "search: the budgets must be positive");
    return false;
  }
  return true;
}

// -- the error e(q) of a frame task and its Jacobian (FrameTask, PositionTask, OrientationTask of ik.tasks) ---

struct Problem {
  const Model& model;
  Data& data;
  pinocchio::FrameIndex fid;
  Kind kind;
  pinocchio::SE3 Ti;           // M*⁻¹ (pose kinds)
  Eigen::Vector3d p_star;      // position kind
  Eigen::Matrix3d Rt;          // R*ᵀ (orientation kind)
  bool weighted = false;
  VectorXd w;                  // (m,) weights
  std::vector<char> mask;      // axes counted by the errors (w > 0); empty: all
  bool any_t = true, any_r = true;  // decoupled pose: some weighted axis in each block
  std::vector<char> mask_t, mask_r;
  int m = 6;
  // auxiliary data of the last residual: dM (pose kinds) or R*ᵀR (orientation)
  pinocchio::SE3 dM;
  Eigen::Matrix3d Rd;
  pinocchio::Data::Matrix6x J6;

  Problem(const Model& model_, Data& data_, pinocchio::FrameIndex fid_, Kind kind_)
      : model(model_), data(data_), fid(fid_), kind(kind_), J6(6, model_.nv) {}

  static double masked_norm(const double* x, int n, const std::vector<char>& mask) {
    double s = 0.0;
    for (int i = 0; i < n; ++i)
      if (mask.empty() || mask[i]) s += x[i] * x[i];
    return std::sqrt(s);
  }

  // r = W e at q, and the position and rotation errors (NaN for an error the target does not have)
  void residual(const VectorXd& q, VectorM& r, double& pe, double& re) {
    pinocchio::forwardKinematics(model, data, q);
    const pinocchio::SE3& M = pinocchio::updateFramePlacement(model, data, fid);
    switch (kind) {
      case kPose: {
        dM = Ti.act(M);
        r = pinocchio::log6(dM).toVector();
        pe = dM.translation().norm();
        re = r.tail<3>().norm();
        break;
      }
      case kDecoupledPose: {
        dM = Ti.act(M);
        r.resize(6);
        r.head<3>() = dM.translation();
        r.tail<3>() = pinocchio::log3(dM.rotation());
        pe = any_t ? masked_norm(r.data(), 3, mask_t) : kNaN;
        re = any_r ? masked_norm(r.data() + 3, 3, mask_r) : kNaN;
        break;
      }
      case kPosition: {
        r = M.translation() - p_star;
        pe = masked_norm(r.data(), 3, mask);
        re = kNaN;
        break;
      }
      case kOrientation: {
        Rd = Rt * M.rotation();
        r = pinocchio::log3(Rd);
        pe = kNaN;
        re = masked_norm(r.data(), 3, mask);
        break;
      }
    }
    if (weighted) r.array() *= w.array();
  }

  // J_r = W J_e at q; data holds the kinematics of q (the residual was last evaluated there), so the
  // frame Jacobian comes from them without a second forward pass
  void jacobian(MatrixXd& J) {
    J6.setZero();
    pinocchio::computeJointJacobians(model, data);
    switch (kind) {
      case kPose: {
        pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL, J6);
        Eigen::Matrix<double, 6, 6> Jl;
        pinocchio::Jlog6(dM, Jl);
        J.noalias() = Jl * J6;
        break;
      }
      case kDecoupledPose: {
        pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL, J6);
        Eigen::Matrix3d Jl;
        pinocchio::Jlog3(dM.rotation(), Jl);
        J.resize(6, model.nv);
        J.topRows<3>().noalias() = dM.rotation() * J6.topRows<3>();
        J.bottomRows<3>().noalias() = Jl * J6.bottomRows<3>();
        break;
      }
      case kPosition: {
        pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J6);
        J = J6.topRows<3>();
        break;
      }
      case kOrientation: {
        pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL, J6);
        Eigen::Matrix3d Jl;
        pinocchio::Jlog3(Rd, Jl);
        J.noalias() = Jl * J6.bottomRows<3>();
        break;
      }
    }
    if (weighted) J.array().colwise() *= w.array();
  }
};

// -- the box-constrained step (robokit/optimization.py: _held_minimiser, _wrong_multiplier, active_set) -------

// Minimiser of ½xᵀHx + gᵀx with the coordinates of nonzero side held at their bound (P = H⁻¹,
// xu = −P g): P_WW μ = xu_W − b, x = xu − P_{:,W} μ. Fills z, W and μ.
void held_minimiser(const MatrixXd& P, const VectorXd& xu, const std::vector<int>& side,
                    const VectorXd& ls, const VectorXd& us, VectorXd& z, std::vector<int>& W,
                    std::vector<double>& mu) {
  const int n = static_cast<int>(xu.size());
  W.clear();
  for (int i = 0; i < n; ++i)
    if (side[i]) W.push_back(i);
  const int k = static_cast<int>(W.size());
  mu.assign(k, 0.0);
  if (k == 0) {
    z = xu;
    return;
  }
  VectorXd rhs(k), b(k);
  MatrixXd PW(k, k), PcW(n, k);
  for (int a = 0; a < k; ++a) {
    b[a] = side[W[a]] < 0 ? ls[W[a]] : us[W[a]];
    rhs[a] = xu[W[a]] - b[a];
    PcW.col(a) = P.col(W[a]);
    for (int c = 0; c < k; ++c) PW(a, c) = P(W[a], W[c]);
  }
  VectorXd m;
  if (k == 1) {
    m = VectorXd::Constant(1, rhs[0] / PW(0, 0));
  } else {
    m = PW.llt().solve(rhs);
  }
  z = xu - PcW * m;
  for (int a = 0; a < k; ++a) {
    z[W[a]] = b[a];  // exactly at their bounds
    mu[a] = m[a];
  }
}

// The held coordinate whose bound pulls the most (a lower bound needs μ ≤ 0, an upper one μ ≥ 0), or −1.
int wrong_multiplier(const std::vector<int>& side, const std::vector<int>& W, const std::vector<double>& mu) {
  double scale = 1.0;
  for (double m : mu) scale = std::max(scale, std::abs(m));
  double worst = 1e-12 * scale;
  int release = -1;
  for (size_t a = 0; a < W.size(); ++a) {
    double v = -side[W[a]] * mu[a];
    if (v > worst) {
      worst = v;
      release = W[a];
    }
  }
  return release;
}

VectorXd clip(const VectorXd& x, const VectorXd& lo, const VectorXd& hi) { return x.cwiseMax(lo).cwiseMin(hi); }

// argmin ½xᵀHx + gᵀx s.t. lo ≤ x ≤ hi from P = H⁻¹ and xu = −P g: block pivoting, then the primal
// active-set method from the clipped point should it cycle.
VectorXd box_active_set(const MatrixXd& P, const VectorXd& xu, const VectorXd& lo, const VectorXd& hi) {
  const int n = static_cast<int>(xu.size());
  std::vector<int> side(n), W;
  std::vector<double> mu;
  for (int i = 0; i < n; ++i) side[i] = xu[i] < lo[i] ? -1 : (xu[i] > hi[i] ? 1 : 0);
  VectorXd z(n);
  for (int pass = 0; pass < n + 2; ++pass) {
    held_minimiser(P, xu, side, lo, hi, z, W, mu);
    bool added = false;
    for (int i = 0; i < n; ++i) {
      if (side[i]) continue;
      if (z[i] < lo[i]) {
        side[i] = -1;
        added = true;
      } else if (z[i] > hi[i]) {
        side[i] = 1;
        added = true;
      }
    }
    if (added) continue;
    int release = wrong_multiplier(side, W, mu);
    if (release < 0) return clip(z, lo, hi);
    side[release] = 0;
  }
  VectorXd x = clip(z, lo, hi);
  for (int i = 0; i < n; ++i) side[i] = x[i] <= lo[i] ? -1 : (x[i] >= hi[i] ? 1 : 0);
  for (int pass = 0; pass < 4 * n + 4; ++pass) {
    held_minimiser(P, xu, side, lo, hi, z, W, mu);
    double alpha = 1.0;
    int block = -1;
    for (int i = 0; i < n; ++i) {
      if (side[i]) continue;
      double a;
      if (z[i] < lo[i])
        a = (lo[i] - x[i]) / (z[i] - x[i]);
      else if (z[i] > hi[i])
        a = (hi[i] - x[i]) / (z[i] - x[i]);
      else
        continue;
      if (a < alpha) {
        alpha = a;
        block = i;
      }
    }
    if (block >= 0) {  // walk to the first bound on the way, which joins W
      x += alpha * (z - x);
      side[block] = z[block] < lo[block] ? -1 : 1;
      x[block] = side[block] < 0 ? lo[block] : hi[block];
      continue;
    }
    x = z;
    int release = wrong_multiplier(side, W, mu);
    if (release < 0) break;
    side[release] = 0;
  }
  return clip(x, lo, hi);
}

// -- one start ---------------------------------------------------------------------------------------------

struct Held {
  bool any = false;
  std::vector<int> free, held;
  VectorXd side;
};

struct Search {
  const Model& model;
  const Limits& L;
  Problem& prob;
  const Settings& S;
  int nv;

  bool within_box(const VectorXd& x) const {
    for (size_t k = 0; k < L.bq.size(); ++k) {
      double a = x[L.bq[k]];
      if (a < L.lo_b[k] || a > L.hi_b[k]) return false;
    }
    return true;
  }

  // every bounded coordinate of x outside its range moved by ∓2π when it is revolute and that lands
  // inside; in place, and only if every violation is so repaired (JointLimits.wrap_into_box)
  bool wrap_into_box(VectorXd& x) const {
    std::vector<std::pair<int, double>> moves;
    for (size_t k = 0; k < L.bq.size(); ++k) {
      double a = x[L.bq[k]], lo = L.lo_b[k], hi = L.hi_b[k];
      if (a < lo || a > hi) {
        if (!L.revolute[k]) return false;
        double b = a > hi ? a - kTwoPi : a + kTwoPi;
        if (b < lo || b > hi) return false;
        moves.emplace_back(L.bq[k], b);
      }
    }
    for (auto& [i, b] : moves) x[i] = b;
    return true;
  }

  // the wrapped coordinates brought into [lower, upper] by multiples of 2π (JointLimits.wrap)
  void wrap(VectorXd& x) const {
    for (size_t k = 0; k < L.wq.size(); ++k) {
      double a = x[L.wq[k]], lo = L.lo_w[k], hi = L.hi_w[k];
      if (a > hi) a -= kTwoPi * std::ceil((a - hi) / kTwoPi);
      if (a < lo) a += kTwoPi * std::ceil((lo - a) / kTwoPi);
      x[L.wq[k]] = std::min(std::max(a, lo), hi);
    }
  }

  void step(const VectorXd& q, const VectorXd& d, VectorXd& out) const {  // out = q ⊕ d
    if (L.vector_space) {
      out = q + d;
    } else {
      out.resize(q.size());
      pinocchio::integrate(model, q, d, out);
    }
  }

  void step_back(const VectorXd& q, const VectorXd& s, VectorXd& out) {  // out = q ⊕ (−s)
    if (L.vector_space) {
      out = q - s;
    } else {
      neg = -s;
      step(q, neg, out);
    }
  }
  VectorXd neg;              // workspace of step_back
  bool interrupted = false;  // a signal handler raised (PyErr_CheckSignals)

  // the box-constrained step from q (s: the unconstrained one, δ = −s) → q ⊕ δ, s = −δ, held set
  void box_step(const VectorXd& q, VectorXd& s, const MatrixXd& JTJ, double lam, VectorXd& qn,
                Held& held) const {
    VectorXd dlo = VectorXd::Constant(nv, -kInf), dhi = VectorXd::Constant(nv, kInf);
    for (size_t k = 0; k < L.bq.size(); ++k) {
      double x = q[L.bq[k]];
      dlo[L.bv[k]] = L.lo_b[k] - x;
      dhi[L.bv[k]] = L.hi_b[k] - x;
    }
    MatrixXd H = JTJ;
    H.diagonal().array() += lam;
    MatrixXd P = H.llt().solve(MatrixXd::Identity(nv, nv));
    VectorXd delta = box_active_set(P, -s, dlo, dhi);
    step(q, delta, qn);
    for (size_t k = 0; k < L.bq.size(); ++k) {  // exact, whatever the rounding
      double& x = qn[L.bq[k]];
      x = std::min(std::max(x, L.lo_b[k]), L.hi_b[k]);
    }
    held = Held();
    std::vector<double> side;
    for (int i = 0; i < nv; ++i) {
      if (delta[i] <= dlo[i] || delta[i] >= dhi[i]) {
        held.held.push_back(i);
        side.push_back(delta[i] <= dlo[i] ? -1.0 : 1.0);
      } else {
        held.free.push_back(i);
      }
    }
    s = -delta;
    if (!held.held.empty() && !held.free.empty()) {
      held.any = true;
      held.side = Eigen::Map<VectorXd>(side.data(), static_cast<Eigen::Index>(side.size()));
    } else {
      held = Held();
    }
  }

  // Levenberg–Marquardt from q (levenberg_marquardt.py: `LevenbergMarquardt.run`); q is updated in place. When
  // the step leaves the box and the last box step held some coordinates at a limit, the step with those held
  // (δ = 0) is tried first: when it stays in the box and their multipliers push outwards it is the box QP's
  // solution, found without the QP.
  Status run(VectorXd& q, long long& it, long long limit, long long per_start, bool detect_stall, bool timed,
             Clock::time_point deadline, double& pe, double& re, double& F) {
    VectorM r, rn, y, yF;
    VectorXd s, g, qn, qh, sh;
    MatrixXd J(prob.m, nv), JTJ, JF, Jp;
    MatrixM JJ, JFJF, A;
    Eigen::LLT<MatrixM> llt;
    double pen, ren;
    prob.residual(q, r, pe, re);
    F = 0.5 * r.squaredNorm();
    double lam0 = -1.0, lam = -1.0, nu = 2.0;
    long long run_it = 0;
    long long slow = 0;
    Held held;
    pinocchio::SE3 dM_keep = prob.dM;
    Eigen::Matrix3d Rd_keep = prob.Rd;
    while (true) {
      // NaN (an error the target does not have) passes; F is finite unless q is not
      if (!(pe > S.position_tolerance) && !(re > S.rotation_tolerance) && F < kInf) return kConverged;
      prob.dM = dM_keep;
      prob.Rd = Rd_keep;
      prob.jacobian(J);
      const int m = static_cast<int>(J.rows());
      const bool dual = m <= nv;
      bool have_JTJ = false, have_g = false;
      if (dual) {
        JJ.noalias() = J * J.transpose();
      } else {
        JTJ.noalias() = J.transpose() * J;
        JJ = JTJ;
        have_JTJ = true;
        g.noalias() = J.transpose() * r;
        have_g = true;
      }
      if (lam0 < 0.0) lam = lam0 = S.damping * std::max(JJ.trace() / nv, 1e-12);
      bool have_JF = false;
      while (true) {  // trial steps, λ growing, until one lowers F
        if (it >= limit) return kIterations;
        if (timed && Clock::now() > deadline) return kTime;
        if ((it & 1023) == 0 && PyErr_CheckSignals() < 0) {  // Ctrl-C: the caller raises
          interrupted = true;
          return kTime;
        }
        ++it;
        ++run_it;
        A = JJ;
        A.diagonal().array() += lam;
        llt.compute(A);
        if (llt.info() == Eigen::Success) {
          double pred;
          if (dual) {
            y = llt.solve(r);
            s.noalias() = J.transpose() * y;
            pred = F - 0.5 * lam * lam * y.squaredNorm();
          } else {
            s = llt.solve(g);
            pred = 0.5 * (s.dot(g) + lam * s.squaredNorm());
          }
          step_back(q, s, qn);
          Held new_held;
          if (!L.bq.empty() && !within_box(qn)) {  // the step leaves the box
            if (!(L.any_revolute && wrap_into_box(qn))) {
              bool done = false;
              if (held.any && dual) {  // hold the coordinates left at a limit
                if (!have_JF) {
                  JF.resize(m, held.free.size());
                  Jp.resize(m, held.held.size());
                  for (size_t a = 0; a < held.free.size(); ++a) JF.col(a) = J.col(held.free[a]);
                  for (size_t a = 0; a < held.held.size(); ++a) Jp.col(a) = J.col(held.held[a]);
                  JFJF.noalias() = JF * JF.transpose();
                  have_JF = true;
                }
                MatrixM AF = JFJF;
                AF.diagonal().array() += lam;
                yF = AF.llt().solve(r);
                // held multipliers: J_pᵀ(r + Jδ) = λ J_pᵀ y must push outwards
                VectorXd push = held.side.cwiseProduct(Jp.transpose() * yF);
                if (push.maxCoeff() <= 0.0) {
                  sh = VectorXd::Zero(nv);
                  VectorXd sf = JF.transpose() * yF;
                  for (size_t a = 0; a < held.free.size(); ++a) sh[held.free[a]] = sf[a];
                  step_back(q, sh, qh);
                  if (within_box(qh)) {
                    qn = qh;
                    s = sh;
                    new_held = held;
                    pred = F - 0.5 * lam * lam * yF.squaredNorm();
                    done = true;
                  }
                }
              }
              if (!done) {
                if (!have_JTJ) {
                  JTJ.noalias() = J.transpose() * J;
                  have_JTJ = true;
                }
                if (!have_g) {
                  g.noalias() = J.transpose() * r;
                  have_g = true;
                }
                box_step(q, s, JTJ, lam, qn, new_held);
                VectorXd Js = J * s;
                pred = s.dot(g) - 0.5 * Js.squaredNorm();
              }
            }
          }
          if (!L.wq.empty()) {
            for (size_t k = 0; k < L.wq.size(); ++k) {
              double a = qn[L.wq[k]];
              if (a < L.lo_w[k] || a > L.hi_w[k]) {
                wrap(qn);
                break;
              }
            }
          }
          prob.residual(qn, rn, pen, ren);
          double Fn = 0.5 * rn.squaredNorm();
          if (pred > 0.0 && Fn < F) {  // accepted: gain ratio ρ > 0
            double rho = (F - Fn) / pred;
            double c = 2.0 * rho - 1.0;
            lam = std::max(lam * std::max(1.0 / 3.0, 1.0 - c * c * c), S.damping_floor * lam0);
            nu = 2.0;
            slow = (F - Fn < S.stall_decrease * F) ? slow + 1 : 0;
            q = qn;
            r = rn;
            pe = pen;
            re = ren;
            F = Fn;
            held = new_held;
            dM_keep = prob.dM;
            Rd_keep = prob.Rd;
            break;
          }
          if (pred <= S.descent_floor * F) return kStalled;  // no descent direction within the box
        }
        lam *= nu;
        nu *= 2.0;
        if (lam > S.damping_ceiling * lam0) return kStalled;
      }
      if (detect_stall && slow >= S.stall_steps) return kStalled;
      if (per_start >= 0 && run_it >= per_start) return kStartCap;
    }
  }
};

// -- Python functions ---------------------------------------------------------------------------------------

template <class T>
T* lvalue(PyObject* obj, const char* what) {
  void* p = bpc::get_lvalue_from_python(obj, bpc::registered<T>::converters);
  if (!p) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "expected a %s, received %s", what, Py_TYPE(obj)->tp_name);
  }
  return static_cast<T*>(p);
}

const char* make_limits_doc =
    "make_limits(limits) -> capsule\n\n"
    "The joint limits of a robokit.ik.limits.JointLimits (its attributes nq, nv, vector_space, bq, bv, lo_b, hi_b,"
    " revolute, wq, lo_w, hi_w, uniform, lower, span), kept for search().";

PyObject* make_limits(PyObject*, PyObject* obj) {
  auto* L = new Limits();
  long long nq = 0, nv = 0;
  std::vector<int> rev;
  bool ok = attr_int(obj, "nq", &nq) && attr_int(obj, "nv", &nv) &&
            attr_bool(obj, "vector_space", &L->vector_space) && attr_list(obj, "bq", &L->bq, int_list) &&
            attr_list(obj, "bv", &L->bv, int_list) && attr_list(obj, "lo_b", &L->lo_b, float_list) &&
            attr_list(obj, "hi_b", &L->hi_b, float_list) && attr_list(obj, "revolute", &rev, int_list) &&
            attr_list(obj, "wq", &L->wq, int_list) && attr_list(obj, "lo_w", &L->lo_w, float_list) &&
            attr_list(obj, "hi_w", &L->hi_w, float_list) && attr_bool(obj, "uniform", &L->uniform) &&
            attr_list(obj, "lower", &L->lower, float_list) && attr_list(obj, "span", &L->span, float_list);
  L->nq = static_cast<int>(nq);
  L->nv = static_cast<int>(nv);
  const size_t nb = L->bq.size();
  if (ok && (L->bv.size() != nb || L->lo_b.size() != nb || L->hi_b.size() != nb || rev.size() != nb ||
             L->lo_w.size() != L->wq.size() || L->hi_w.size() != L->wq.size() ||
             L->lower.size() != static_cast<size_t>(nq) || L->span.size() != static_cast<size_t>(nq))) {
    PyErr_SetString(PyExc_ValueError, "make_limits: lists of different lengths");
    ok = false;
  }
  for (size_t k = 0; ok && k < nb; ++k) {
    if (L->bq[k] < 0 || L->bq[k] >= nq || L->bv[k] < 0 || L->bv[k] >= nv) {
      PyErr_SetString(PyExc_ValueError, "make_limits: index out of range");
      ok = false;
    }
  }
  for (size_t k = 0; ok && k < L->wq.size(); ++k) {
    if (L->wq[k] < 0 || L->wq[k] >= nq) {
      PyErr_SetString(PyExc_ValueError, "make_limits: index out of range");
      ok = false;
    }
  }
  if (!ok) {
    delete L;
    return nullptr;
  }
  L->revolute.assign(rev.begin(), rev.end());
  L->any_revolute = std::any_of(rev.begin(), rev.end(), [](int v) { return v != 0; });
  return PyCapsule_New(L, kLimitsCapsule, destroy_limits);
}

const char* search_doc =
    "search(model, data, limits, problem, settings, q, draw) -> (pe, re, iterations, restarts, reason)\n\n"
    "The search of robokit.ik.solve (robokit.ik.search.multistart: starts, restarts, the final refinement of"
    " the best configuration) from q (nq,), which receives the answer. limits: a make_limits capsule; problem:"
    " frame_id, kind (0 pose, 1 decoupled pose, 2 position, 3 orientation), target (a pinocchio.SE3 for a"
    " pose, p* (3,) for a position, R* (3, 3) C-contiguous for an orientation), weights ((m,) or None); settings: robokit.ik.search.Settings (read by attribute name); draw() -> (nq,): the restarts of"
    " robots whose limits are not all two-sided (else uniform within the limits from std::mt19937_64 seeded"
    " by settings.seed). reason: index in robokit.ik.search.REASONS (0 converged, 1 iteration budget,"
    " 2 time budget, 3 no progress).";

enum Reason { kReasonConverged = 0, kReasonIterations = 1, kReasonTime = 2, kReasonNoProgress = 3 };

// the target and weights of `problem` into prob (a Python error set and false when they do not fit)
bool read_problem(PyObject* problem, const Model& model, Problem*& prob, Data& data) {
  long long fid = 0, kind = 0;
  if (!attr_int(problem, "frame_id", &fid) || !attr_int(problem, "kind", &kind)) return false;
  if (fid < 0 || fid >= static_cast<long long>(model.nframes) || kind < 0 || kind > 3) {
    PyErr_SetString(PyExc_ValueError, "search: frame index or kind out of range");
    return false;
  }
  const int m = kind <= kDecoupledPose ? 6 : 3;
  PyObject* ptarget = get_attr(problem, "target");
  if (!ptarget) return false;
  Buffer target;
  pinocchio::SE3* M = nullptr;
  bool ok;
  if (kind <= kDecoupledPose) {
    M = lvalue<pinocchio::SE3>(ptarget, "pinocchio.SE3 (target)");
    ok = M != nullptr;
  } else {
    ok = target.get(ptarget, kind == kPosition ? 3 : 9, false, "target");
  }
  Py_DECREF(ptarget);  // the problem object keeps the target alive
  if (!ok) return false;
  PyObject* pweights = get_attr(problem, "weights");
  if (!pweights) return false;
  Buffer weights;
  ok = pweights == Py_None || weights.get(pweights, m, false, "weights");
  if (!ok) {
    Py_DECREF(pweights);
    return false;
  }
  prob = new Problem(model, data, static_cast<pinocchio::FrameIndex>(fid), static_cast<Kind>(kind));
  prob->m = m;
  if (kind <= kDecoupledPose) {
    prob->Ti = M->inverse();
  } else if (kind == kPosition) {
    prob->p_star = Eigen::Map<const Eigen::Vector3d>(target.data());
  } else {
    prob->Rt = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(target.data()).transpose();
  }
  if (pweights != Py_None) {
    prob->weighted = true;
    prob->w = Eigen::Map<const VectorXd>(weights.data(), m);
    auto positive = [&](int i0, int n, std::vector<char>& mask) {
      bool all = true, any = false;
      mask.assign(n, 0);
      for (int i = 0; i < n; ++i) {
        mask[i] = prob->w[i0 + i] > 0.0;
        all = all && mask[i];
        any = any || mask[i];
      }
      if (all) mask.clear();
      return any;
    };
    if (kind == kDecoupledPose) {
      prob->any_t = positive(0, 3, prob->mask_t);
      prob->any_r = positive(3, 3, prob->mask_r);
    } else if (kind != kPose) {
      positive(0, 3, prob->mask);
    }
  }
  Py_DECREF(pweights);
  return true;
}

PyObject* search(PyObject*, PyObject* args) {
  PyObject *pmodel, *pdata, *plimits, *pproblem, *psettings, *pq, *draw;
  if (!PyArg_ParseTuple(args, "OOOOOOO", &pmodel, &pdata, &plimits, &pproblem, &psettings, &pq, &draw))
    return nullptr;
  Model* model = lvalue<Model>(pmodel, "pinocchio.Model");
  if (!model) return nullptr;
  Data* data = lvalue<Data>(pdata, "pinocchio.Data");
  if (!data) return nullptr;
  auto* L = static_cast<Limits*>(PyCapsule_GetPointer(plimits, kLimitsCapsule));
  if (!L) return nullptr;
  if (L->nq != model->nq || L->nv != model->nv) {
    PyErr_SetString(PyExc_ValueError, "search: limits made for another model");
    return nullptr;
  }
  Settings S;
  if (!read_settings(psettings, &S)) return nullptr;
  if (!PyCallable_Check(draw)) {
    PyErr_SetString(PyExc_ValueError, "search: draw must be callable");
    return nullptr;
  }
  const int nq = model->nq;
  Buffer qbuf;
  if (!qbuf.get(pq, nq, true, "q")) return nullptr;
  Problem* pprob = nullptr;
  if (!read_problem(pproblem, *model, pprob, *data)) return nullptr;
  std::unique_ptr<Problem> owner(pprob);
  Problem& prob = *pprob;

  const bool timed = S.time_budget < kInf;  // Python passes inf for budgets beyond the clock's range
  Clock::time_point deadline = Clock::now();
  if (timed)
    deadline += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(S.time_budget));
  Search lm{*model, *L, prob, S, model->nv, VectorXd(), false};

  // search.py's multistart: starts until one converges or a budget ends, then the best one refined
  const long long main_budget = S.max_iterations - std::min(S.polish_iterations, S.max_iterations / 4);
  long long it = 0, restarts = 0;
  VectorXd q = Eigen::Map<const VectorXd>(qbuf.data(), nq), best;
  double pe = kNaN, re = kNaN, F = kNaN, best_pe = kNaN, best_re = kNaN, best_F = kNaN;
  bool have_best = false;
  int reason = kReasonNoProgress;
  std::unique_ptr<std::mt19937_64> generator;  // made at the first uniform restart
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto keep = [&]() {
    if (!have_best || best_F > F) {
      best = q;
      best_pe = pe;
      best_re = re;
      best_F = F;
      have_best = true;
    }
  };
  auto answer = [&](const VectorXd& x, double e_p, double e_r, int why) -> PyObject* {
    Eigen::Map<VectorXd>(qbuf.data(), nq) = x;
    return Py_BuildValue("(ddLLi)", e_p, e_r, it, restarts, why);
  };
  try {
    while (true) {
      Status st = lm.run(q, it, main_budget, S.max_iterations_per_start, true, timed, deadline, pe, re, F);
      if (lm.interrupted) return nullptr;
      keep();
      if (st == kConverged) return answer(q, pe, re, kReasonConverged);
      if (st == kTime) {
        reason = kReasonTime;
        break;
      }
      if (st == kIterations || restarts >= S.max_restarts) {
        reason = st == kIterations ? kReasonIterations : kReasonNoProgress;
        q = best;  // refine the best configuration with the iterations kept for it
        st = lm.run(q, it, S.max_iterations, -1, false, timed, deadline, pe, re, F);
        if (lm.interrupted) return nullptr;
        keep();
        if (st == kConverged) return answer(q, pe, re, kReasonConverged);
        if (st == kTime) reason = kReasonTime;
        break;
      }
      if (L->uniform) {  // lower + span u, u uniform in [0, 1)
        if (!generator) generator = std::make_unique<std::mt19937_64>(S.seed);
        for (int i = 0; i < nq; ++i) q[i] = L->lower[i] + L->span[i] * uniform(*generator);
      } else {
        PyObject* drawn = PyObject_CallNoArgs(draw);
        if (!drawn) return nullptr;
        {
          Buffer b;
          bool ok = b.get(drawn, nq, false, "draw()");
          if (ok) q = Eigen::Map<const VectorXd>(b.data(), nq);
          if (!ok) {
            Py_DECREF(drawn);
            return nullptr;
          }
        }
        Py_DECREF(drawn);
      }
      ++restarts;
    }
  } catch (const std::exception& exc) {
    PyErr_Format(PyExc_RuntimeError, "robokit.ik._lm.search: %s", exc.what());
    return nullptr;
  }
  return answer(best, best_pe, best_re, reason);
}

PyMethodDef methods[] = {
    {"make_limits", make_limits, METH_O, make_limits_doc},
    {"search", search, METH_VARARGS, search_doc},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_lm", "The compiled search of robokit.ik.solve.", -1, methods,
    nullptr, nullptr, nullptr, nullptr};

}  // namespace

// API_VERSION: the interface of make_limits/search; robokit.ik._compiled uses a core whose number it expects.
PyMODINIT_FUNC PyInit__lm(void) {
  PyObject* mod = PyModule_Create(&module);
  if (mod && (PyModule_AddStringConstant(mod, "PINOCCHIO_VERSION", PINOCCHIO_VERSION) < 0 ||
              PyModule_AddIntConstant(mod, "API_VERSION", kApiVersion) < 0)) {
    Py_DECREF(mod);
    return nullptr;
  }
  return mod;
}
