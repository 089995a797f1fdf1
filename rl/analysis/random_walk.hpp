// The paper's Appendix A.3 example, simulated: a walk on ℤ from x = 0 that steps +1 with
// probability p and −1 otherwise; x = L violates the constraint (and resets the walk).
// N is the number of steps to the first violation; r, the share of violating samples under
// continuous sampling, is 1/μ_N.
//
// The appendix's closed forms, beside what the derivation gives when N is written as the sum
// of L independent first-passage times M₁ + … + M_L (each from x to x + 1):
//   μ_M = 1/(2p − 1),  σ²_M = 4p(1 − p)/(2p − 1)³                 (appendix, and here)
//   μ_N = L·μ_M                                                   (appendix, and here)
//   σ²_N = L²·σ²_M,  σ²_N(r) = 4p(1 − p)/(2p − 1) · 1/r²          (appendix: "N = LM")
//   σ²_N = L·σ²_M,   σ²_N(r) = 4p(1 − p)/(2p − 1)² · 1/r          (sum of L i.i.d. terms)
// The CDF of x = 0 is F = E[γ^N] = φ(γ)^L with φ(γ) = E[γ^M] = (1 − √(1 − 4p(1−p)γ²))/(2(1−p)γ)
// (the first-passage generating function), which lets Theorem 1's bound on the Monte Carlo
// estimate's relative error be set beside the measured error.
#pragma once
#include <cstdint>
#include <vector>

namespace fdpi::rl::analysis {

struct WalkClosedForm {
  double mu_m, var_m;           // one first passage
  double mu_n;                  // μ_N
  double var_n_paper;           // L²·σ²_M (the appendix)
  double var_n_sum;             // L·σ²_M (the sum of L independent passages)
  double r;                     // 1/μ_N
  double var_of_r_paper;        // 4p(1−p)/(2p−1)/r²
  double var_of_r_sum;          // 4p(1−p)/(2p−1)²/r
};
WalkClosedForm walk_closed_form(double p, int L);

struct WalkSample {
  long samples = 0;
  double mean = 0, var = 0;     // of N (unbiased variance)
  double se_mean = 0, se_var = 0;  // standard errors (the variance's from the fourth moment)
  double r_continuous = 0;      // violations per step of one continuous walk (reset at L)
  long steps = 0;               // steps simulated for r_continuous
};
// `samples` first-violation times from x = 0 (walks longer than max_steps are cut there and
// counted in `cut`), and one continuous walk of `continuous_steps` steps for r
WalkSample simulate_walk(double p, int L, long samples, long continuous_steps, uint64_t seed, long max_steps,
                         long& cut);

// F = E[γ^N] of x = 0, exactly
double walk_cdf(double p, int L, double gamma);

struct McError {
  double measured = 0;          // E|F̂ − F|/F over the repetitions, F̂ the mean of γ^N over K walks
  double bound_appendix = 0;    // Theorem 1, appendix form: |ln γ|σ_N/√K + (ln γ)²σ²_N/γ^μ_N
  double bound_eq7 = 0;         // the main text's eq. (7), which prints σ²_N in the first term
};
McError mc_relative_error(double p, int L, double gamma, int K, int repetitions, uint64_t seed);

}  // namespace fdpi::rl::analysis
