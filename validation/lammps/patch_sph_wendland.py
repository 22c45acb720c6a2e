#!/usr/bin/env python3
"""Patch an unpacked LAMMPS source tree's SPH package to the kernel and EOS of spec §2-3.

    patch_sph_wendland.py LAMMPS_SOURCE_DIR

Why: the dissertation ran PF-SPH in a patched LAMMPS. Stock LAMMPS (29 Sep 2021 update 2, the
Debian 12 source) sums density with a "quadric" kernel (1 - r^2/h^2)^4, takes forces from the
Lucy kernel and fixes the Tait exponent at 7. For a side-by-side check of pfsph against an
independent code (validation/lammps/, study `lammps-cross-check`), the two pair styles are
changed to what spec §2-3 prescribes, and nothing else:

- pair sph/rhosum (3-D): Wendland C2, W = 21/(2 pi h^3) (1-q)^4 (1+4q), q = r/h, self term
  included (spec §3, density by summation);
- pair sph/taitwater/morris (3-D): the same kernel's dW/dr in the pressure and Morris terms,
  and P = B ((rho/rho0)^gamma - 1) with B = c^2 rho0 / gamma, gamma read once from the
  environment variable PFSPH_LMP_GAMMA (default 7, LAMMPS's own value).

Two further environment variables, read once, switch the kernels back for experiments on what
the dissertation's LAMMPS may have used (they are not the spec): PFSPH_LMP_DENSITY_KERNEL =
wendland (default) | quadric (stock sph/rhosum: 2.1541870227/h^3 (1 - r^2/h^2)^4) | lucy
(105/(16 pi h^3) (1+3q)(1-q)^3), and PFSPH_LMP_FORCE_KERNEL = wendland (default) | lucy (stock
sph/taitwater/morris). Any other value stops the run with a message.

fix sph (the integrator) gains pfsph's start-up damping, so that a damped run is one `run`:
after the final half kick of steps 1..PFSPH_LMP_DAMP_STEPS (default 0: none) it scales the
velocities by PFSPH_LMP_DAMP_FACTOR (pfsph's exp(-rate dt)), as pfsph does after its kick.
Why not in the input script: damping there takes a `set` between one-step `run`s, and every
`run`, even with `pre no`, recomputes the forces in its set-up with vest = v for the atoms a
rank owns but with the ghost atoms' vest last communicated a step earlier. Started from a
flowing state (the droplet at 4 ms, 5 steps), that put the velocities within 100 um of the
rank boundary 3.8e-4 of the largest speed from pfsph's, against 3.5e-5 (float round-off) on
one rank (`validation/lammps_cross_check.py midrun`).

The pairwise force (spec §3) needs no patch: it is a central force of r alone, given to
LAMMPS as a `pair_style table` (validation/lammps/cross_check.py writes the table).
Each replacement must match exactly once; otherwise the script stops and names it, so a
different LAMMPS version fails loudly instead of building the stock kernels.
"""
import os
import sys

# 21 / (2 pi) and 20 * 21 / (2 pi): W's prefactor, and that of (dW/dr)/r = -20 k (1-q)^3 / h^5.
WENDLAND_K = "3.3422538049298022"
WENDLAND_DK = "66.845076098596045"

KERNEL_FN = """
// pfsph cross-check patch: kernel choice from the environment (default wendland), read once.
static int pfsph_kernel_choice(const char *var, const char *const *names, int count) {
  const char *s = std::getenv(var);
  if (!s) return 0;
  for (int k = 0; k < count; ++k)
    if (std::strcmp(s, names[k]) == 0) return k;
  std::fprintf(stderr, "pfsph patch: %s='%s' is not one of the known kernels\\n", var, s);
  std::exit(2);
}
"""

GAMMA_FN = """
// pfsph cross-check patch: Tait exponent from PFSPH_LMP_GAMMA (default 7), read once.
static double pfsph_tait_gamma() {
  static const double g = [] {
    const char *s = std::getenv("PFSPH_LMP_GAMMA");
    return s ? std::atof(s) : 7.0;
  }();
  return g;
}
"""

DENSITY_KERNEL_FN = f"""
// pfsph cross-check patch: the density kernel W(r, h), h the cut-off.
static double pfsph_density_w(double r, double h) {{
  static const char *const names[] = {{"wendland", "quadric", "lucy"}};
  static const int kind = pfsph_kernel_choice("PFSPH_LMP_DENSITY_KERNEL", names, 3);
  const double q = r / h, u = 1.0 - q, h3 = h * h * h;
  if (q >= 1.0) return 0.0;
  if (kind == 0) return {WENDLAND_K} * u * u * u * u * (1.0 + 4.0 * q) / h3;
  if (kind == 1) {{ const double v = 1.0 - q * q; return 2.1541870227086614782 * v * v * v * v / h3; }}
  return 2.0889086280811262819 * (1.0 + 3.0 * q) * u * u * u / h3;
}}
"""

DAMP_FN = """
// pfsph cross-check patch: pfsph's start-up damping (v *= factor after the final kick of
// steps 1..PFSPH_LMP_DAMP_STEPS), read once from the environment.
static long pfsph_damp_steps() {
  static const long n = [] { const char *s = std::getenv("PFSPH_LMP_DAMP_STEPS"); return s ? std::atol(s) : 0L; }();
  return n;
}
static double pfsph_damp_factor() {
  static const double f = [] { const char *s = std::getenv("PFSPH_LMP_DAMP_FACTOR"); return s ? std::atof(s) : 1.0; }();
  return f;
}
"""

PATCHES = {
    "src/SPH/fix_sph.cpp": [
        ('#include "error.h"\n', '#include "error.h"\n#include <cstdlib>\n' + DAMP_FN),
        ("      v[i][0] += dtfm * f[i][0];\n"
         "      v[i][1] += dtfm * f[i][1];\n"
         "      v[i][2] += dtfm * f[i][2];\n"
         "\n"
         "      esph[i] += dtf * desph[i];\n",
         "      v[i][0] += dtfm * f[i][0];\n"
         "      v[i][1] += dtfm * f[i][1];\n"
         "      v[i][2] += dtfm * f[i][2];\n"
         "      if (update->ntimestep <= pfsph_damp_steps()) {  // pfsph patch: start-up damping\n"
         "        v[i][0] *= pfsph_damp_factor();\n"
         "        v[i][1] *= pfsph_damp_factor();\n"
         "        v[i][2] *= pfsph_damp_factor();\n"
         "      }\n"
         "\n"
         "      esph[i] += dtf * desph[i];\n"),
    ],
    "src/SPH/pair_sph_rhosum.cpp": [
        ('#include "update.h"\n', '#include "update.h"\n#include <cmath>\n#include <cstdio>\n#include <cstdlib>\n'
         '#include <cstring>\n' + KERNEL_FN + DENSITY_KERNEL_FN),
        ("          wf = 2.1541870227086614782 / (h * h * h);\n",
         "          wf = pfsph_density_w(0.0, h);  // pfsph patch: the chosen kernel's self term\n"),
        ("              wf = 1.0 - rsq * ihsq;\n"
         "              wf = wf * wf;\n"
         "              wf = wf * wf;\n"
         "              wf = 2.1541870227086614782e0 * wf * ihsq * ih;\n",
         "              wf = pfsph_density_w(sqrt(rsq), h);  // pfsph patch\n"),
    ],
    "src/SPH/pair_sph_taitwater_morris.cpp": [
        ('#include "domain.h"\n', '#include "domain.h"\n#include <cstdio>\n#include <cstdlib>\n#include <cstring>\n'
         + GAMMA_FN + KERNEL_FN),
        ("    fi = tmp * tmp * tmp;\n"
         "    fi = B[itype] * (fi * fi * tmp - 1.0) / (rho[i] * rho[i]);\n",
         "    fi = B[itype] * (pow(tmp, pfsph_tait_gamma()) - 1.0) / (rho[i] * rho[i]);  // pfsph patch\n"),
        ("        fj = tmp * tmp * tmp;\n"
         "        fj = B[jtype] * (fj * fj * tmp - 1.0) / (rho[j] * rho[j]);\n",
         "        fj = B[jtype] * (pow(tmp, pfsph_tait_gamma()) - 1.0) / (rho[j] * rho[j]);  // pfsph patch\n"),
        ("          wfd = -25.066903536973515383e0 * wfd * wfd * ihsq * ihsq * ihsq * ih;\n",
         "          // pfsph patch: Wendland C2, (dW/dr)/r = -20 k (1-q)^3 / h^5 with wfd = h - r\n"
         "          {\n"
         "            static const char *const names[] = {\"wendland\", \"lucy\"};\n"
         "            static const int kind = pfsph_kernel_choice(\"PFSPH_LMP_FORCE_KERNEL\", names, 2);\n"
         "            if (kind == 0)\n"
         f"              wfd = -{WENDLAND_DK} * wfd * wfd * wfd * ihsq * ihsq * ihsq * ihsq;\n"
         "            else\n"
         "              wfd = -25.066903536973515383e0 * wfd * wfd * ihsq * ihsq * ihsq * ih;\n"
         "          }\n"),
        ("  double B_one = soundspeed_one * soundspeed_one * rho0_one / 7.0;\n",
         "  double B_one = soundspeed_one * soundspeed_one * rho0_one / pfsph_tait_gamma();  // pfsph patch\n"),
    ],
}


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__.strip().splitlines()[2].strip())
    root = sys.argv[1]
    for rel, reps in PATCHES.items():
        path = os.path.join(root, rel)
        with open(path) as f:
            text = f.read()
        if "pfsph patch" in text:
            sys.exit(f"patch_sph_wendland: {path} is already patched")
        for old, new in reps:
            n = text.count(old)
            if n != 1:
                sys.exit(f"patch_sph_wendland: {path}: expected 1 match, found {n}, of:\n{old}")
            text = text.replace(old, new)
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
        print(f"patch_sph_wendland: patched {path}")


if __name__ == "__main__":
    main()
