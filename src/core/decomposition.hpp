#pragma once
// Domain decomposition for several processes (MPI ranks): the domain is cut into slabs
// along one axis, each rank owning the particles whose coordinate lies in its slab. The
// cuts are placed so that each slab holds about the same work (fluid particles count 1,
// solid ones 0.02: most wall particles are never near fluid; on a rough fracture fed from
// the top, 0.1 left the lower rank idle at first, 0.65 of the threads' throughput against
// 0.91, bench/mpi_cost.sh) and no slab is thinner than
// the search radius, so that a particle's partners lie in its own or the two neighbouring
// slabs only. The first and last slab reach to -inf and +inf on a closed axis (particles
// slightly outside a wall stay owned). One rank: one slab, the whole domain. A run cuts
// them again when the work has moved (Simulation::rebalance_if_needed, rebalanced()).
#include <cstdint>
#include <string>
#include <vector>

#include "core/domain.hpp"
#include "core/particles.hpp"

namespace pfsph {

// A particle's share of a step's work, by kind and solid material (the same on every rank,
// so every rank places the same cuts).
//  - fluid: 1.
//  - an inert solid: kSolidWeight = 0.02. Most wall particles are never near fluid: they
//    cost their place in the rebuilds' sort and halo only. On a rough fracture fed from
//    the top, 0.1 left the lower rank idle at first (0.65 of the threads' throughput against
//    0.91, bench/mpi_cost.sh).
//  - a porous solid: 0.02 + kPorousWeight x the share of steps that run the Richards stage
//    (1/N with physics.richards_every = N, 1/4 taken for "auto", 1 in Richards-only mode).
//    Its exchange and head update cost about a quarter of a fluid particle-step
//    (1.5-1.7e-7 s per porous particle-step on 2 threads in three coupled cases, against
//    6.4e-7 s per fluid particle-step; docs/performance.md, "The porous matrix in the slabs' balance").
struct WorkWeights {
  static constexpr float kSolidWeight = 0.02f;
  static constexpr float kPorousWeight = 0.25f;
  std::vector<float> solid;  // by material index; a missing index: kSolidWeight
  float operator()(Kind k, std::uint16_t material) const {
    if (k == Kind::fluid) return 1.0f;
    return material < solid.size() ? solid[material] : kSolidWeight;
  }
};

// The work along the cut axis over [lo, hi), in bins of about `bin_width` (at most
// `max_bins`): each bin's summed work (WorkWeights), count of particles and lowest coordinate
// (clamped into the range). The cuts are placed
// from it at the start (summed over a build that stores nothing, or over a checkpoint's
// particles; bins a quarter of the lattice spacing, so that lattice layers fall into
// separate bins) and when the work has moved (summed over the ranks; bins a quarter of the
// search radius).
struct WorkProfile {
  double lo = 0, hi = 0;
  std::vector<double> weight;
  std::vector<std::uint64_t> count;
  std::vector<double> first;
  WorkProfile(double lo, double hi, double bin_width, std::size_t max_bins = std::size_t(1) << 16);
  std::size_t bin(double v) const;  // (v wrapped on a periodic axis; clamped into the range)
  void add(double v, float work);  // a particle at v with that work (WorkWeights)
};

struct SlabDecomposition {
  int axis = 0;                // the axis cut into slabs
  int ranks = 1, rank = 0;
  bool periodic = false;       // the domain is periodic along `axis`
  double length = 0;           // the domain's length along `axis`, m
  std::vector<double> bounds;  // ranks + 1 cuts; bounds[0] = domain lo, bounds[ranks] = hi

  bool split() const { return ranks > 1; }
  double lo() const { return bounds[std::size_t(rank)]; }
  double hi() const { return bounds[std::size_t(rank) + 1]; }
  // The rank owning coordinate v (along axis; v wrapped already on a periodic axis).
  int owner(double v) const;
  // Neighbouring ranks below and above (wrapping on a periodic axis; -1: none).
  int lower() const;
  int upper() const;
  // This rank's part of the domain: the slab on `axis` (not periodic there when split).
  Domain local_domain(const Domain& d) const;

  // Slabs of about equal work for `ranks` processes, each at least `min_width` wide, along
  // the longest axis of the domain (`axis` >= 0 forces one): cut at the edges of the
  // WorkProfile (of the particles given, in bins of min_width / 4, or as summed elsewhere):
  // each cut at the lowest coordinate in the bin that reaches the equal share. Throws
  // std::runtime_error when the domain is too short for that many slabs.
  static SlabDecomposition balanced(const Particles& p, const Domain& d, int ranks, int rank,
                                    double min_width, int axis = -1,
                                    const WorkWeights& weights = WorkWeights{});
  static SlabDecomposition balanced(const WorkProfile& work, const Domain& d, int ranks, int rank,
                                    double min_width, int axis = -1);
  // New cuts for the same axis from the work along it: weight[k] of the bin
  // [lo + k w, lo + (k + 1) w) with w = (hi - lo) / weight.size(), summed over all ranks
  // (the same on every rank); each cut at a bin edge (the bins below hold at most the equal
  // share), each slab at least min_width wide.
  SlabDecomposition rebalanced(const std::vector<double>& weight, double min_width) const;
  static int longest_axis(const Domain& d);
  // Bytes for a checkpoint, and back (the same cuts after a restart on as many ranks).
  std::string state() const;
  static SlabDecomposition from_state(const std::string& bytes, int rank);
};

}  // namespace pfsph
