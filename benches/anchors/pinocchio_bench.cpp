// Pinocchio timing anchor for benches/anchors (see README.md).
//
// Loads a URDF with a JointModelFreeFlyer root and times
//   (a) one pinocchio::aba(model, data, q, v, tau) call (same inputs every call), and
//   (b) one classical RK4 step of dt = 1 ms written the way a Pinocchio user writes it:
//       4 x aba, pinocchio::integrate for the three configuration stages and the update.
// Each figure: N calls in a loop, timed as a whole with std::chrono::steady_clock,
// divided by N; one untimed warm-up repetition, then the median of REPS repetitions.
// RK4: the state is propagated (not reset) within a repetition, except that it is set
// back to the initial state every RESET_EVERY steps (1 s simulated; two small vector
// copies, included in the timing) and at the start of each repetition.
//
// Build with -DANCHOR_LIB_ABA to call the aba instantiation precompiled in
// libpinocchio_default (arguments passed as Eigen::Ref, PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION);
// without it, aba/integrate are compiled in this translation unit with this file's flags.
//
// Usage: pinocchio_bench MODEL.urdf [N_ABA] [N_RK4] [REPS]

#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using Vec = Eigen::VectorXd;
using CRef = Eigen::Ref<const Eigen::VectorXd>;

static inline void clobber() { asm volatile("" ::: "memory"); }

static inline const Vec & call_aba(
  const pinocchio::Model & model, pinocchio::Data & data, const Vec & q, const Vec & v,
  const Vec & tau)
{
#ifdef ANCHOR_LIB_ABA
  return pinocchio::aba(model, data, CRef(q), CRef(v), CRef(tau));
#else
  return pinocchio::aba(model, data, q, v, tau);
#endif
}

static double median(std::vector<double> x)
{
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

int main(int argc, char ** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s MODEL.urdf [N_ABA] [N_RK4] [REPS]\n", argv[0]);
    return 2;
  }
  const std::string urdf = argv[1];
  const long n_aba = argc > 2 ? std::atol(argv[2]) : 1000000;
  const long n_rk4 = argc > 3 ? std::atol(argv[3]) : 1000000;
  const int reps = argc > 4 ? std::atoi(argv[4]) : 7;
  const long RESET_EVERY = 1000;
  const double dt = 1e-3;

  pinocchio::Model model;
  pinocchio::urdf::buildModel(urdf, pinocchio::JointModelFreeFlyer(), model);
  pinocchio::Data data(model);
  const int nj = model.nv - 6;

  double total_mass = 0.0;
  for (int i = 0; i < model.njoints; ++i)
    total_mass += model.inertias[i].mass();

  // Initial state: base at 10 m, identity orientation; joints at 0.3 rad;
  // base angular velocity (0.2, -0.1, 0.3) rad/s, joint velocities 0.5 rad/s.
  Vec q0 = pinocchio::neutral(model);
  q0[2] = 10.0;
  for (int j = 0; j < nj; ++j)
    q0[7 + j] = 0.3;
  Vec v0 = Vec::Zero(model.nv);
  v0[3] = 0.2;
  v0[4] = -0.1;
  v0[5] = 0.3;
  for (int j = 0; j < nj; ++j)
    v0[6 + j] = 0.5;
  // Constant generalised forces: hover force along body z, 0.1 N m on each joint.
  Vec tau = Vec::Zero(model.nv);
  tau[2] = total_mass * 9.81;
  for (int j = 0; j < nj; ++j)
    tau[6 + j] = 0.1;

  std::printf(
    "model %s: nq=%d nv=%d bodies(joints)=%d total mass %.4f kg, Pinocchio %s, aba %s\n",
    urdf.c_str(), (int)model.nq, (int)model.nv, (int)model.njoints, total_mass,
    PINOCCHIO_VERSION,
#ifdef ANCHOR_LIB_ABA
    "precompiled in libpinocchio_default"
#else
    "compiled in this translation unit"
#endif
  );

  // (a) one ABA call
  double sink = 0.0;
  std::vector<double> t_aba;
  for (int r = 0; r <= reps; ++r)
  {
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n_aba; ++i)
    {
      call_aba(model, data, q0, v0, tau);
      clobber();
    }
    const auto t1 = std::chrono::steady_clock::now();
    sink += data.ddq[0];
    if (r > 0) // r == 0 is the warm-up
      t_aba.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n_aba);
  }

  // (b) one RK4 step
  Vec q = q0, v = v0;
  Vec k1(model.nv), k2(model.nv), k3(model.nv), k4(model.nv);
  Vec v2(model.nv), v3(model.nv), v4(model.nv), dq(model.nv);
  Vec q2(model.nq), q3(model.nq), q4(model.nq), qn(model.nq);
  std::vector<double> t_rk4;
  for (int r = 0; r <= reps; ++r)
  {
    q = q0;
    v = v0;
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n_rk4; ++i)
    {
      if (i % RESET_EVERY == 0)
      {
        q = q0;
        v = v0;
      }
      k1 = call_aba(model, data, q, v, tau);
      dq.noalias() = (0.5 * dt) * v;
      pinocchio::integrate(model, q, dq, q2);
      v2.noalias() = v + (0.5 * dt) * k1;

      k2 = call_aba(model, data, q2, v2, tau);
      dq.noalias() = (0.5 * dt) * v2;
      pinocchio::integrate(model, q, dq, q3);
      v3.noalias() = v + (0.5 * dt) * k2;

      k3 = call_aba(model, data, q3, v3, tau);
      dq.noalias() = dt * v3;
      pinocchio::integrate(model, q, dq, q4);
      v4.noalias() = v + dt * k3;

      k4 = call_aba(model, data, q4, v4, tau);
      dq.noalias() = (dt / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4);
      pinocchio::integrate(model, q, dq, qn);
      v.noalias() += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      q.swap(qn);
      clobber();
    }
    const auto t1 = std::chrono::steady_clock::now();
    sink += q[0] + v[0];
    if (r > 0)
      t_rk4.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n_rk4);
  }

  std::printf("  aba call : median %.3f us  (min %.3f, max %.3f; %d reps x %ld calls)\n",
              median(t_aba), *std::min_element(t_aba.begin(), t_aba.end()),
              *std::max_element(t_aba.begin(), t_aba.end()), reps, n_aba);
  std::printf("  RK4 step : median %.3f us  (min %.3f, max %.3f; %d reps x %ld steps)\n",
              median(t_rk4), *std::min_element(t_rk4.begin(), t_rk4.end()),
              *std::max_element(t_rk4.begin(), t_rk4.end()), reps, n_rk4);
  std::printf("  (checksum %.6g)\n", sink);
  return 0;
}
