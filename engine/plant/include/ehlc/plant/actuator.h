// Simulated electro-hydraulic actuator: a speed-controlled motor drives a bidirectional
// fixed-displacement pump between the two chambers of a single-rod cylinder that lifts a
// load (the paper's rig, Fig. 5). It stands in for the real actuator: deterministic, no
// threads, no allocation in step().
//
// States: motor/pump speed omega, chamber pressures p1 (cap side) and p2 (rod side), piston
// position x (0 = retracted) and speed v. Positive omega pumps from the rod-side line into
// the cap-side line and extends the piston. Pressures are gauge pressures (tank = 0).
//
// Motor (speed loop with a torque limit):
//     d omega/dt = clamp((clamp(omega_ref, +-omega_max) - omega) / tau_m, +-alpha_max)
//
// Pump and lines (flows in m^3/s):
//     Q_p = D omega                          displacement D per radian
//     Q_i = C_i (p1 - p2)                    internal (cross-port) leakage, pump and piston seal
//     Q_ej = C_e pj                          external leakage of line j to the case drain
//     Q_mj = K_m max(0, p_acc - p_crack - pj)   make-up check valve from the accumulator
//     Q_rj = K_r max(0, pj - p_relief)       relief valve to the accumulator line
//
// Chambers (effective bulk modulus beta_e(p, T), volumes with the dead volumes V_0j):
//     dp1/dt = beta_e / (V_01 + A1 x)       ( Q_p - Q_i - Q_e1 + Q_m1 - Q_r1 - A1 v)
//     dp2/dt = beta_e / (V_02 + A2 (L - x)) (-Q_p + Q_i - Q_e2 + Q_m2 - Q_r2 + A2 v)
//
// Piston and load (mass m = m_0 + m_load, lifted against gravity on extension, angle theta):
//     m dv/dt = p1 A1 - p2 A2 - m g sin(theta) - F_f(v)
//     F_f(v)  = sign(v) (F_c + (F_s - F_c) exp(-(v / v_s)^2)) + b v     (Coulomb, Stribeck, viscous)
// with stiction: the piston stays stuck while |p1 A1 - p2 A2 - m g sin(theta)| <= F_s, and it
// sticks when its speed crosses zero with the net force below F_s. End stops at x = 0 and
// x = L are inelastic.
//
// Where the dead-zone comes from. At rest the accumulator charges both lines to about p_acc,
// so the area difference pushes the piston out with the charge force p_acc (A1 - A2); the load's
// weight pushes it in. To move, the pump must build the pressure difference that overcomes
// weight, charge force and stiction, while the leakage returns part of its flow: below
// omega = (C_e p_high + C_i (p1 - p2)) / D the piston does not move (at the default extending
// edge the drain term is about twice the cross-port one). Lifting (extending) must
// overcome the weight that exceeds the charge force, lowering only stiction less that excess,
// so the extending dead-zone is wider than the retracting one; a heavier load, a lower
// accumulator pressure (less charge force) or hotter, thinner oil (more leakage) widen it.
//
// Load-holding valve: a pilot-operated double check valve between the pump's ports and the
// lines to the cylinder, modelled as an on/off poppet with a command (what a real one does when
// its pilot is switched). Commanded closed, the poppets seat holding_valve_engage_s later;
// commanded open, they lift holding_valve_release_s later; a repeated command does not restart
// the delay, the opposite one cancels the change under way. Open, the valve is not there: the
// equations above. Closed, it isolates each chamber and its line from the pump, the pump's
// leakage, the make-up and the relief valves; only its seat leaks, C_v pj to the drain:
//     dp1/dt = beta_e / (V_01 + A1 x)       (-C_v p1 - A1 v)
//     dp2/dt = beta_e / (V_02 + A2 (L - x)) (-C_v p2 + A2 v)
// so the piston is held by the stiffness of the trapped oil. Assumed: the valve sits at the
// pump's ports, so each trapped volume is the whole chamber and line (the hydraulic resonance
// stays the open valve's); C_i is all the pump's (a piston seal leaking between the trapped
// chambers would change little: the cap side cannot empty into the smaller rod side without
// compressing it); the closed valve blocks both ways (a real check's free flow towards the
// cylinder is left out: the pump is not to be driven against a closed valve); the oil between
// pump and valve is not modelled, so the motor follows its speed command and the pump spins
// with no flow reaching the cylinder, and on opening the lines take up the chambers'
// pressures. C_v scales with temperature like the other leakage.
//
// Temperature T: viscosity mu(T) = mu_ref exp(-k_mu (T - T_ref)); leakage coefficients scale
// with mu_ref / mu(T) (laminar gaps), viscous friction with mu(T) / mu_ref; the oil's bulk
// modulus falls by k_beta per kelvin. Entrained air makes the effective modulus pressure
// dependent: 1 / beta_e = 1 / beta_oil + eps_air p_atm^(1/kappa) / (kappa p_abs^(1 + 1/kappa)).
//
// Integration: fixed sub-steps (default 0.1 ms). Pressures are advanced semi-implicitly: every
// flow term linear in the chamber's own pressure (leakage, open valves) is taken at the new
// pressure, so the stiff valve and leakage dynamics stay stable at any sub-step; the motor lag
// and the viscous friction are backward Euler too; the piston uses symplectic Euler (speed
// first, then position), and the constructor refuses a sub-step too long for the hydraulic
// resonance (h omega_n > 0.5 with the smallest chamber). Sensors add seeded Gaussian noise and
// A/D quantisation. Same parameters and seed, same trajectory, bit for bit.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "ehlc/numeric/random.h"

namespace ehlc::plant {

/// Physical parameters of the rig, SI units. Defaults: a small laboratory rig; the reason for
/// each value is given in scenarios/plant/lab-rig.toml, which holds the same numbers.
struct ActuatorParams {
  // Motor speed loop
  double motor_time_constant_s = 0.03;  ///< tau_m
  double max_speed_rad_s = 157.08;      ///< omega_max, 1500 rpm
  double max_accel_rad_s2 = 3000.0;     ///< alpha_max, from the torque limit
  // Pump
  double displacement_m3_rad = 4.7746e-7;     ///< D: 3 cc/rev
  double internal_leakage_m3_s_pa = 3.0e-12;  ///< C_i at the reference temperature
  double external_leakage_m3_s_pa = 0.6e-12;  ///< C_e at the reference temperature
  // Cylinder
  double bore_m = 0.040;
  double rod_m = 0.020;
  double stroke_m = 0.250;
  double dead_volume_cap_m3 = 4.0e-5;  ///< V_01: hose and port volume, cap side
  double dead_volume_rod_m3 = 4.0e-5;  ///< V_02
  // Load
  double moving_mass_kg = 150.0;  ///< m_0: piston, rod and the guided carriage
  double load_mass_kg = 0.0;      ///< m_load
  double incline_deg = 90.0;      ///< theta: 90 = vertical lift
  // Friction
  double stiction_n = 300.0;          ///< F_s
  double coulomb_n = 180.0;           ///< F_c
  double stribeck_speed_m_s = 0.004;  ///< v_s
  double viscous_n_s_m = 2000.0;      ///< b at the reference temperature
  // Accumulator and valves
  double accumulator_pa = 40.0e5;        ///< p_acc
  double makeup_crack_pa = 0.3e5;        ///< p_crack
  double makeup_gain_m3_s_pa = 2.0e-10;  ///< K_m, open make-up valve
  double relief_pa = 120.0e5;            ///< p_relief
  double relief_gain_m3_s_pa = 2.0e-10;  ///< K_r
  // Load-holding valve (pilot-operated double check between pump and cylinder, on/off poppet)
  double holding_valve_engage_s = 0.03;   ///< from the close command until the poppets seat; 0 = immediate
  double holding_valve_release_s = 0.03;  ///< from the open command until the valve is open; 0 = immediate
  /// C_v: seat leakage of the closed valve per Pa of chamber pressure to the drain, at the
  /// reference temperature.
  double holding_valve_leakage_m3_s_pa = 1.0e-16;
  // Oil
  double oil_bulk_modulus_pa = 1.0e9;     ///< beta_oil with hose compliance, reference temperature
  double bulk_modulus_per_k = 0.006;      ///< k_beta, relative fall per kelvin
  double air_fraction = 0.01;             ///< eps_air at atmospheric pressure
  double temperature_c = 25.0;            ///< T
  double reference_temperature_c = 25.0;  ///< T_ref
  double viscosity_per_k = 0.03;          ///< k_mu
  // Integration
  double substep_s = 1.0e-4;
};

/// Slow drift of the operating conditions during a run (the paper's Fig. 30), linear from the
/// start values in ActuatorParams to these end values over `duration_s`, then held.
struct ActuatorDrift {
  bool enabled = false;
  double duration_s = 0.0;
  double accumulator_end_pa = 30.0e5;
  double temperature_end_c = 60.0;
};

/// What the sensors of Fig. 5 read.
struct SensorSample {
  double y_m = 0.0;               ///< piston position
  double v_m_s = 0.0;             ///< piston speed
  double omega_rad_s = 0.0;       ///< pump speed
  double load_pressure_pa = 0.0;  ///< P_l = p1 - p2
};

struct SensorNoise {
  double position_std_m = 0.0;
  double speed_std_m_s = 0.0;
  double omega_std_rad_s = 0.0;
  double pressure_std_pa = 0.0;
  // A/D converters: 0 bits means no quantisation; the ranges are the converters' spans.
  unsigned adc_bits = 0;
  double position_span_m = 0.25;
  double speed_span_m_s = 0.2;
  double omega_span_rad_s = 400.0;
  double pressure_span_pa = 300.0e5;
};

class Actuator {
 public:
  /// State vector layout.
  enum Index : Eigen::Index { kOmega = 0, kP1 = 1, kP2 = 2, kX = 3, kV = 4, kStateSize = 5 };
  using State = Eigen::Matrix<double, kStateSize, 1>;

  /// Throws std::invalid_argument naming a parameter that is not physical (non-positive
  /// areas, rod >= bore, negative leakage, and so on).
  Actuator(const ActuatorParams& params, const ActuatorDrift& drift = {}, const SensorNoise& noise = {},
           std::uint64_t seed = 1);

  /// Puts the piston at rest at position x with the chamber pressures balancing the weight
  /// (low side at the make-up level), opens the load-holding valve (no change pending) and
  /// restarts the clock, so the drift starts over. The high side then drains towards the
  /// make-up level through leakage within tens of ms. The sensor-noise stream is not restarted.
  void reset(double x_m) noexcept;

  /// Advances the plant by dt with the command held: ceil(dt / substep_s) equal sub-steps
  /// (at most 10^7, so a step longer than 10^7 sub-steps uses longer ones).
  void step(double omega_ref_rad_s, double dt_s) noexcept;

  /// Changes the load (m_load) from now on, the state and the clock left as they are: a part
  /// loaded or unloaded while the axis stands (the service's load through its days). Throws
  /// std::invalid_argument naming load_mass_kg when it is negative or not finite, or when the
  /// lighter load would make substep_s too long for the resonance (as the constructor checks).
  void set_load_mass_kg(double kg);

  /// Commands the load-holding valve: closed (true) or open (false). The valve reaches the
  /// commanded state holding_valve_engage_s (closing) or holding_valve_release_s (opening) of
  /// simulated time later, at a sub-step's end; a delay of 0 switches it now. The same command
  /// again does not restart the delay; the opposite one before the switch cancels it.
  void command_holding_valve(bool close) noexcept;
  /// Whether the valve's poppets are seated now (the physical state, not the command).
  [[nodiscard]] bool holding_valve_closed() const noexcept { return valve_closed_; }

  /// Sensor readings of the current state (advances the noise generator when noise is on).
  SensorSample measure() noexcept;

  [[nodiscard]] const State& state() const noexcept { return state_; }
  /// Time since the last reset: the sum of the steps' lengths, each to the nanosecond, kept as
  /// an integer count (time_ns); in seconds, exact to the nanosecond for 104 days.
  [[nodiscard]] double time_s() const noexcept { return time_s_; }
  [[nodiscard]] std::int64_t time_ns() const noexcept { return clock_ns_; }
  [[nodiscard]] bool stuck() const noexcept { return stuck_; }
  [[nodiscard]] const ActuatorParams& params() const noexcept { return params_; }
  /// Current accumulator pressure and oil temperature (after drift).
  [[nodiscard]] double accumulator_pa() const noexcept { return accumulator_pa_; }
  [[nodiscard]] double temperature_c() const noexcept { return temperature_c_; }
  /// Effective bulk modulus at a gauge pressure, at the current temperature.
  [[nodiscard]] double bulk_modulus(double p_pa) const noexcept;

  /// Net static force on the piston from the chambers and gravity, positive extending.
  [[nodiscard]] double net_force_n() const noexcept;

 private:
  void substep(double omega_ref, double h) noexcept;
  void check_substep(const ActuatorParams& p, const ActuatorDrift& drift) const;
  void update_conditions() noexcept;
  void advance_holding_valve(double h) noexcept;

  ActuatorParams params_;
  ActuatorDrift drift_;
  SensorNoise noise_;
  numeric::Random rng_;
  State state_ = State::Zero();
  bool stuck_ = true;
  std::int64_t clock_ns_ = 0;  // the steps' lengths summed, in whole nanoseconds
  double time_s_ = 0.0;        // clock_ns_ in seconds; within a step, its sub-steps' time
  // Load-holding valve: the physical state, the last command, and the delay left until the
  // state follows the command (counted only while they differ).
  bool valve_closed_ = false;
  bool valve_commanded_closed_ = false;
  double valve_delay_left_s_ = 0.0;
  // Derived constants and the conditions of the current time.
  double area_cap_ = 0.0;
  double area_rod_ = 0.0;
  double weight_n_ = 0.0;
  double accumulator_pa_ = 0.0;
  double temperature_c_ = 0.0;
  double leak_scale_ = 1.0;   // mu_ref / mu(T)
  double oil_modulus_ = 0.0;  // beta_oil(T)
};

}  // namespace ehlc::plant
