// Fossen's model (eq:sys_dynamic): M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau, and RK4.
//
// The terms are those documented in caves_sim/vehicles.py; the library is built with
// -ffp-contract=off (no fused multiply-add), so a run's results do not depend on the machine's
// instruction set.
#include "caves_sim/fossen.h"

#include <cmath>

extern "C" void caves_fossen_derivative(const caves_vehicle* p, const double eta[6],
                                        const double nu[6], const double tau[6],
                                        const double current[3], const double force[3],
                                        double eta_dot[6], double nu_dot[6]) {
  // R = Rz(psi) Ry(theta) Rx(phi), world <- body
  const double cr = std::cos(eta[3]), sr = std::sin(eta[3]);
  const double cp = std::cos(eta[4]), sp = std::sin(eta[4]);
  const double cy = std::cos(eta[5]), sy = std::sin(eta[5]);
  const double r00 = cy * cp, r01 = cy * sp * sr - sy * cr, r02 = cy * sp * cr + sy * sr;
  const double r10 = sy * cp, r11 = sy * sp * sr + cy * cr, r12 = sy * sp * cr - cy * sr;
  const double r20 = -sp, r21 = cp * sr, r22 = cp * cr;
  const double v0 = nu[0], v1 = nu[1], v2 = nu[2], w0 = nu[3], w1 = nu[4], w2 = nu[5];
  // v_r = v - R^T v_c: the velocity relative to the water
  const double c0 = current[0], c1 = current[1], c2 = current[2];
  const double vr0 = v0 - (r00 * c0 + r10 * c1 + r20 * c2);
  const double vr1 = v1 - (r01 * c0 + r11 * c1 + r21 * c2);
  const double vr2 = v2 - (r02 * c0 + r12 * c1 + r22 * c2);
  // C_RB nu = [m w x v; w x (I w)]
  const double m = p->mass;
  const double iw0 = p->inertia[0] * w0, iw1 = p->inertia[1] * w1, iw2 = p->inertia[2] * w2;
  const double crb[6] = {m * (w1 * v2 - w2 * v1), m * (w2 * v0 - w0 * v2), m * (w0 * v1 - w1 * v0),
                         w1 * iw2 - w2 * iw1, w2 * iw0 - w0 * iw2, w0 * iw1 - w1 * iw0};
  // C_A nu_r = [-(A11 v_r) x w; -(A11 v_r) x v_r - (A22 w) x w]
  const double* a = p->added_mass;
  const double av0 = a[0] * vr0, av1 = a[1] * vr1, av2 = a[2] * vr2;
  const double aw0 = a[3] * w0, aw1 = a[4] * w1, aw2 = a[5] * w2;
  const double ca[6] = {-(av1 * w2 - av2 * w1), -(av2 * w0 - av0 * w2), -(av0 * w1 - av1 * w0),
                        -(av1 * vr2 - av2 * vr1) - (aw1 * w2 - aw2 * w1),
                        -(av2 * vr0 - av0 * vr2) - (aw2 * w0 - aw0 * w2),
                        -(av0 * vr1 - av1 * vr0) - (aw0 * w1 - aw1 * w0)};
  // g(eta) in the body frame: R^T [0, 0, B - W] + r_B x R^T [0, 0, B] (world z up)
  const double gz = p->buoyancy - p->weight, bz = p->buoyancy;
  const double g0 = r00 * 0.0 + r10 * 0.0 + r20 * gz, g1 = r01 * 0.0 + r11 * 0.0 + r21 * gz,
               g2 = r02 * 0.0 + r12 * 0.0 + r22 * gz;
  const double b0 = r00 * 0.0 + r10 * 0.0 + r20 * bz, b1 = r01 * 0.0 + r11 * 0.0 + r21 * bz,
               b2 = r02 * 0.0 + r12 * 0.0 + r22 * bz;
  const double* rb = p->buoyancy_centre;
  const double restoring[6] = {g0, g1, g2, rb[1] * b2 - rb[2] * b1, rb[2] * b0 - rb[0] * b2,
                               rb[0] * b1 - rb[1] * b0};
  // the external force, world -> body
  const double f0 = force[0], f1 = force[1], f2 = force[2];
  const double f_ext[6] = {r00 * f0 + r10 * f1 + r20 * f2, r01 * f0 + r11 * f1 + r21 * f2,
                           r02 * f0 + r12 * f1 + r22 * f2, 0.0, 0.0, 0.0};
  const double nur[6] = {vr0, vr1, vr2, w0, w1, w2};
  for (int i = 0; i < 6; ++i) {
    if (!p->dof[i]) {
      nu_dot[i] = 0.0;
      continue;
    }
    // D(nu_r) nu_r = (D_lin + D_quad |nu_r|) nu_r
    const double d = (p->linear_damping[i] + p->quadratic_damping[i] * std::fabs(nur[i])) * nur[i];
    nu_dot[i] = (tau[i] + restoring[i] + f_ext[i] - crb[i] - ca[i] - d) / p->total_mass[i];
  }
  // kinematics: p_dot = R v, Euler rates from body rates (ZYX)
  const double ct = std::fabs(cp) > 1e-6 ? cp : 1e-6;
  const double tt = sp / ct;
  eta_dot[0] = r00 * v0 + r01 * v1 + r02 * v2;
  eta_dot[1] = r10 * v0 + r11 * v1 + r12 * v2;
  eta_dot[2] = r20 * v0 + r21 * v1 + r22 * v2;
  eta_dot[3] = w0 + sr * tt * w1 + cr * tt * w2;
  eta_dot[4] = cr * w1 - sr * w2;
  eta_dot[5] = (sr * w1 + cr * w2) / ct;
}

extern "C" void caves_fossen_rk4(const caves_vehicle* p, double dt, const double inputs[12],
                                 double state[12]) {
  const double* tau = inputs;
  const double* current = inputs + 6;
  const double* force = inputs + 9;
  double k[4][12], x[12];
  const double weight[3] = {0.5 * dt, 0.5 * dt, dt};
  caves_fossen_derivative(p, state, state + 6, tau, current, force, k[0], k[0] + 6);
  for (int s = 1; s < 4; ++s) {
    for (int i = 0; i < 12; ++i) x[i] = state[i] + weight[s - 1] * k[s - 1][i];
    caves_fossen_derivative(p, x, x + 6, tau, current, force, k[s], k[s] + 6);
  }
  const double sixth = dt / 6.0;
  for (int i = 0; i < 12; ++i)
    state[i] = state[i] + sixth * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
  for (int i = 3; i < 6; ++i) state[i] = std::atan2(std::sin(state[i]), std::cos(state[i]));
}
