// Fossen's vehicle model (eq:sys_dynamic) and its RK4 step: the stub simulator's inner loop.
// A C interface, loaded by caves_sim.vehicles through ctypes. Frames, units and the terms are
// those documented in caves_sim/vehicles.py and docs/frames.md.
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

// The constants of one vehicle (caves_sim.vehicles.VehicleParams, derived once).
typedef struct {
  double mass;                 // kg
  double inertia[3];           // Ixx, Iyy, Izz about the CG, kg m^2
  double added_mass[6];        // positive magnitudes X_u_dot ... N_r_dot
  double linear_damping[6];
  double quadratic_damping[6];
  double total_mass[6];        // diagonal of M = M_RB + M_A
  double weight;               // N
  double buoyancy;             // N
  double buoyancy_centre[3];   // r_B, body frame, m
  int dof[6];                  // 1 for the axes that move
} caves_vehicle;

// eta_dot, nu_dot at (eta, nu) with thrust tau (body), current (world, m/s), force (world, N).
void caves_fossen_derivative(const caves_vehicle* p, const double eta[6], const double nu[6],
                             const double tau[6], const double current[3], const double force[3],
                             double eta_dot[6], double nu_dot[6]);

// One classical Runge-Kutta step of length dt with the inputs held; angles wrapped to (-pi, pi].
// state = [eta; nu], advanced in place. inputs = [tau (6); current (3); force (3)].
void caves_fossen_rk4(const caves_vehicle* p, double dt, const double inputs[12], double state[12]);

#ifdef __cplusplus
}
#endif
