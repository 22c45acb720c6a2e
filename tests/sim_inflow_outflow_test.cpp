// Inflow sources, outflow sinks and escape removal (sim/inflow_outflow.hpp): the requested
// volume and its schedule, free-site selection, removal counters, the volume an active source
// injects, restart equivalence and thread-count independence with a source and a sink.
#include <gtest/gtest.h>

#include <omp.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <set>

#include "case_test_util.hpp"
#include "geometry/bodies.hpp"
#include "geometry/fracture.hpp"
#include "io/checkpoint.hpp"
#include "sim/inflow_outflow.hpp"
#include "sim/simulation.hpp"
#include "sim_test_util.hpp"

using namespace pfsph;

namespace {

constexpr double kDx = 5e-5;
constexpr double kV0 = kDx * kDx * kDx;

InflowSpec source(Vec3 lo, Vec3 hi, double q) {
  InflowSpec f;
  f.name = "src";
  f.lo = lo;
  f.hi = hi;
  f.schedule = {{0.0, q}};
  f.spacing = kDx;
  f.min_distance = 0.9 * kDx;
  f.jitter = 0.02;
  return f;
}

// A falling column: a fluid block moving down at 1 m/s into a sink below y = 2e-4, fed from
// a source near the top; periodic in x and z, no solids (then nothing but the flows changes
// the particle count).
CaseConfig column_case() {
  CaseConfig c = test::water_case(kDx);
  c.materials.clear();
  c.g = {0, -9.81, 0};
  c.periodic[0] = c.periodic[2] = true;
  c.lo = {0, 0, 0};
  c.hi = {12 * kDx, 1.2e-3, 8 * kDx};
  BodySpec block = test::box_body("block", "fluid", {0, 2.0e-4, 0}, {12 * kDx, 4.0e-4, 8 * kDx});
  block.velocity = {0, -1.0, 0};
  c.bodies = {block};
  InflowSpec f = source({0, 9e-4, 0}, {12 * kDx, 1.0e-3, 8 * kDx}, 1e-7);  // ~2.5 per step
  f.velocity = {0, -1.0, 0};
  c.inflows = {f};
  OutflowSpec o;
  o.name = "bottom";
  o.region.shape = "plane";
  o.region.axis = 1;
  o.region.position = 2.0e-4;
  o.region.below = true;
  c.outflows = {o};
  return c;
}

using test::expect_same_particles;

Domain domain_of(const CaseConfig& c);

}  // namespace

TEST(InflowOutflow, RequestedVolumeFollowsTheSchedule) {
  InflowSpec f = source({0, 0, 0}, {1, 1, 1}, 2.0);
  EXPECT_DOUBLE_EQ(requested_volume(f, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(requested_volume(f, 3.0), 6.0);  // Q t
  f.start = 1.0;
  f.end = 2.5;
  EXPECT_DOUBLE_EQ(requested_volume(f, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(requested_volume(f, 2.0), 2.0);
  EXPECT_DOUBLE_EQ(requested_volume(f, 9.0), 3.0);  // nothing after end
  // Piecewise linear: 0 -> 2 over [1, 2], 2 -> 0 over [2, 4], constant 0 after, 0 before.
  InflowSpec g = source({0, 0, 0}, {1, 1, 1}, 0.0);
  g.schedule = {{1.0, 0.0}, {2.0, 2.0}, {4.0, 0.0}};
  EXPECT_DOUBLE_EQ(inflow_rate(g, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(inflow_rate(g, 1.5), 1.0);
  EXPECT_DOUBLE_EQ(inflow_rate(g, 3.0), 1.0);
  EXPECT_DOUBLE_EQ(inflow_rate(g, 9.0), 0.0);
  EXPECT_DOUBLE_EQ(requested_volume(g, 1.5), 0.25);  // triangle 0.5 * 0.5 * 1
  EXPECT_DOUBLE_EQ(requested_volume(g, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(requested_volume(g, 3.0), 2.5);
  EXPECT_DOUBLE_EQ(requested_volume(g, 10.0), 3.0);
  // Constant beyond the ends: Q = 1 before t = 1 and after t = 2.
  InflowSpec k = source({0, 0, 0}, {1, 1, 1}, 0.0);
  k.schedule = {{1.0, 1.0}, {2.0, 3.0}};
  EXPECT_DOUBLE_EQ(requested_volume(k, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(requested_volume(k, 2.0), 3.0);
  EXPECT_DOUBLE_EQ(requested_volume(k, 4.0), 9.0);
}

TEST(InflowOutflow, FreeSitesKeepTheMinimumDistance) {
  // A 10 x 10 x 10 site box half filled with random particles (fluid and solid), plus
  // images-to-be beyond its faces.
  const InflowSpec f = source({0, 0, 0}, {10 * kDx, 10 * kDx, 10 * kDx}, 0.0);
  Particles p;
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-kDx, 11 * kDx);
  for (int k = 0; k < 400; ++k)
    p.add(k % 3 ? Kind::fluid : Kind::solid, u(gen), u(gen), u(gen));
  SplitMix64 rng{42};
  const auto sites = choose_free_sites(f, p, Domain{}, 1000, rng);
  ASSERT_GT(sites.size(), 50u);
  EXPECT_LT(sites.size(), 1000u);  // the box holds 1000 sites, not all free
  const double md2 = f.min_distance * f.min_distance;
  for (std::size_t a = 0; a < sites.size(); ++a) {
    for (int ax = 0; ax < 3; ++ax) {
      EXPECT_GE(sites[a][ax], f.lo[ax]);
      EXPECT_LT(sites[a][ax], f.hi[ax]);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 d = sites[a] - Vec3{p.x[i], p.y[i], p.z[i]};
      ASSERT_GE(dot(d, d), md2) << "site " << a << " particle " << i;
    }
    for (std::size_t b = 0; b < a; ++b) {
      const Vec3 d = sites[a] - sites[b];
      ASSERT_GE(dot(d, d), md2) << "sites " << a << " " << b;
    }
  }
  // Lattice-like: every site within jitter * spacing of a lattice site.
  for (const Vec3& s : sites)
    for (int ax = 0; ax < 3; ++ax) {
      const double off = s[ax] / kDx - 0.5;
      EXPECT_LE(std::abs(off - std::round(off)), f.jitter + 1e-9);
    }
  // The same generator state gives the same sites; another gives others.
  SplitMix64 same{42}, other{43};
  EXPECT_EQ(choose_free_sites(f, p, Domain{}, 1000, same).front().x, sites.front().x);
  const auto o = choose_free_sites(f, p, Domain{}, 1000, other);
  EXPECT_NE(o.front().x, sites.front().x);
  // A source's SiteOrder, made once, gives the same sites as one made per call.
  const SiteOrder order = SiteOrder::of(f);
  SplitMix64 cached{42};
  const auto again = choose_free_sites(f, p, Domain{}, 1000, cached, {}, &order);
  ASSERT_EQ(again.size(), sites.size());
  for (std::size_t a = 0; a < sites.size(); ++a)
    for (int ax = 0; ax < 3; ++ax) EXPECT_EQ(again[a][ax], sites[a][ax]);
  EXPECT_EQ(cached.state, rng.state);  // (the same draws)
  // No more than asked for; an empty neighbourhood gives every site.
  SplitMix64 r3{1};
  EXPECT_EQ(choose_free_sites(f, p, Domain{}, 7, r3).size(), 7u);
  SplitMix64 r4{1};
  EXPECT_EQ(choose_free_sites(f, Particles{}, Domain{}, 5000, r4).size(), 1000u);
}

// Across a periodic side the sites keep the distance from each other's images too: a
// 9.6 dx periodic box holds 10 lattice sites a row, the last 0.6 dx from the first's image.
TEST(InflowOutflow, FreeSitesKeepTheDistanceAcrossPeriodicSides) {
  InflowSpec f = source({0, 0, 0}, {9.6 * kDx, kDx, kDx}, 0.0);
  f.jitter = 0;
  Domain d;
  d.hi[0] = 9.6 * kDx; d.hi[1] = d.hi[2] = 1.0;
  SplitMix64 rng{5};
  EXPECT_EQ(choose_free_sites(f, Particles{}, d, 100, rng).size(), 10u);  // closed: all
  d.periodic[0] = true;
  const auto sites = choose_free_sites(f, Particles{}, d, 100, rng);
  EXPECT_EQ(sites.size(), 9u);  // one of the two facing sites is left out
  for (std::size_t a = 0; a < sites.size(); ++a)
    for (std::size_t b = 0; b < a; ++b) {
      double dx = std::abs(sites[a].x - sites[b].x);
      dx = std::min(dx, d.length(0) - dx);
      EXPECT_GE(dx, f.min_distance) << a << " " << b;
    }
}

// fill = "layers": the most downstream layer of free sites first, at random within it.
TEST(InflowOutflow, LayersFillFromTheDownstreamFace) {
  InflowSpec f = source({0, 0, 0}, {10 * kDx, 4 * kDx, 10 * kDx}, 0.0);
  f.downstream = {0, -1, 0};
  Particles p;
  p.add(Kind::fluid, 5.5 * kDx, 0.5 * kDx, 5.5 * kDx);  // takes one bottom site
  SplitMix64 rng{9};
  const auto sites = choose_free_sites(f, p, Domain{}, 150, rng);
  ASSERT_EQ(sites.size(), 150u);
  std::size_t bottom = 0, second = 0;
  for (const Vec3& s : sites) {
    bottom += s.y < kDx;
    second += s.y >= kDx && s.y < 2 * kDx;
  }
  EXPECT_EQ(bottom, 99u);   // the whole bottom layer but the taken site
  EXPECT_EQ(second, 51u);   // then the next layer
  // At random within the layer, not a sweep: the first sites are not in lattice order.
  bool sorted = true;
  for (int k = 1; k < 8; ++k) sorted = sorted && sites[k].x + 10 * sites[k].z > sites[k - 1].x + 10 * sites[k - 1].z;
  EXPECT_FALSE(sorted);
  // Upwards flow fills from the top.
  f.downstream = {0, 1, 0};
  SplitMix64 rng2{9};
  for (const Vec3& s : choose_free_sites(f, p, Domain{}, 100, rng2)) EXPECT_GT(s.y, 3 * kDx);
}

TEST(InflowOutflow, RemoveLocalsKeepsOrder) {
  Particles p;
  for (int k = 0; k < 10; ++k) p.add(Kind::fluid, k, 0, 0);
  p.remove_locals({0, 3, 4, 9});
  ASSERT_EQ(p.n_local, 6u);
  ASSERT_EQ(p.size(), 6u);
  EXPECT_EQ(p.vbx.size(), 6u);
  const std::vector<std::uint64_t> ids(p.id.begin(), p.id.end());
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 5, 6, 7, 8}));
  EXPECT_EQ(p.x[2], 5.0);
  p.remove_locals({});
  EXPECT_EQ(p.n_local, 6u);
  EXPECT_THROW(p.remove_locals({2, 1}), std::invalid_argument);
  EXPECT_THROW(p.remove_locals({6}), std::invalid_argument);
}

// The injected volume trails Q t by less than one particle volume at every step, the counts
// add up, inserted particles get fresh ids, rho0 and the source's velocity; removed ones are
// counted per sink.
TEST(InflowOutflow, VolumeFollowsQtAndCountsAddUp) {
  const CaseConfig c = column_case();
  Simulation sim(c);
  const std::size_t n0 = sim.particles().n_local;
  std::set<std::uint64_t> ids(sim.particles().id.begin(),
                              sim.particles().id.begin() + long(n0));
  std::uint64_t injected_before = 0;
  for (int k = 0; k < 60; ++k) {
    sim.step();
    ASSERT_TRUE(sim.check_health().ok) << sim.check_health().reason;
    const InflowOutflow& f = sim.flows();
    const double req = f.requested_volume(sim.time());
    const double inj = double(f.n_injected()) * kV0;
    ASSERT_GE(req - inj, -1e-9 * kV0) << "step " << k;
    ASSERT_LT(req - inj, kV0 * (1 + 1e-9)) << "step " << k;
    EXPECT_DOUBLE_EQ(req, 1e-7 * sim.time());
    ASSERT_EQ(sim.particles().n_local, n0 + f.n_injected() - f.n_removed());
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_local; ++i)
      if (!ids.count(p.id[i])) {  // inserted this step
        ids.insert(p.id[i]);
        EXPECT_GE(p.id[i], n0);
        EXPECT_EQ(p.rho[i], c.rho0);
        EXPECT_EQ(p.vy[i], -1.0);
        EXPECT_GE(p.y[i], 9e-4);
        EXPECT_LT(p.y[i], 1e-3);
      }
    injected_before = f.n_injected();
  }
  EXPECT_EQ(ids.size(), n0 + injected_before);  // every id new
  EXPECT_GT(sim.flows().n_injected(), 100u);
  EXPECT_GT(sim.flows().n_removed(), 50u);       // the block's first layers went through
  const auto sinks = sim.flows().sink_reports();
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_EQ(sinks[0].n_removed, sim.flows().n_removed());
  EXPECT_DOUBLE_EQ(sinks[0].removed_volume, double(sinks[0].n_removed) * kV0);
  for (std::size_t i = 0; i < sim.particles().n_local; ++i)
    EXPECT_GE(sim.particles().y[i], 2.0e-4 - 1e-12);  // nothing left in the sink
  EXPECT_EQ(sim.next_id(), n0 + sim.flows().n_injected());
  EXPECT_EQ(sim.flows().source_reports(sim.time())[0].shortfall_steps, 0u);
}

// With batch = 4 the source inserts whole drops of 4 particles, trailing Q t by less than 4.
TEST(InflowOutflow, BatchInsertsWholeDrops) {
  CaseConfig c = column_case();
  c.inflows[0].batch = 4;
  Simulation sim(c);
  std::uint64_t before = 0;
  int drops = 0;
  for (int k = 0; k < 60; ++k) {
    sim.step();
    const InflowOutflow& f = sim.flows();
    const std::uint64_t now = f.n_injected();
    ASSERT_EQ((now - before) % 4, 0u) << "step " << k;
    drops += now > before;
    before = now;
    const double owed = f.requested_volume(sim.time()) - double(now) * kV0;
    ASSERT_GE(owed, -1e-9 * kV0) << "step " << k;
    ASSERT_LT(owed, 4 * kV0 * (1 + 1e-9)) << "step " << k;
  }
  EXPECT_GT(drops, 10);
}

// A slow source (under one particle a step) that stops once it has been asked for exactly
// 7 particles inserts all 7, though Q end falls a hair (round-off) below 7 v0: the last
// particle, owed alone, is not lost to a comparison without the floor's tolerance.
TEST(InflowOutflow, ASourceThatEndsDeliversItsLastParticle) {
  CaseConfig c = column_case();
  const double q = 1e-8;
  c.inflows[0].schedule = {{0.0, q}};
  c.inflows[0].end = 7 * kV0 / q;
  ASSERT_LT(requested_volume(c.inflows[0], 1.0) - 6 * kV0, kV0);  // the round-off at issue
  c.outflows.clear();
  Simulation sim(c);
  while (sim.time() < 1.5 * c.inflows[0].end) sim.step();
  EXPECT_EQ(sim.flows().n_injected(), 7u);
}

// A source asking for more than its box holds fills what is free and reports the shortfall.
TEST(InflowOutflow, ShortfallIsCarriedAndReported) {
  CaseConfig c = column_case();
  c.inflows[0].schedule = {{0.0, 1e-4}};  // ~2500 particles a step, 192 sites
  c.inflows[0].velocity = {0, 0, 0};
  c.outflows.clear();
  Simulation sim(c);
  for (int k = 0; k < 3; ++k) sim.step();
  const auto r = sim.flows().source_reports(sim.time())[0];
  EXPECT_EQ(r.shortfall_steps, 3u);
  EXPECT_LE(r.n_injected, 2 * 192u);  // the first fill, little room after
  EXPECT_GE(r.n_injected, 192u * 9 / 10);
  EXPECT_GT(r.requested_volume - r.injected_volume, 1000 * kV0);
}

// An absurd Q that the case file's volume check lets through (a step limit without
// time.end, before that check knew it): the owed count (8e306 particles, or infinitely many)
// is capped at the box's sites before it becomes an integer, not cast (undefined
// behaviour); the box fills and the step counts as a shortfall, as for any rate too large.
TEST(InflowOutflow, AnAbsurdRateFillsTheBoxWithoutOverflow) {
  for (const auto& [q, t] : {std::pair{1e300, 1e-6}, std::pair{1e308, 1e10}}) {
    for (const int batch : {1, 5}) {
      CaseConfig c = column_case();
      c.inflows[0].schedule = {{0.0, q}};
      c.inflows[0].batch = batch;
      c.outflows.clear();
      c.bodies.clear();
      Particles p;
      InflowOutflow flows(c);
      const auto plan = flows.plan(p, domain_of(c), t, 0.0, 0);
      const auto r = flows.source_reports(t)[0];
      EXPECT_EQ(plan.inserted.size(), 192u) << q << " " << batch;  // the box's 12 x 2 x 8 sites
      EXPECT_EQ(r.n_injected, 192u);
      EXPECT_EQ(r.shortfall_steps, 1u);
    }
  }
}

TEST(InflowOutflow, EscapeRemoveOrStop) {
  CaseConfig c = column_case();
  c.inflows.clear();
  c.outflows.clear();
  c.periodic[0] = false;  // a closed side in x; the block shoots a particle through it
  c.g = {0, 0, 0};
  c.bodies[0].velocity = {0, 0, 0};
  BodySpec bullet;
  bullet.name = "bullet"; bullet.kind = "fluid"; bullet.shape = "sphere";
  bullet.center = {11.5 * kDx, 8.25e-4, 4.5 * kDx};
  bullet.radius = 0.1 * kDx;  // one site
  bullet.velocity = {20.0, 0, 0};
  c.bodies.push_back(bullet);
  c.dt_fixed = 2e-6;  // 4e-5 m a step: out by more than cut/2 in a few steps
  {
    c.escape = "stop";
    Simulation sim(c);
    bool stopped = false;
    for (int k = 0; k < 20 && !stopped; ++k) {
      sim.step();
      stopped = !sim.check_health().ok;
    }
    ASSERT_TRUE(stopped);
    EXPECT_NE(sim.check_health().reason.find("lost particle"), std::string::npos);
  }
  {
    c.escape = "remove";
    Simulation sim(c);
    const std::size_t n0 = sim.particles().n_local;
    for (int k = 0; k < 20; ++k) {
      sim.step();
      ASSERT_TRUE(sim.check_health().ok) << sim.check_health().reason;
    }
    EXPECT_EQ(sim.flows().escaped(), 1u);
    EXPECT_EQ(sim.particles().n_local, n0 - 1);
    EXPECT_EQ(sim.flows().n_removed(), 0u);  // escapes are not sink removals
  }
}

// A run continued from a checkpoint with an active source and sink matches the uninterrupted
// run bit for bit (the counters, the generator states and the next id are in the checkpoint),
// from a checkpoint taken after a step that inserted particles (the rebuild still pending:
// engine state with the counters only) and from one after a step that did not.
TEST(InflowOutflow, RestartWithSourceAndSinkIsBitIdentical) {
  bool pending_seen = false, built_seen = false;
  // ~2.5 particles per step (every step inserts), then ~0.3 (most steps do not)
  for (const double q : {1e-7, 1.2e-8}) {
    CaseConfig c = column_case();
    c.inflows[0].schedule = {{0.0, q}};
    const int n_total = 78;
    Simulation whole(c);
    for (int k = 0; k < n_total; ++k) whole.step();
    for (int n1 = 37; n1 < 41; ++n1) {
      Simulation first(c);
      for (int k = 0; k < n1; ++k) first.step();
      ASSERT_GT(first.flows().n_injected(), 0u);
      ASSERT_GT(first.flows().n_removed(), 0u);
      (first.rebuild_pending() ? pending_seen : built_seen) = true;
      const auto next = test::restart_through_checkpoint(c, first, "pfsph_inflow_restart_test");
      Simulation& second = *next;
      for (int k = n1; k < n_total; ++k) second.step();

      EXPECT_GT(whole.flows().n_injected(), first.flows().n_injected());
      EXPECT_GT(whole.flows().n_removed(), first.flows().n_removed());
      EXPECT_EQ(second.time(), whole.time()) << "split at " << n1;
      EXPECT_EQ(second.dt(), whole.dt());
      EXPECT_EQ(second.next_id(), whole.next_id());
      EXPECT_EQ(second.flows().state(second.time()), whole.flows().state(whole.time()));
      expect_same_particles(whole.particles(), second.particles());
    }
  }
  EXPECT_TRUE(pending_seen);
  EXPECT_TRUE(built_seen);
}

namespace {

// `steps` steps of c on 1 and on 2 threads give the same particles and flow state; returns
// the 1-thread flows for the caller's checks that there was something to compare.
InflowOutflow same_on_one_and_two_threads(const CaseConfig& c, int steps) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  Simulation one(c);
  for (int k = 0; k < steps; ++k) one.step();
  omp_set_num_threads(2);
  Simulation two(c);
  for (int k = 0; k < steps; ++k) two.step();
  omp_set_num_threads(saved);
  EXPECT_EQ(one.flows().state(one.time()), two.flows().state(two.time()));
  expect_same_particles(one.particles(), two.particles());
  return one.flows();
}

}  // namespace

// Q changed on a restart applies from the restart on: the requested volume goes on from the
// checkpoint's (before, the new Q was integrated from t = 0, so a higher Q owed a backlog
// and a lower one owed nothing for a while).
TEST(InflowOutflow, RestartWithAnotherQGoesOnFromTheRequestedVolume) {
  CaseConfig c = column_case();
  const double q1 = 1e-7, q2 = 3e-7;
  c.inflows[0].schedule = {{0.0, q1}};
  Simulation first(c);
  for (int k = 0; k < 40; ++k) first.step();
  const double t0 = first.time(), v0 = first.flows().requested_volume(t0);
  EXPECT_NEAR(v0, q1 * t0, 1e-12 * q1 * t0);
  CaseConfig c2 = c;
  c2.inflows[0].schedule = {{0.0, q2}};
  const auto next = test::restart_through_checkpoint(c2, first, "pfsph_inflow_restart_q_test");
  Simulation& second = *next;
  EXPECT_EQ(second.flows().requested_volume(t0), v0);  // nothing owed at the restart
  for (int k = 0; k < 40; ++k) second.step();
  const double t1 = second.time();
  EXPECT_NEAR(second.flows().requested_volume(t1), v0 + q2 * (t1 - t0), 1e-9 * q2 * t1);
  // What was injected follows: within a particle or two of the requested volume.
  const double v_inj = double(second.flows().n_injected()) * second.flows().particle_volume();
  EXPECT_NEAR(v_inj, second.flows().requested_volume(t1), 3 * second.flows().particle_volume());
  // And a third leg with the same Q as the second is bit-identical to going on.
  Simulation& cont = second;
  const auto again = test::restart_through_checkpoint(c2, cont, "pfsph_inflow_restart_q_test2");
  EXPECT_EQ(again->flows().requested_volume(t1), cont.flows().requested_volume(t1));
  EXPECT_EQ(again->flows().state(t1), cont.flows().state(t1));
  // ... and stays so: the third leg forms the volume as the second did (from t0, not
  // afresh from t1, which differed in the last bit some steps on)
  for (int k = 0; k < 40; ++k) {
    again->step();
    cont.step();
    ASSERT_EQ(again->flows().requested_volume(again->time()), cont.flows().requested_volume(cont.time())) << k;
  }
  EXPECT_EQ(again->flows().state(again->time()), cont.flows().state(cont.time()));
}

TEST(InflowOutflow, SameResultOnOneAndTwoThreads) {
  const InflowOutflow f = same_on_one_and_two_threads(column_case(), 50);
  EXPECT_GT(f.n_injected(), 0u);
  EXPECT_GT(f.n_removed(), 0u);
}

// A sink alone removes particles without a neighbour rebuild (Simulation::remove_fluid:
// cell starts, ghosts and range tables renumbered). The density pass of a later step must
// still find every partner: each fluid particle's density equals a brute-force sum over
// all particles (periodic images in x and z), checked at steps after which nothing was
// removed (so the pass saw exactly the particles that remain).
TEST(InflowOutflow, RemovalWithoutRebuildKeepsEveryPartner) {
  CaseConfig c = column_case();
  c.inflows.clear();
  c.g = {0, 0, 0};
  c.bodies[0].velocity = {0, 0, 0};
  c.outflows[0].region.shape = "box";  // a slab inside the block: removed in the first step
  c.outflows[0].region.lo = {0, 2.9e-4, 0};
  c.outflows[0].region.hi = {12 * kDx, 3.1e-4, 8 * kDx};
  Simulation sim(c);
  const double h = c.h, m = sim.particle_mass();
  const WendlandC2 W = WendlandC2::make(h);
  const double Lx = c.hi.x - c.lo.x, Lz = c.hi.z - c.lo.z;
  std::uint64_t removed_before = 0, rebuilds_at_removal = 0;
  int checked = 0, removals_without_rebuild = 0;
  for (int s = 0; s < 30; ++s) {
    const std::uint64_t rebuilds_before = sim.rebuilds();
    sim.step();
    const std::uint64_t removed = sim.flows().n_removed();
    if (removed > removed_before) {
      // (A step may still rebuild at its start, for the displacement.)
      removals_without_rebuild += sim.rebuilds() == rebuilds_before;
      removed_before = removed;
      rebuilds_at_removal = sim.rebuilds();
      continue;
    }
    if (removed_before == 0 || sim.rebuilds() != rebuilds_at_removal) continue;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_local; ++i) {
      double sum = 0;
      for (std::size_t j = 0; j < p.n_local; ++j) {
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        dx -= Lx * std::round(dx / Lx);
        dz -= Lz * std::round(dz / Lz);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (r < h) sum += W.W(float(r));
      }
      ASSERT_NEAR(p.rho[i], m * sum, 1e-5 * p.rho[i]) << "particle " << i << " step " << s;
    }
    ++checked;
  }
  EXPECT_GT(removals_without_rebuild, 0);
  EXPECT_GT(checked, 0);
}

// Water a sink takes off a floor in the step of a rebuild (here an insertion's) leaves the
// floor's solids with no fluid within cut: the rebuild marks them inactive, and the density
// pass skips them from then on. Their density must then be their solid neighbours' sum
// alone, not what they had with the water (the Richards exchange reads a solid's 1/rho, the
// snapshots show it): each solid's density equals a brute-force sum over the solids within
// h (periodic images in x and z).
TEST(InflowOutflow, SolidsTheFluidLeftHoldTheirStaticDensity) {
  CaseConfig c = column_case();
  c.materials = {{"wall", 0.0}};
  c.g = {0, 0, 0};
  BodySpec floor = test::box_body("floor", "solid", {0, 0, 0}, {12 * kDx, 2.0e-4, 8 * kDx});
  c.bodies[0].velocity = {0, 0, 0};
  c.bodies = {floor, c.bodies[0]};  // (the water on the floor, y from 2e-4 to 4e-4)
  c.outflows[0].region.shape = "box";  // all the water: removed in the first step
  c.outflows[0].region.lo = {0, 1.99e-4, 0};
  c.outflows[0].region.hi = {12 * kDx, 4.01e-4, 8 * kDx};
  c.inflows[0].velocity = {0, 0, 0};  // (far above: its particles never come near the floor)
  Simulation sim(c);
  const double h = c.h, m = sim.particle_mass();
  const WendlandC2 W = WendlandC2::make(h);
  const double Lx = c.hi.x - c.lo.x, Lz = c.hi.z - c.lo.z;
  const std::uint64_t rebuilds0 = sim.rebuilds();
  for (int s = 0; s < 3; ++s) sim.step();
  ASSERT_GT(sim.flows().n_removed(), 0u);
  ASSERT_GT(sim.rebuilds(), rebuilds0);
  const Particles& p = sim.particles();
  std::size_t checked = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.kind[i] != Kind::solid) continue;
    double sum = 0;
    bool fluid_near = false;
    for (std::size_t j = 0; j < p.n_local; ++j) {
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      dx -= Lx * std::round(dx / Lx);
      dz -= Lz * std::round(dz / Lz);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r >= h) continue;
      if (p.kind[j] == Kind::fluid) fluid_near = true;
      else sum += W.W(float(r));
    }
    ASSERT_FALSE(fluid_near) << "solid " << i;
    ASSERT_NEAR(p.rho[i], m * sum, 1e-5 * m * sum) << "solid " << i << " at y = " << p.y[i];
    ++checked;
  }
  EXPECT_EQ(checked, std::size_t(12 * 8 * 4));
}

// ------------------------------------------------------------------ inlet buffer (mode = "buffer")
namespace {

constexpr double kBufferSites = 12 * 8;  // free sites of one layer across the column

constexpr double kBufferLo = 4e-4, kBufferHi = 6e-4;

// column_case with its source turned into a buffer 4 layers thick on top of the falling
// block (y from 4e-4 to 6e-4, so its layers continue the block's lattice), moving down at
// u = Q s / (n_site V0) = the block's speed.
CaseConfig buffer_column_case(double speed = 1.0) {
  CaseConfig c = column_case();
  InflowSpec& f = c.inflows[0];
  f.mode = "buffer";
  f.lo.y = kBufferLo;
  f.hi.y = kBufferHi;
  f.buffer_axis = 1;
  f.buffer_sign = -1;
  f.downstream = {0, -1, 0};
  f.velocity = {0, -speed, 0};
  f.schedule = {{0.0, speed * kBufferSites * kV0 / kDx}};
  return c;
}

}  // namespace

// The buffer's layers move rigidly at u through the box; a layer is released at the box's
// downstream face, so the released (injected) volume follows Q t to half a layer; the
// particles in the box are the buffer's, counted by n_created - n_injected.
TEST(InletBuffer, LayersMoveRigidlyAndReleaseQt) {
  const CaseConfig c = buffer_column_case();
  const double q = c.inflows[0].schedule[0].second, layer = kBufferSites * kV0;
  Simulation sim(c);
  const std::size_t n0 = sim.particles().n_local;
  std::uint64_t released_seen = 0;
  for (int k = 0; k < 120; ++k) {
    sim.step();
    ASSERT_TRUE(sim.check_health().ok) << sim.check_health().reason;
    const InflowOutflow& f = sim.flows();
    const double req = f.requested_volume(sim.time()), inj = double(f.n_injected()) * kV0;
    ASSERT_LE(std::abs(inj - req), 0.5 * layer * (1 + 1e-9)) << "step " << k;
    ASSERT_EQ(sim.particles().n_local, n0 + f.n_created() - f.n_removed());
    ASSERT_EQ((f.n_created() - f.n_injected()) % std::uint64_t(kBufferSites), 0u);
    // Layer centres: y = hi - s/2 - u t + j s for whole j.
    const double base = kBufferHi - 0.5 * kDx - q * sim.time() * kDx / layer;
    const Particles& p = sim.particles();
    std::uint64_t in_box = 0;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      if (!f.is_buffered(p.id[i])) continue;
      ++in_box;
      ASSERT_GE(p.id[i], n0);
      ASSERT_GT(p.y[i], kBufferLo);
      ASSERT_LT(p.y[i], kBufferHi);
      const double j = (p.y[i] - base) / kDx;
      ASSERT_NEAR(j, std::round(j), 1e-6) << "step " << k << " id " << p.id[i];
      ASSERT_DOUBLE_EQ(p.vy[i], -1.0);
      ASSERT_EQ(p.vx[i], 0.0);
      ASSERT_EQ(p.vz[i], 0.0);
    }
    ASSERT_EQ(in_box, f.n_created() - f.n_injected()) << "step " << k;
    const auto r = f.source_reports(sim.time())[0];
    ASSERT_DOUBLE_EQ(r.buffered_volume, double(in_box) * kV0);
    released_seen = f.n_injected();
  }
  EXPECT_GE(released_seen, 3 * std::uint64_t(kBufferSites));  // several layers went out
  EXPECT_GT(sim.flows().n_removed(), 0u);
}

TEST(InletBuffer, RestartIsBitIdentical) {
  const CaseConfig c = buffer_column_case();
  const int n_total = 78;
  Simulation whole(c);
  for (int k = 0; k < n_total; ++k) whole.step();
  for (int n1 : {17, 38, 40}) {
    Simulation first(c);
    for (int k = 0; k < n1; ++k) first.step();
    ASSERT_GT(first.flows().n_created(), 0u);
    const auto next = test::restart_through_checkpoint(c, first, "pfsph_buffer_restart_test");
    Simulation& second = *next;
    // The counters hold before the first step after the restart (the water balance reads
    // them), while the buffer's sites are found again only by that step.
    EXPECT_EQ(second.flows().n_created(), first.flows().n_created());
    EXPECT_EQ(second.flows().source_reports(second.time())[0].buffered_volume,
              first.flows().source_reports(first.time())[0].buffered_volume);
    for (int k = n1; k < n_total; ++k) second.step();
    EXPECT_GT(whole.flows().n_injected(), first.flows().n_injected());
    EXPECT_EQ(second.time(), whole.time()) << "split at " << n1;
    EXPECT_EQ(second.next_id(), whole.next_id());
    EXPECT_EQ(second.flows().state(second.time()), whole.flows().state(whole.time()));
    expect_same_particles(whole.particles(), second.particles());
  }
}

TEST(InletBuffer, SameResultOnOneAndTwoThreads) {
  EXPECT_GT(same_on_one_and_two_threads(buffer_column_case(), 60).n_injected(), 0u);
}

namespace {

// A pool resting on a solid floor (periodic in x and z), fed slowly from above through a
// box 4 layers thick touching the pool's surface: poured (mode "pour") or through a buffer.
CaseConfig pool_case(const std::string& mode, double speed) {
  CaseConfig c = column_case();
  c.outflows.clear();
  c.lo.y = -4 * kDx;
  c.hi.y = 8e-4;
  BodySpec floor = test::box_body("floor", "solid", {0, -3 * kDx, 0}, {12 * kDx, 0, 8 * kDx});
  BodySpec pool = c.bodies[0];
  pool.lo.y = 0; pool.hi.y = 3e-4;
  pool.velocity = {0, 0, 0};
  c.bodies = {floor, pool};
  c.materials = {{"floor", 0.5 * c.s_ff}};
  c.bodies[0].material = "floor";
  InflowSpec& f = c.inflows[0];
  f.lo.y = 3e-4;
  f.hi.y = 5e-4;
  f.velocity = {0, -speed, 0};
  f.downstream = {0, -1, 0};
  f.schedule = {{0.0, speed * kBufferSites * kV0 / kDx}};
  f.mode = mode;
  f.buffer_axis = 1;
  f.buffer_sign = -1;
  return c;
}

}  // namespace

// Why the buffer exists: a particle poured onto a free surface joins the liquid by falling
// into it, releasing about sigma dx^2 of surface energy, so a slow poured inflow keeps the
// liquid near the inlet agitated at speeds far above the inflow's. The buffer feeds the
// same Q as a liquid moving at u. Both pools get the same water (Q t to a layer); the
// released liquid's kinetic energy per unit mass after 2 ms (2 layers) is compared with
// that of the same pool unfed ("none").
TEST(InletBuffer, FeedsTheLiquidCalmerThanPouring) {
  const double u = 0.05;  // m/s: a layer (dx = 5e-5 m) per ms
  double ke[3] = {0, 0, 0};
  std::uint64_t injected[3] = {0, 0, 0};
  int m = 0;
  for (const char* mode : {"pour", "buffer", "none"}) {
    CaseConfig c = pool_case(std::string(mode) == "none" ? "pour" : mode, u);
    if (std::string(mode) == "none") c.inflows.clear();
    Simulation sim(c);
    while (sim.time() < 2e-3) {
      sim.step();
      ASSERT_TRUE(sim.check_health().ok) << mode << ": " << sim.check_health().reason;
    }
    const Particles& p = sim.particles();
    double e = 0, mass = 0;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      if (p.kind[i] != Kind::fluid || sim.flows().is_buffered(p.id[i])) continue;
      e += 0.5 * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      mass += 1;
    }
    ke[m] = e / mass;  // J/kg
    injected[m++] = c.inflows.empty() ? 0 : sim.flows().n_injected();
    std::printf("%s: injected %llu, kinetic energy per mass %.3g J/kg (rms speed %.3g m/s)\n", mode,
                (unsigned long long)sim.flows().n_injected(), ke[m - 1], std::sqrt(2 * ke[m - 1]));
  }
  // (measured: 0.514, 0.047 and 0.0485 J/kg, i.e. rms speeds of 1.01, 0.31 and 0.31 m/s;
  // the unfed pool's is its own start from the lattice)
  EXPECT_NEAR(double(injected[1]), double(injected[0]), kBufferSites);
  EXPECT_GT(ke[0], 3 * ke[2]);                        // pouring heats the pool
  EXPECT_LT(ke[1] - ke[2], 0.1 * (ke[0] - ke[2]));    // the buffer adds less than a tenth of that
}

namespace {

// A rough mated fracture (40 x 30 dx, b = 10 dx, dx = 2e-4 m, delta = 1 mm) whose walls follow
// their surface (backing = "follow"), so the space beside them is empty, and a source box over
// the top 5 dx that spans the aperture's wander in z; `source_extra` adds keys to [[inflow]].
CaseConfig follow_fracture_case(const std::string& name, const std::string& source_extra) {
  const std::string text = case_test::fracture_case(R"(roughness = "self-affine"
zeta = 0.75
delta = 1.0e-3
seed = 3
backing = "follow")",
                                                    2.4e-3, 0, R"([[inflow]]
name = "top"
lo = [0.0, 5.0e-3, -1.2e-3]
hi = [8.0e-3, 6.0e-3, 3.2e-3]
Q = 2.0e-7
velocity = [0.0, -0.1, 0.0]
)" + source_extra);
  return load_case(case_test::write_case("sim_inflow_within", name, text));
}

Domain domain_of(const CaseConfig& c) {
  Domain d;
  for (int a = 0; a < 3; ++a) {
    d.lo[a] = c.lo[a];
    d.hi[a] = c.hi[a];
    d.periodic[a] = c.periodic[a];
  }
  return d;
}

// How many of a plan's new particles lie outside the fracture's gap, of how many.
std::pair<std::size_t, std::size_t> outside_gap(const CaseConfig& c, const InflowOutflow::Plan& plan) {
  const FractureShape shape(c.bodies[0].fracture, c.dx);
  std::size_t out = 0;
  for (const auto& n : plan.inserted) out += !shape.in_gap(n.r);
  return {out, plan.inserted.size()};
}

}  // namespace

// within = "<fracture>": a poured source beside walls with backing = "follow" takes only the
// sites in the gap; without it, it also fills the empty space beside the walls.
TEST(InflowWithin, PouredSitesStayInTheGap) {
  for (const bool within : {false, true}) {
    const CaseConfig c = follow_fracture_case(within ? "within" : "anywhere",
                                              within ? "within = \"frac\"" : "");
    Particles p;
    build_bodies(c, p);
    InflowOutflow flows(c);
    // Owed at t: 2e-7 m^3/s x 0.01 s = 250 particles (the gap holds about 40 x 5 x 9 sites).
    const auto plan = flows.plan(p, domain_of(c), 0.01, 0.0, p.n_local);
    const auto [out, n] = outside_gap(c, plan);
    EXPECT_EQ(n, 250u);
    if (within) EXPECT_EQ(out, 0u);
    else EXPECT_GT(out, 50u);  // the space beside the walls is about half the box
  }
}

// Without within, such a box is warned of (check and run add it to the case's warnings),
// naming the source and the fracture; with within, or beside flat-backed walls, it is not.
TEST(InflowWithin, ABoxBesideFollowingWallsIsWarnedOf) {
  const CaseConfig c = follow_fracture_case("warn_anywhere", "");
  const auto w = sources_beside_walls(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("[[inflow]] 'top': "), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("sites of its box lie beside the walls of fracture 'frac' (backing = \"follow\""),
            std::string::npos)
      << w[0];
  EXPECT_NE(w[0].find("give within = \"frac\""), std::string::npos) << w[0];
  EXPECT_TRUE(sources_beside_walls(follow_fracture_case("warn_within", "within = \"frac\"")).empty());
  CaseConfig flat = c;
  flat.bodies[0].fracture.backing = "flat";
  EXPECT_TRUE(sources_beside_walls(flat).empty());
}

TEST(InflowWithin, BufferSitesStayInTheGap) {
  const CaseConfig c = follow_fracture_case("buffer", "within = \"frac\"\nmode = \"buffer\"");
  Particles p;
  build_bodies(c, p);
  InflowOutflow flows(c);
  const auto plan = flows.plan(p, domain_of(c), 1e-4, 0.0, p.n_local);
  const auto [out, n] = outside_gap(c, plan);
  EXPECT_GT(n, 5u * 40u);  // 5 layers of a few sites per column
  EXPECT_EQ(out, 0u);
  // Without within, the buffer's layers also cover the space beside the walls.
  const CaseConfig anywhere = follow_fracture_case("buffer_anywhere", "mode = \"buffer\"");
  InflowOutflow all(anywhere);
  const auto plan_all = all.plan(p, domain_of(anywhere), 1e-4, 0.0, p.n_local);
  EXPECT_GT(outside_gap(anywhere, plan_all).first, 0u);
}

TEST(InflowWithin, ABoxOutsideTheGapIsAnError) {
  CaseConfig c = follow_fracture_case("outside", "within = \"frac\"");
  c.inflows[0].lo.z = 3.6e-3;  // beyond wall 2 everywhere (b + delta = 3 mm)
  c.inflows[0].hi.z = 4.4e-3;
  try {
    InflowOutflow flows(c);
    ADD_FAILURE() << "no error";
  } catch (const CaseError& e) {  // (the file, line and key named, as the case reader does)
    const std::string what = e.what();
    EXPECT_NE(what.find(c.file + ":"), std::string::npos) << what;
    EXPECT_NE(what.find("key 'inflow."), std::string::npos) << what;
    EXPECT_NE(what.find("no site of the insertion box lies in the gap of fracture 'frac'"), std::string::npos)
        << what;
  }
}

namespace {

// The smallest distance between two of `pts` (minimum image across c's periodic sides), and
// how many pairs are closer than `md`.
std::pair<double, std::size_t> closest_pair(const CaseConfig& c, const std::vector<Vec3>& pts, double md) {
  double best = 1e300;
  std::size_t close = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      Vec3 d = pts[i] - pts[j];
      for (int a = 0; a < 3; ++a)
        if (c.periodic[a]) {
          const double l = c.hi[a] - c.lo[a];
          d[a] -= l * std::round(d[a] / l);
        }
      const double r = norm(d);
      best = std::min(best, r);
      close += r < md;
    }
  return {best, close};
}

std::vector<Vec3> fluid_after(const Particles& p, const InflowOutflow::Plan& plan) {
  std::vector<Vec3> pts;
  for (std::size_t i = 0; i < p.n_local; ++i)
    if (p.kind[i] == Kind::fluid) pts.push_back({p.x[i], p.y[i], p.z[i]});
  for (const auto& n : plan.inserted) pts.push_back(n.r);
  return pts;
}

}  // namespace

// Two pour sources whose boxes overlap (the second's lattice on the first's, and shifted by
// 0.3 dx, across the periodic x and z sides): the second keeps min_distance from the sites
// the first chose in the same plan, not only from the particles already there (it had put
// 47 pairs within 0.005-0.9 dx of each other).
TEST(InflowOutflow, OverlappingSourcesKeepTheMinimumDistance) {
  for (const double shift : {0.0, 0.3 * kDx}) {
    CaseConfig c = column_case();
    c.outflows.clear();
    InflowSpec a = source({0, 8e-4, 0}, {12 * kDx, 1.0e-3, 8 * kDx}, 2e-5);
    a.name = std::string(1, 'a');  // (GCC 12 warns falsely, -Wrestrict, on = "a")
    a.downstream = {0, -1, 0};
    InflowSpec b = source({shift, 8.5e-4, shift}, {12 * kDx, 1.05e-3, 8 * kDx}, 2e-5);
    b.name = std::string(1, 'b');
    b.downstream = {0, -1, 0};
    c.inflows = {a, b};
    Particles p;
    build_bodies(c, p);
    InflowOutflow flows(c);
    // Owed: 2e-5 m^3/s x 2e-6 s = 320 particles each (each box holds 384 sites, 3/4 of the
    // second's within the first).
    const auto plan = flows.plan(p, domain_of(c), 2e-6, 0.0, p.n_local);
    const auto reports = flows.source_reports(2e-6);
    EXPECT_EQ(reports[0].n_injected, 320u);
    EXPECT_GT(reports[1].n_injected, 0u);
    EXPECT_LT(reports[1].n_injected, 320u);  // the shared layers are the first's
    const auto [closest, close] = closest_pair(c, fluid_after(p, plan), a.min_distance);
    EXPECT_EQ(close, 0u) << "shift " << shift << ": closest pair " << closest / kDx << " dx";
  }
}

// A pour source after a buffer whose box it overlaps keeps away from the layers the buffer
// enters in the same plan.
TEST(InflowOutflow, APourSourceKeepsAwayFromABuffersNewLayers) {
  CaseConfig c = buffer_column_case();
  c.outflows.clear();
  InflowSpec pour = source({0.3 * kDx, kBufferLo - 2 * kDx, 0.3 * kDx}, {12 * kDx, kBufferHi, 8 * kDx}, 2e-5);
  pour.name = "pour";
  pour.downstream = {0, -1, 0};
  c.inflows.push_back(pour);
  c.bodies.clear();  // (only the new particles)
  Particles p;
  InflowOutflow flows(c);
  const auto plan = flows.plan(p, domain_of(c), 2e-6, 0.0, 0);
  ASSERT_GT(plan.inserted.size(), 4 * kBufferSites);  // the buffer's 4 layers and some poured
  const auto [closest, close] = closest_pair(c, fluid_after(p, plan), pour.min_distance);
  EXPECT_EQ(close, 0u) << "closest pair " << closest / kDx << " dx";
}

// A buffer whose box lies inside a solid has no free site: the error names the case file
// and the [[inflow]]'s line (it named the line only), like the case reader's errors.
TEST(InletBuffer, NoFreeSiteNamesTheFileAndLine) {
  const std::string text = R"([domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 1.0e-3, 1.0e-3]
[particles]
dx = 5.0e-5
h = 1.71e-4
[fluid]
c = 4.5
[time]
end = 1e-3
[[material]]
name = "rock"
[[body]]
name = "wall"
kind = "solid"
material = "rock"
lo = [0.0, 0.0, 0.0]
hi = [1.0e-3, 5.0e-4, 1.0e-3]
[[inflow]]
name = "buried"
mode = "buffer"
lo = [2.0e-4, 1.0e-4, 2.0e-4]
hi = [8.0e-4, 3.0e-4, 8.0e-4]
Q = 1.0e-8
)";
  const CaseConfig c = load_case(case_test::write_case("sim_inflow_buffer", "buried", text));
  Particles p;
  build_bodies(c, p);
  InflowOutflow flows(c);
  try {
    flows.plan(p, domain_of(c), 1e-4, 0.0, p.n_local);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(fmt::format("{}:{}: [[inflow]] 'buried': the buffer has no free site", c.file,
                                    case_test::line_of(text, "[[inflow]]"))),
              std::string::npos)
        << what;
  }
}
