#pragma once
// Scaling function of Lemma 2, eqs. (5)-(6), and the distance-ratio scaling eta_i of eq. (11).

namespace blf {

// varpi(t, T_s), eq. (5). T_s <= 0 means "already scaled": returns 1.
double scaling(double t_s, double exit_time_s);

// d/dt varpi(t, T_s), eq. (6).
double scaling_rate(double t_s, double exit_time_s);

}  // namespace blf
