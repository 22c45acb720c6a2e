// Time-dependent case values (docs/case-format.md, "Time-dependent values"): the scalars a
// case file gives as { schedule = [[t, value], ...] } — fluid.s_ff, a material's s_sf (e.g.
// the ramp of Eq. 6.27) and gravity.g — are piecewise-linear functions of simulated time.
// Simulation::step evaluates them at t + dt, the time of its force pass (a(t + dt)), so that
// a(t) always uses the values at t; the restart constructor evaluates them at the restart
// time. Inflow rates Q(t) are evaluated by the sources themselves (inflow_outflow.cpp).
#include "sim/simulation.hpp"

namespace pfsph {

// Sets the scheduled values in cfg_ to those at time t. True when a pairwise-force strength
// changed: the caller then refreshes the per-particle strengths (refresh_partner_constants).
bool Simulation::apply_time_dependent(double t) {
  bool strength_changed = false;
  auto update = [&](double& value, const TimeSeries& s) {
    if (s.empty()) return;
    const double now = piecewise_linear(s, t);
    if (now != value) value = now, strength_changed = true;
  };
  update(cfg_.s_ff, cfg_.s_ff_schedule);
  for (SolidMaterial& m : cfg_.materials) update(m.s_sf, m.s_sf_schedule);
  for (int a = 0; a < 3; ++a)
    if (!cfg_.g_schedule[a].empty()) cfg_.g[a] = piecewise_linear(cfg_.g_schedule[a], t);
  return strength_changed;
}

}  // namespace pfsph
