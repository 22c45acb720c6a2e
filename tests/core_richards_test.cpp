// Richards closures and pair exchange (spec §4, physics/richards.hpp): hand-computed
// reference values, capacities equal the derivatives of the storage, inverses, bit-exact
// antisymmetry of the pair flux, flux direction, and the operator's continuum limit.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "physics/richards.hpp"

using namespace pfsph;

namespace {
const VanGenuchten kColumn = VanGenuchten::make(0.25, 0.0, 1.0, 2.0);  // Chapter 6.3.1
const VanGenuchten kN3 = VanGenuchten::make(0.35, 0.05, 2.0, 3.0);
RichardsMaterial material(const VanGenuchten& vg, double rho_g_Ss, double Kx, double Ky, double Kz) {
  const double K[3] = {Kx, Ky, Kz};
  return RichardsMaterial::make(vg, rho_g_Ss, K);
}
}  // namespace

TEST(VanGenuchten, HandComputedValues) {
  // psi = -1, alpha = 1, n = 2: Se = 2^-1/2, Se^(1/m) = 1/2.
  EXPECT_NEAR(kColumn.Se(-1.0), 0.70710678118, 1e-10);
  EXPECT_NEAR(kColumn.kr(-1.0), 0.84089641525 * 0.08578643763, 1e-10);  // Se^.5 (1 - 2^-1/2)^2
  EXPECT_NEAR(kColumn.Cm(-1.0), 0.25 * 0.5 * 0.70710678118, 1e-10);      // (Θs-Θr) .5 .5^.5
  EXPECT_NEAR(kColumn.theta(-1.0), 0.25 * 0.70710678118, 1e-10);
  // psi = -2: Se = 5^-1/2, Se^2 = 0.2.
  EXPECT_NEAR(kColumn.Se(-2.0), 0.4472135955, 1e-10);
  EXPECT_NEAR(kColumn.kr(-2.0), 0.66874030498 * std::pow(1 - std::sqrt(0.8), 2), 1e-10);
  EXPECT_NEAR(kColumn.Cm(-2.0), 0.25 * 0.2 * std::sqrt(0.8), 1e-10);
  // n = 3, m = 2/3, alpha = 2, psi = -0.5: |alpha psi| = 1, Se = 2^(-2/3), Se^(1/m) = 1/2.
  EXPECT_NEAR(kN3.Se(-0.5), 0.62996052495, 1e-10);
  EXPECT_NEAR(kN3.kr(-0.5), std::sqrt(0.62996052495) * std::pow(1 - 0.62996052495, 2), 1e-10);
  EXPECT_NEAR(kN3.Cm(-0.5), 2 * 2.0 * 0.30 * 0.5 * 0.62996052495, 1e-10);  // 2 (2/3)/(1/3) ΔΘ .5 .5^(2/3)
  // Saturated: Se = k_r = 1, C_m = 0, Theta = Theta_s.
  for (double psi : {0.0, 0.3}) {
    EXPECT_EQ(kColumn.Se(psi), 1.0);
    EXPECT_EQ(kColumn.kr(psi), 1.0);
    EXPECT_EQ(kColumn.Cm(psi), 0.0);
    EXPECT_EQ(kColumn.theta(psi), 0.25);
  }
}

TEST(VanGenuchten, CapacityIsTheDerivativeOfTheWaterContent) {
  for (const auto* vg : {&kColumn, &kN3})
    for (double psi : {-8.0, -3.0, -1.3, -0.7, -0.2, -0.05}) {
      const double e = 1e-6;
      const double fd = (vg->theta(psi + e) - vg->theta(psi - e)) / (2 * e);
      EXPECT_NEAR(vg->Cm(psi), fd, 1e-7 * std::max(1.0, fd)) << "n=" << vg->n << " psi=" << psi;
    }
}

TEST(VanGenuchten, HeadOfWaterContentInvertsTheta) {
  for (const auto* vg : {&kColumn, &kN3})
    for (double psi : {-20.0, -2.0, -0.5, -0.01}) EXPECT_NEAR(vg->psi_of_theta(vg->theta(psi)), psi, 1e-9 * std::abs(psi));
  EXPECT_EQ(kColumn.psi_of_theta(0.25), 0.0);
}

TEST(RichardsMaterial, StorageDerivativeIsTheEffectiveCapacity) {
  // dW/dpsi = C_m + rho g S_s Se, for the closed form (n = 2) and the table (n = 3).
  for (const auto& mat : {material(kColumn, 0.73575, 1e-4, 1e-4, 1e-4),
                          material(kN3, 0.0303, 1e-5, 1e-5, 1e-5)})
    for (double psi : {-50.0, -4.0, -1.0, -0.3, -0.01, 0.2}) {
      const double e = 1e-6;
      const double fd = (mat.storage(psi + e) - mat.storage(psi - e)) / (2 * e);
      EXPECT_NEAR(mat.capacity(psi), fd, 1e-7 * std::max(1.0, fd)) << "n=" << mat.vg.n << " psi=" << psi;
    }
  // G by Simpson's rule against the table (n = 3) at psi = -3.
  const auto mat = material(kN3, 0.0303, 1e-5, 1e-5, 1e-5);
  const int n = 20000;
  double s = 0;
  for (int k = 0; k <= n; ++k) s += (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2)) * kN3.Se(-3.0 * k / n);
  EXPECT_NEAR(mat.G(-3.0), -s * 3.0 / n / 3, 1e-10);
  // n = 2: G = -asinh(alpha |psi|)/alpha.
  EXPECT_NEAR(material(kColumn, 1, 1, 1, 1).G(-2.0), -std::asinh(2.0), 1e-14);
}

TEST(RichardsMaterial, HeadFromStorageInvertsStorage) {
  for (const auto& mat : {material(kColumn, 0.73575, 1e-4, 1e-4, 1e-4),
                          material(kN3, 0.0303, 1e-5, 1e-5, 1e-5)})
    for (double psi : {-300.0, -10.0, -2.0, -0.5, -1e-3, 0.0, 0.7}) {
      const double w = mat.storage(psi);
      for (double guess : {psi, -1.0, -1e5, 0.0})
        EXPECT_NEAR(mat.psi_of_storage(w, guess), psi, 1e-9 * (1 + std::abs(psi)))
            << "n=" << mat.vg.n << " psi=" << psi << " guess=" << guess;
    }
  // Above Theta_s the head is (W - Theta_s) / (rho g S_s) and Theta stays at Theta_s.
  const auto mat = material(kColumn, 0.5, 1e-4, 1e-4, 1e-4);
  EXPECT_DOUBLE_EQ(mat.psi_of_storage(0.30, -1.0), 0.1);
  EXPECT_EQ(mat.vg.theta(mat.psi_of_storage(0.30, -1.0)), 0.25);
}

// The head update's Newton solve over eight decades of suction, from the guesses a run
// gives it: the previous head just beside the root (the usual case; a root next to a
// bracket end must not send it bisecting from -1e6 m), a head from the saturated side
// (0, positive), and far ones. Sandstone-like (n = 2, Theta_r = 0, where W < 0 at
// -3.8 m), n = 3 and n = 1.3.
TEST(RichardsMaterial, HeadFromStorageOverEightDecades) {
  const double rho_g_Ss = 1000 * 9.81 * 3.09e-6;
  for (const auto& mat : {material(VanGenuchten::make(0.186, 0.0, 1.0, 2.0), rho_g_Ss, 1, 1, 1),
                          material(VanGenuchten::make(0.186, 0.01, 1.0, 3.0), rho_g_Ss, 1, 1, 1),
                          material(VanGenuchten::make(0.35, 0.05, 2.0, 1.3), rho_g_Ss, 1, 1, 1)}) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> decade(-8, 0.5);
    for (int k = 0; k < 2000; ++k) {
      const double psi = -std::pow(10.0, decade(rng)), w = mat.storage(psi);
      for (double guess : {psi * (1 + 1e-12), psi * (1 - 1e-9), 0.0, 1.0, -1e5, -1.0}) {
        int evals = 0;
        ASSERT_NEAR(mat.psi_of_storage(w, guess, &evals), psi, 1e-12 * (1 + std::abs(psi)))
            << "n=" << mat.vg.n << " psi=" << psi << " guess=" << guess;
        // From beside the root Newton converges at once (quadratically); from far, the
        // bisection in ln(1 + alpha |psi|) brings it there in a few dozen steps.
        const bool near = std::abs(guess - psi) <= 1e-9 * std::abs(psi);
        ASSERT_LE(evals, near ? 4 : 25) << "n=" << mat.vg.n << " psi=" << psi << " guess=" << guess;
      }
    }
  }
}

namespace {
// A few particles with random Richards fields: porous (0-2), fluid (3-4), impermeable (5).
struct Fields {
  std::vector<double> head;
  std::vector<float> inv_rho, kx, ky, kz, sx, sy, sz, fluid, part, porous;
  std::vector<double> x, y, z;
  RichardsFields view() const {
    return {head.data(), inv_rho.data(), kx.data(),   ky.data(),   kz.data(),     sx.data(),
            sy.data(),   sz.data(),      fluid.data(), part.data(), porous.data(), x.data(),
            y.data(),    z.data()};
  }
};
Fields random_fields(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Fields f;
  for (int i = 0; i < 6; ++i) {
    const bool por = i < 3, fl = i == 3 || i == 4;
    f.head.push_back(-3 + 4 * u(rng));
    f.inv_rho.push_back(float(1.0 / (600 + 600 * u(rng))));
    const float s[3] = {float(1e-4 * (0.5 + u(rng))), float(1e-4 * (0.5 + u(rng))), float(1e-4 * (0.5 + u(rng)))};
    const float kr = float(u(rng));
    f.kx.push_back(por ? s[0] * kr : 0); f.ky.push_back(por ? s[1] * kr : 0); f.kz.push_back(por ? s[2] * kr : 0);
    f.sx.push_back(por ? s[0] : 0); f.sy.push_back(por ? s[1] : 0); f.sz.push_back(por ? s[2] : 0);
    f.fluid.push_back(fl ? 1 : 0);
    f.part.push_back(por || fl ? 1 : 0);
    f.porous.push_back(por ? 1 : 0);
  }
  return f;
}
}  // namespace

TEST(PairConductivity, HandComputedMeans) {
  // Sides K_i = 1e-4, K_j = 4e-6 m/s (a wet and a dry particle), H_i > H_j.
  const float a = 1e-4f, b = 4e-6f;
  EXPECT_FLOAT_EQ(pair_conductivity(PairConductivity::arithmetic, a, b, 0.0, -1.0), 5.2e-5f);
  EXPECT_FLOAT_EQ(pair_conductivity(PairConductivity::harmonic, a, b, 0.0, -1.0), 2 * 4e-10f / 1.04e-4f);
  EXPECT_FLOAT_EQ(pair_conductivity(PairConductivity::geometric, a, b, 0.0, -1.0), 2e-5f);
  EXPECT_EQ(pair_conductivity(PairConductivity::upstream, a, b, 0.0, -1.0), a);   // i is upstream
  EXPECT_EQ(pair_conductivity(PairConductivity::upstream, a, b, -2.0, -1.0), b);  // j is
  EXPECT_FLOAT_EQ(pair_conductivity(PairConductivity::upstream, a, b, -1.0, -1.0), 5.2e-5f);
  // Impermeable sides (0, 0) move nothing, whatever the mean.
  for (PairConductivity m : {PairConductivity::arithmetic, PairConductivity::harmonic,
                             PairConductivity::geometric, PairConductivity::upstream})
    EXPECT_EQ(pair_conductivity(m, 0.0f, 0.0f, 0.0, -1.0), 0.0f);
  // Ordering for unequal sides: harmonic < geometric < arithmetic < max.
  EXPECT_LT(pair_conductivity(PairConductivity::harmonic, a, b, 0, 0),
            pair_conductivity(PairConductivity::geometric, a, b, 0, 0));
  EXPECT_LT(pair_conductivity(PairConductivity::geometric, a, b, 0, 0),
            pair_conductivity(PairConductivity::arithmetic, a, b, 0, 0));
}

TEST(RichardsExchange, PairFluxIsAntisymmetricToTheBit) {
  const double h = 8.55e-2;
  for (PairConductivity mean : {PairConductivity::arithmetic, PairConductivity::harmonic,
                                PairConductivity::geometric, PairConductivity::upstream}) {
  SCOPED_TRACE(pair_conductivity_name(mean));
  const RichardsExchange ex{WendlandC2::make(h), 15.625, mean};
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  for (unsigned seed = 0; seed < 20; ++seed) {
    const Fields f = random_fields(seed);
    for (std::size_t i = 0; i < 6; ++i)
      for (std::size_t j = 0; j < 6; ++j) {
        if (i == j) continue;
        const float dx = 0.05f * u(rng), dy = 0.05f * u(rng), dz = 0.05f * u(rng);
        const float r2 = dx * dx + dy * dy + dz * dz;
        const float mdx = -dx, mdy = -dy, mdz = -dz;
        const float r2b = mdx * mdx + mdy * mdy + mdz * mdz;
        float cij[2], cji[2];
        ex.pair<true, false, true>(i, f.view())(j, dx, dy, dz, r2, cij);
        ex.pair<true, false, true>(j, f.view())(i, mdx, mdy, mdz, r2b, cji);
        EXPECT_EQ(cij[0], -cji[0]) << i << "," << j;
        EXPECT_EQ(cij[1], cji[1]) << i << "," << j;
        if (mean == PairConductivity::arithmetic) {  // the compiled-in default path agrees
          float d[2];
          ex.pair(i, f.view())(j, dx, dy, dz, r2, d);
          EXPECT_EQ(d[0], cij[0]) << i << "," << j;
          EXPECT_EQ(d[1], cij[1]) << i << "," << j;
        }
        float iso_ij[2], iso_ji[2];  // the isotropic form (x components stand for all)
        ex.pair<false, false, true>(i, f.view())(j, dx, dy, dz, r2, iso_ij);
        ex.pair<false, false, true>(j, f.view())(i, mdx, mdy, mdz, r2b, iso_ji);
        // The periodic-image form from double positions, here x_i - x_j = (dx, dy, dz).
        Fields g = f;
        g.x.assign(6, 0.0); g.y.assign(6, 0.0); g.z.assign(6, 0.0);
        g.x[i] = dx; g.y[i] = dy; g.z[i] = dz;
        float im_ij[2], im_ji[2];
        ex.pair<true, true, true>(i, g.view())(j, 0, 0, 0, 0, im_ij);
        ex.pair<true, true, true>(j, g.view())(i, 0, 0, 0, 0, im_ji);
        EXPECT_EQ(im_ij[0], -im_ji[0]) << i << "," << j;
        EXPECT_NEAR(im_ij[0], cij[0], 1e-5 * std::abs(cij[0]) + 1e-30) << i << "," << j;
        EXPECT_EQ(iso_ij[0], -iso_ji[0]) << i << "," << j;
        EXPECT_EQ(iso_ij[1], iso_ji[1]) << i << "," << j;
        EXPECT_GE(cij[1], 0.0f);
        const bool exchanges = f.part[i] * f.part[j] > 0 && (f.porous[i] > 0 || f.porous[j] > 0);
        if (!exchanges) EXPECT_EQ(cij[0], 0.0f) << i << "," << j;   // fluid-fluid, impermeable
        else EXPECT_NE(cij[0], 0.0f) << i << "," << j;
      }
  }
  }
}

TEST(RichardsExchange, WaterFlowsFromHighToLowTotalHead) {
  const double h = 8.55e-2;
  const RichardsExchange ex{WendlandC2::make(h), 15.625};
  Fields f = random_fields(3);
  f.head[0] = -0.5;  // porous, higher head
  f.head[1] = -1.5;  // porous, lower
  f.head[3] = 0.0;   // fluid
  float c[2];
  ex.pair(0, f.view())(1, 0.03f, 0.0f, 0.0f, 0.03f * 0.03f, c);
  EXPECT_LT(c[0], 0.0f);  // i = 0 loses
  ex.pair(1, f.view())(0, -0.03f, 0.0f, 0.0f, 0.03f * 0.03f, c);
  EXPECT_GT(c[0], 0.0f);  // j = 1 gains
  ex.pair(3, f.view())(1, 0.0f, 0.03f, 0.0f, 0.03f * 0.03f, c);
  EXPECT_LT(c[0], 0.0f);  // free water (H = 0 here) into drier matrix
}

TEST(RichardsExchange, FluidSideUsesThePartnersSaturatedConductivity) {
  const double h = 1.0;
  const RichardsExchange ex{WendlandC2::make(h), 1.0};
  Fields f = random_fields(1);
  // Along x: porous 0 has K_s,x = sx, k_r K_s,x = kx; expect K_ij = (kx + sx)/2.
  float c[2];
  const float r = 0.4f;
  ex.pair(3, f.view())(0, r, 0.0f, 0.0f, r * r, c);
  const double K = 0.5 * (double(f.kx[0]) + double(f.sx[0]));
  const double expect = -1.0 * (double(f.inv_rho[3]) + double(f.inv_rho[0])) * K * ex.W.dWdr_over_r(r);
  EXPECT_NEAR(c[1], expect, 1e-6 * expect);
}

TEST(RichardsExchange, OperatorApproachesTheLaplacianOnALattice) {
  // Interior particle of a cubic lattice, rho = m / dx^3, H = a z^2/2 + b x: the sum of the
  // pair terms approaches K div grad H = K a (isotropic) and Kz a (anisotropic,
  // 5 min K > sum K); and sum a_ij approaches 28 K / h^2 (continuum value).
  const double dx = 2.5e-2, h = 3.42 * dx, mass = 1000 * dx * dx * dx;
  const RichardsExchange ex{WendlandC2::make(h), mass};
  for (const auto& Kdiag : {std::array<double, 3>{1e-4, 1e-4, 1e-4}, std::array<double, 3>{1e-4, 1.2e-4, 1.6e-4}}) {
    const auto mat = material(kColumn, 0.7, Kdiag[0], Kdiag[1], Kdiag[2]);
    Fields f;
    std::vector<std::array<float, 3>> rel;
    const int R = 4;
    f.head.push_back(0);
    rel.push_back({0, 0, 0});
    for (int i = -R; i <= R; ++i)
      for (int j = -R; j <= R; ++j)
        for (int k = -R; k <= R; ++k) {
          if (i == 0 && j == 0 && k == 0) continue;
          rel.push_back({float(i * dx), float(j * dx), float(k * dx)});
        }
    const double a = 2.0, b = 0.7;
    f.head.clear();
    for (auto& q : rel) f.head.push_back(0.5 * a * double(q[2]) * double(q[2]) + b * double(q[0]));
    const std::size_t n = rel.size();
    f.inv_rho.assign(n, float(dx * dx * dx / mass));
    f.kx.assign(n, float(mat.Kpair[0])); f.ky.assign(n, float(mat.Kpair[1])); f.kz.assign(n, float(mat.Kpair[2]));
    f.sx = f.kx; f.sy = f.ky; f.sz = f.kz;
    f.fluid.assign(n, 0); f.part.assign(n, 1); f.porous.assign(n, 1);
    double s0 = 0, s1 = 0, iso = 0;
    const auto p = ex.pair(0, f.view());
    const auto q = ex.pair<false>(0, f.view());
    for (std::size_t j = 1; j < n; ++j) {
      const float d[3] = {-rel[j][0], -rel[j][1], -rel[j][2]};
      const float r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (r2 >= float(h * h)) continue;
      float c[2];
      p(j, d[0], d[1], d[2], r2, c);
      s0 += c[0];
      s1 += c[1];
      q(j, d[0], d[1], d[2], r2, c);
      iso += c[0];
    }
    EXPECT_NEAR(s0, Kdiag[2] * a, 0.03 * Kdiag[2] * a);
    if (Kdiag[0] == Kdiag[2]) { EXPECT_NEAR(iso, s0, 1e-6 * std::abs(s0)); }
    // (the lattice sum falls ~9 % short of the continuum integral at h = 3.42 dx)
    if (Kdiag[0] == Kdiag[2]) { EXPECT_NEAR(s1, 28 * Kdiag[0] / (h * h), 0.12 * 28 * Kdiag[0] / (h * h)); }
  }
}
