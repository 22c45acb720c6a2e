// Time-dependent case values (docs/case-format.md, "Time-dependent values"): the scalars a
// case file gives as { schedule = [[t, value], ...] } — fluid.s_ff, fluid.c, fluid.mu, a
// material's s_sf (e.g. the ramp of Eq. 6.27) and isotropic K_s, gravity.g,
// physics.wall_omega, a fixed time.dt and a fixed-head body's psi — are piecewise-linear functions of simulated time
// (evaluate_schedules, io/case_config.hpp). Simulation::step evaluates them at t + dt, the
// time of its force pass (a(t + dt)), so that a(t) always uses the values at t, and the step
// after it takes time.dt and the time-step limits at its own start time; the Richards-only
// step at its start; the restart constructor at the restart time. Inflow rates Q(t) are
// evaluated by the sources themselves (inflow_outflow.cpp).
#include "sim/simulation.hpp"

namespace pfsph {

// Sets the scheduled values in cfg_ to those at time t, and the physics terms that hold a
// copy (EOS, viscosity, time-step limits, wall push, the Richards conductivities) to match.
// True when a pairwise-force strength changed: the caller then refreshes the per-particle
// strengths (refresh_partner_constants).
bool Simulation::apply_time_dependent(double t) {
  const ScheduleChanges ch = evaluate_schedules(cfg_, t);
  // (Before setup_physics, in the restart constructor, the terms are made from cfg_ anyway.)
  if (physics_ready_) {
    if (ch.physics) {
      const double P0_before = eos_.P0;
      eos_ = TaitEOS::make(cfg_.rho0, cfg_.c, cfg_.gamma, cfg_.pressure_floor);
      // A new c changes every pressure. The density pass gives the fluid and the solids near
      // it theirs; every solid gets its own here from its density, so that the solids away
      // from the fluid (whose density does not change; which they are, a rebuild in this
      // step may change) show the pressure of the EOS now in snapshots, as after a restart,
      // which makes them all from the EOS. (Those near the fluid are made again anyway.)
      // (every step of a c ramp, over millions of wall particles: on the threads)
      if (eos_.P0 != P0_before) {
        const long n_solid = long(grid_.solid_end());
#pragma omp parallel for schedule(static)
        for (long li = 0; li < n_solid; ++li) {
          const std::size_t i = std::size_t(li);
          p_.p[i] = eos_.pressure(p_.rho[i]);
          p_over_rho2_[i] = float(p_.p[i] / (p_.rho[i] * p_.rho[i]));
        }
      }
      momentum_.mu = cfg_.mu;
      limits_ = TimeStepLimits{cfg_.h, cfg_.c, cfg_.mu, cfg_.dt_safety};
      wall_.omega = cfg_.wall_omega;
    }
    if (ch.conductivity) richards_.set_conductivities(cfg_);
    // (Every time, not only on a change: a restart's constructor has evaluated the schedules
    // before the particles' held heads could follow.)
    richards_.set_held_heads(cfg_, p_);
  }
  return ch.strengths;
}

}  // namespace pfsph
