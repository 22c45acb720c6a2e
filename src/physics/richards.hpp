#pragma once
// The Richards part of the model (spec §4, Chapter 6): van Genuchten–Mualem closures of a
// porous material, its water storage, and the SPH exchange of water between particle pairs.
//
// Closures (Eq. 6.2), psi the pressure head (m), m = 1 - 1/n:
//   Se    = [1 + |alpha psi|^n]^(-m)                         (psi < 0), 1 otherwise
//   k_r   = Se^0.5 [1 - (1 - Se^(1/m))^m]^2                   (psi < 0), 1 otherwise
//   C_m   = alpha m/(1-m) (Theta_s - Theta_r) Se^(1/m) (1 - Se^(1/m))^m  (psi < 0), 0 otherwise
//   Theta = Theta_r + Se (Theta_s - Theta_r)                  (<= Theta_s always)
//
// State variable. The mixed form (Eq. 6.1) reads  dW/dt = (C_m + rho g Se S_s) dpsi/dt
// = div(K_s k_r grad H): the storage W that the fluxes change has the capacity
// C_eff = C_m + rho g S_s Se, i.e. it is the van Genuchten water content plus the elastic
// (specific-storage) part,
//   W(psi) = Theta(psi) + rho g S_s G(psi),   G(psi) = integral_0^psi Se dpsi'
// (G = psi for psi >= 0; G < 0 for psi < 0: at suction the water and the matrix hold less
// than at atmospheric pressure). Each porous particle carries W (Particles::theta) as its
// state, so the water balance V0 sum W is conserved exactly by the pair fluxes; its head
// follows as psi = W^-1 (psi_of_storage, Newton from the previous head). Above saturation
// (W > Theta_s) the head is positive, psi = (W - Theta_s)/(rho g S_s), while the water
// content Theta(psi) stays capped at Theta_s, as the spec requires. S_s must be positive:
// with S_s = 0 a saturated particle has no capacity (C_eff = 0) and the explicit scheme no
// time step. For n = 2, G(psi) = -asinh(alpha |psi|)/alpha; in general G is tabulated
// (cubic Hermite in u = ln(1 + alpha |psi|), exact derivative).
//
// Pair exchange (Eq. 6.15 as restated in spec §4, the Cleary–Monaghan Laplacian), equal
// masses m:
//   dW_i/dt = sum_j m (1/rho_i + 1/rho_j) K_ij (H_i - H_j) (dW/dr)(r_ij) / r_ij,
//   H = psi + z (z the elevation against gravity).
// Pair conductivity K_ij from the two sides' K_s k_r (K_i, K_j), the fluid side of a
// fluid–porous pair taking the porous partner's K_s with k_r = 1 (spec §4); the case key
// physics.richards_pair_conductivity picks the mean (PairConductivity below). The default is
// the ARITHMETIC mean (K_i + K_j)/2: the mean of the two one-sided values the thesis's form
// used, and unlike the harmonic mean it does not shut a wetting front out of dry matrix
// (k_r ~ 1e-3 there). Every choice is symmetric in (i, j) to the bit, and the pair term
// multiplies H_i - H_j (a double difference, exactly antisymmetric): every pair moves as much
// water out of one particle as into the other.
//
// Diagonal anisotropy K_s = diag(Kx, Ky, Kz): a pair along the unit vector e uses
// K(e) = K'x ex^2 + K'y ey^2 + K'z ez^2 with K'a = (5 Ka - (Kx + Ky + Kz))/2, which makes the
// operator's continuum limit div(diag(Kx, Ky, Kz) grad H) (the angular moments of e are
// <ex^4> = 1/5, <ex^2 ey^2> = 1/15); K' must stay positive, i.e. 5 min K > Kx + Ky + Kz.
//
// Time step (explicit Euler in W, see RichardsExchange): linearised, dpsi_i/dt =
// (1/C_i) sum_j a_ij (H_j - H_i) with a_ij = -m (1/rho_i + 1/rho_j) K_ij W'/r >= 0. The
// update psi_i + dt/C_i sum_j a_ij (psi_j - psi_i) is a convex combination of the old heads
// (no new extrema, no oscillation) when dt <= C_i / sum_j a_ij for every i; by Gershgorin
// the eigenvalues of the operator lie in [0, 2 max_i sum_j a_ij / C_i], so the bound is also
// stable. The stability limit itself, 2 / lambda_max, lies between 1 and 2 times the bound and
// depends on the lattice: 1.84 times it at h = 3.42 dx, 1.39 at h = 2 dx (the (pi, pi, pi)
// mode; measured on a saturated column), hence physics.richards_dt_safety <= 1. On a full lattice sum_j a_ij ~ 2 K (4 pi int_0^h W dr) =
// 28 K / h^2 (Wendland C2), i.e. dt <= C h^2 / (28 K).
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "physics/kernels.hpp"
#include "physics/pair_conductivity.hpp"

namespace pfsph {

struct VanGenuchten {
  double theta_s = 0, theta_r = 0;  // saturated / residual volumetric water content
  double alpha = 0;                 // 1/m
  double n = 2, m = 0.5;            // m = 1 - 1/n

  bool n_is_2 = true;                // n = 2 (m = 1/2): square roots instead of pow

  static VanGenuchten make(double theta_s, double theta_r, double alpha, double n) {
    return {theta_s, theta_r, alpha, n, 1.0 - 1.0 / n, n == 2.0};
  }
  double Se(double psi) const {
    if (psi >= 0) return 1.0;
    const double y = alpha * psi;
    if (n_is_2) return 1.0 / std::sqrt(1.0 + y * y);
    return std::pow(1.0 + std::pow(-y, n), -m);
  }
  double pow_inv_m(double se) const { return n_is_2 ? se * se : std::pow(se, 1.0 / m); }
  double pow_m(double x) const { return n_is_2 ? std::sqrt(x) : std::pow(x, m); }
  double kr_of_Se(double se) const {
    if (se >= 1.0) return 1.0;
    const double a = 1.0 - pow_m(1.0 - pow_inv_m(se));
    return std::sqrt(se) * a * a;
  }
  double kr(double psi) const { return psi >= 0 ? 1.0 : kr_of_Se(Se(psi)); }
  double Cm_of_Se(double se) const {
    if (se >= 1.0) return 0.0;
    const double s1m = pow_inv_m(se);
    return alpha * m / (1.0 - m) * (theta_s - theta_r) * s1m * pow_m(1.0 - s1m);
  }
  double Cm(double psi) const { return psi >= 0 ? 0.0 : Cm_of_Se(Se(psi)); }
  double theta(double psi) const { return theta_r + Se(psi) * (theta_s - theta_r); }
  // Inverse of theta(psi): the head of a given water content; 0 at or above Theta_s.
  // Theta must exceed Theta_r (at Theta_r the head is -infinity).
  double psi_of_theta(double th) const {
    if (th >= theta_s) return 0.0;
    const double se = (th - theta_r) / (theta_s - theta_r);
    return -std::pow(std::pow(se, -1.0 / m) - 1.0, 1.0 / n) / alpha;
  }
};

// A porous material: closures, specific storage, saturated conductivity, and the storage
// W(psi) with its inverse.
class RichardsMaterial {
 public:
  VanGenuchten vg;
  double rho_g_Ss = 0;            // rho g S_s, 1/m
  double Ks[3] = {0, 0, 0};       // diagonal saturated conductivity, m/s
  double Kpair[3] = {0, 0, 0};    // K' of the pair projection (header comment)
  static constexpr double kPsiMin = -1e6;  // m: heads below are clamped (W ~ Theta_r there)

  static RichardsMaterial make(const VanGenuchten& vg, double rho_g_Ss, const double Ks[3]) {
    RichardsMaterial r;
    r.vg = vg;
    r.rho_g_Ss = rho_g_Ss;
    r.set_conductivity(Ks);
    r.build_table();
    r.storage_min_ = r.storage(kPsiMin);
    return r;
  }
  // K_s and the pair projection's K' (the storage W(psi) does not depend on them).
  void set_conductivity(const double K[3]) {
    const double sum = K[0] + K[1] + K[2];
    for (int a = 0; a < 3; ++a) {
      Ks[a] = K[a];
      Kpair[a] = K[0] == K[1] && K[1] == K[2] ? K[a] : 0.5 * (5.0 * K[a] - sum);
    }
  }
  // Effective capacity dW/dpsi = C_m + rho g S_s Se (1/m).
  double capacity(double psi) const {
    const double se = vg.Se(psi);
    return (psi >= 0 ? 0.0 : vg.Cm_of_Se(se)) + rho_g_Ss * se;
  }
  // G(psi) = integral_0^psi Se dpsi' (m).
  double G(double psi) const {
    if (psi >= 0) return psi;
    return -integral_Se(vg.alpha * -psi) / vg.alpha;
  }
  // Storage W(psi) = Theta(psi) + rho g S_s G(psi).
  double storage(double psi) const { return vg.theta(psi) + rho_g_Ss * G(psi); }
  // W(psi) and dW/dpsi at psi < 0. For n = 2 from one square root and one log1p: with
  // y = alpha |psi| and s = sqrt(1 + y^2), Se = 1/s, asinh(y) = log1p(y + y^2/(1 + s)) and
  // C_m = alpha (Theta_s - Theta_r) y / s^3 (m = 1/2: Se^2 sqrt(1 - Se^2) = y/s^3).
  void storage_and_capacity(double psi, double& w, double& c) const {
    if (vg.n_is_2) {
      const double y = -vg.alpha * psi, s = std::sqrt(1.0 + y * y), se = 1.0 / s;
      const double dth = vg.theta_s - vg.theta_r;
      w = vg.theta_r + se * dth - rho_g_Ss * std::log1p(y + y * y / (1.0 + s)) / vg.alpha;
      c = vg.alpha * dth * y * se * se * se + rho_g_Ss * se;
      return;
    }
    const double se = vg.Se(psi);
    w = vg.theta_r + se * (vg.theta_s - vg.theta_r) + rho_g_Ss * G(psi);
    c = vg.Cm_of_Se(se) + rho_g_Ss * se;
  }
  // psi with storage(psi) = w, by safeguarded Newton from `guess` (deterministic: a pure
  // function of w and guess). Above Theta_s explicit; below storage(kPsiMin) clamped.
  // It stops when the Newton step falls below 1e-14 (1 + |psi|). Where Newton would leave
  // the bracket [lo, hi] it takes the secant of a tight bracket or bisects a wide one in
  // u = ln(1 + alpha |psi|) (the bracket spans decades of head; a plain midpoint of
  // [-1e6, 0] takes ~50 halvings).
  // A guess at or above 0 (the particle was saturated) starts instead from the root of the
  // larger of W's two leading terms below saturation, Theta_s - W ~ rho g S_s |psi| and
  // ~ (Theta_s - Theta_r) m (alpha |psi|)^n, which bounds the root from the dry side.
  // `iterations`, when given, receives the number of storage evaluations (tests).
  double psi_of_storage(double w, double guess, int* iterations = nullptr) const {
    int unused;
    int& evals = iterations ? *iterations : unused;
    evals = 0;
    if (w >= vg.theta_s) return rho_g_Ss > 0 ? (w - vg.theta_s) / rho_g_Ss : 0.0;
    double lo = kPsiMin, hi = 0.0;  // storage(lo) <= w < storage(hi) = Theta_s
    if (w <= storage_min_) return lo;
    if (!(guess < 0)) {
      const double deficit = vg.theta_s - w;
      double a = rho_g_Ss > 0 ? deficit / rho_g_Ss : -kPsiMin;
      if (vg.theta_s > vg.theta_r)
        a = std::min(a, std::pow(deficit / ((vg.theta_s - vg.theta_r) * vg.m), 1.0 / vg.n) / vg.alpha);
      guess = -a;
    }
    double psi = std::clamp(guess, lo, -1e-300);
    if (!(psi > lo && psi < hi)) psi = 0.5 * (lo + hi);
    const double alpha = vg.alpha;
    auto log_midpoint = [alpha](double a, double b) {  // a, b <= 0
      return -(std::sqrt((1.0 - alpha * a) * (1.0 - alpha * b)) - 1.0) / alpha;
    };
    double f_lo = storage_min_ - w, f_hi = vg.theta_s - w;  // f = storage - w at lo, hi
    for (int it = 0; it < 100; ++it) {
      // storage and capacity at psi < 0, sharing Se
      double f, c;
      storage_and_capacity(psi, f, c);
      ++evals;
      f -= w;
      if (f == 0) return psi;
      if (f > 0) { hi = psi; f_hi = f; } else { lo = psi; f_lo = f; }
      double next = c > 0 ? psi - f / c : log_midpoint(lo, hi);
      // Converged: the Newton step is below rounding (it may round onto psi, a bracket end).
      if (std::abs(next - psi) <= 1e-14 * (1.0 + std::abs(psi))) return std::clamp(next, lo, hi);
      if (!(next > lo && next < hi)) {
        // Newton left the bracket: the secant of the bracket where the bracket is tight (a
        // root next to one end), else the midpoint in u.
        next = lo + (hi - lo) * (f_lo / (f_lo - f_hi));
        if (!(next > lo && next < hi) || hi - lo > 1e-3 * (1.0 - lo)) next = log_midpoint(lo, hi);
      }
      if (std::abs(next - psi) <= 1e-14 * (1.0 + std::abs(psi))) return next;
      psi = next;
    }
    return psi;
  }

 private:
  // I(y) = integral_0^y (1 + t^n)^(-m) dt, so that G(psi) = -I(alpha |psi|)/alpha.
  double integrand(double t) const { return std::pow(1.0 + std::pow(t, vg.n), -vg.m); }
  double integral_Se(double y) const {
    if (vg.n == 2.0) return std::asinh(y);
    const double u = std::log1p(y);
    if (u >= u_max_) return table_.back() + integrand(std::expm1(u_max_)) * (y - std::expm1(u_max_));
    const double s = u / du_;
    const std::size_t k = std::min<std::size_t>(std::size_t(s), table_.size() - 2);
    const double t = s - double(k);
    // Cubic Hermite in u with the exact slope dI/du = f(y) (1 + y).
    auto slope = [&](std::size_t i) {
      const double yi = std::expm1(double(i) * du_);
      return integrand(yi) * (1.0 + yi) * du_;
    };
    const double p0 = table_[k], p1 = table_[k + 1], m0 = slope(k), m1 = slope(k + 1);
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 +
           (t3 - t2) * m1;
  }
  void build_table() {
    if (vg.n == 2.0) return;
    const std::size_t N = 4096;
    u_max_ = std::log1p(-kPsiMin * std::max(vg.alpha, 1e-300)) + 1.0;
    du_ = u_max_ / double(N);
    table_.assign(N + 1, 0.0);
    // 8-point Gauss–Legendre per interval, in y.
    static const double xg[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                 0.9602898564975363};
    static const double wg[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                 0.1012285362903763};
    for (std::size_t k = 0; k < N; ++k) {
      const double a = std::expm1(double(k) * du_), b = std::expm1(double(k + 1) * du_);
      const double c = 0.5 * (a + b), h = 0.5 * (b - a);
      double s = 0;
      for (int q = 0; q < 4; ++q) s += wg[q] * (integrand(c - h * xg[q]) + integrand(c + h * xg[q]));
      table_[k + 1] = table_[k] + h * s;
    }
  }
  std::vector<double> table_;
  double du_ = 0, u_max_ = 0;
  double storage_min_ = 0;  // storage(kPsiMin)
};

// Per-particle inputs of the exchange, read for partners j (locals and ghosts).
struct RichardsFields {
  const double* head;          // total head H = psi + z, m
  const float* inv_rho;        // 1/rho
  const float *kx, *ky, *kz;   // porous: K' k_r (m/s); others 0
  const float *sx, *sy, *sz;   // porous: K' (k_r = 1); others 0
  const float* fluid;          // 1 for fluid particles, else 0
  const float* takes_part;     // 1 for fluid and porous particles, 0 for impermeable solids
  const float* porous;         // 1 for porous solids, else 0
  // Double positions, read by the periodic-image form (Pair<..., true>): with ghosts, the
  // float relative positions of a pair across a periodic boundary differ by an ulp between
  // its two sides; from double positions the pair's two terms agree to ~1e-16.
  const double *px = nullptr, *py = nullptr, *pz = nullptr;
};

struct RichardsExchange {
  WendlandC2 W;
  double mass = 0;  // kg, equal for all particles
  PairConductivity mean = PairConductivity::arithmetic;

  // c[0] = dW_i/dt contribution (1/s), c[1] = a_ij >= 0 (1/(m s)), for the time step.
  // Isotropic (Aniso = false): only kx, sx are read (the conductivity of every direction).
  // Images (true when there are periodic ghosts): the pair geometry from double positions.
  // AnyMean: the pair mean read from `mean` (PairConductivity); false: the arithmetic mean
  // compiled in (the default, kept free of the per-pair switch).
  template <bool Aniso, bool Images, bool AnyMean = false>
  struct Pair {
    RichardsFields f;
    WendlandC2 W;
    PairConductivity mean;
    float m;
    double Hi;
    float inv_rhoi, kxi, kyi, kzi, sxi, syi, szi, fluidi, parti, porousi;
    double xi, yi, zi, h2;
    void operator()(std::size_t j, float dx, float dy, float dz, float r2, float (&c)[2]) const {
      float r, ex2 = 0, ey2 = 0, ez2 = 0;
      if constexpr (Images) {
        const double ddx = xi - f.px[j], ddy = yi - f.py[j], ddz = zi - f.pz[j];
        double rr2 = ddx * ddx + ddy * ddy + ddz * ddz;
        rr2 = rr2 > 0 ? rr2 : h2;  // j = i (a masked lane): keep it finite
        r = float(std::sqrt(rr2));
        if constexpr (Aniso) {
          ex2 = float(ddx * ddx / rr2); ey2 = float(ddy * ddy / rr2); ez2 = float(ddz * ddz / rr2);
        }
      } else {
        r = std::sqrt(r2);
        if constexpr (Aniso) {
          const float inv_r2 = 1.0f / r2;
          ex2 = dx * dx * inv_r2; ey2 = dy * dy * inv_r2; ez2 = dz * dz * inv_r2;
        }
      }
      // Each side's conductivity along the pair; the fluid side takes the partner's K_s.
      float side_i, side_j;
      if constexpr (Aniso) {
        side_i = kxi * ex2 + kyi * ey2 + kzi * ez2 +
                 fluidi * (f.sx[j] * ex2 + f.sy[j] * ey2 + f.sz[j] * ez2);
        side_j = f.kx[j] * ex2 + f.ky[j] * ey2 + f.kz[j] * ez2 +
                 f.fluid[j] * (sxi * ex2 + syi * ey2 + szi * ez2);
      } else {
        side_i = kxi + fluidi * f.sx[j];
        side_j = f.kx[j] + f.fluid[j] * sxi;
      }
      // Porous–porous and fluid–porous pairs only.
      const float exchange = (parti * f.takes_part[j]) * (1.0f - (1.0f - porousi) * (1.0f - f.porous[j]));
      const double Hj = f.head[j];
      float K;
      if constexpr (AnyMean) K = pair_conductivity(mean, side_i, side_j, Hi, Hj) * exchange;
      else K = 0.5f * (side_i + side_j) * exchange;
      const float g = m * (inv_rhoi + f.inv_rho[j]) * K * W.dWdr_over_r(r);  // <= 0, symmetric
      c[0] = g * float(Hi - Hj);
      c[1] = -g;
    }
  };
  template <bool Aniso = true, bool Images = false, bool AnyMean = false>
  Pair<Aniso, Images, AnyMean> pair(std::size_t i, const RichardsFields& f) const {
    assert(AnyMean || mean == PairConductivity::arithmetic);  // the compiled-in mean
    const double hh = double(W.h) * double(W.h);
    return {f,          W,          mean,       float(mass), f.head[i], f.inv_rho[i], f.kx[i],    f.ky[i],
            f.kz[i],    f.sx[i],    f.sy[i],     f.sz[i],   f.fluid[i],   f.takes_part[i],
            f.porous[i], Images ? f.px[i] : 0.0, Images ? f.py[i] : 0.0, Images ? f.pz[i] : 0.0, hh};
  }
};

}  // namespace pfsph
