#pragma once
// The processes of a run and the few collective operations the engine needs (MPI when the
// binary was built with it and started by mpirun; one process otherwise). Physics never
// sees this: only the decomposition, the halo and the runner's output use it.
//
// Reductions are deterministic: a sum is formed in rank order from the gathered values, so
// the same case on the same number of ranks gives the same result bit for bit.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace pfsph {

class Communicator {
 public:
  // One process: every collective is the identity.
  static Communicator serial() { return Communicator(); }
  // All processes of the run: MPI_COMM_WORLD when MPI was initialised (MpiSession), else serial().
  static Communicator world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  bool parallel() const { return size_ > 1; }
  // How many of the run's ranks share this rank's node (its shared-memory domain:
  // MPI_Comm_split_type with MPI_COMM_TYPE_SHARED); 1 on one process. Collective.
  int ranks_on_node() const;
  // How many of the ranks on this rank's node (itself included) give the same `key` (the
  // threads' default: ranks that share an affinity mask share its cores). Collective.
  int ranks_on_node_with(std::uint64_t key) const;

  double max(double v) const;
  double min(double v) const;
  std::uint64_t max(std::uint64_t v) const;
  bool any(bool v) const;
  // Element-wise sums, added in rank order (deterministic).
  std::vector<double> sum(const std::vector<double>& v) const;
  double sum(double v) const { return sum(std::vector<double>{v})[0]; }
  std::uint64_t sum(std::uint64_t v) const;
  // Sends `out` to rank `dest` and receives `in` from rank `source` (either may be -1: no
  // partner, nothing sent or received). Messages of any length.
  void sendrecv(int dest, const std::string& out, int source, std::string& in, int tag) const;
  // The same when the receiver knows the length: `in_size` bytes (one message each way;
  // the halo's per-step updates, whose counts the build fixed). A message of another
  // length is an error.
  void sendrecv_sized(int dest, const std::string& out, int source, std::string& in,
                      std::size_t in_size, int tag) const;
  // Every rank sends out[r] to rank r and receives in[r] from it (out.size() == size()).
  // Any lengths: above 2 GiB a rank's messages go rank to rank, in pieces.
  std::vector<std::string> alltoall(const std::vector<std::string>& out) const;
  // The root receives every rank's bytes, in rank order (others get an empty vector).
  std::vector<std::string> gather(const std::string& bytes) const;
  // The same one rank at a time: the root calls take(rank, bytes) in rank order and holds
  // only that rank's bytes meanwhile (the others' calls return when their bytes are sent).
  // (views: a rank's array goes out without a copy, and the root's own is handed on as is)
  void gather_each(std::string_view bytes, const std::function<void(int, std::string_view)>& take) const;
  // The same in pieces that each rank makes one after another: next(piece) puts the next
  // bytes of this rank's n_bytes in `piece` (at least one while any are left), and the root
  // calls take(bytes) for every piece of every rank, rank by rank. No rank holds more than
  // a piece of its part (a snapshot's arrays, made as they are written).
  void gather_pieces(std::uint64_t n_bytes, const std::function<void(std::string&)>& next,
                     const std::function<void(std::string_view)>& take) const;
  // Every rank receives the root's bytes.
  std::string broadcast(const std::string& bytes) const;
  void barrier() const;
  // Ends every process of the run (an error one rank found alone: the others would wait).
  [[noreturn]] void abort(int code) const;

 private:
  Communicator() = default;
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
  // The largest piece one MPI call carries, bytes: 2^31 - 1 (an int's count), or the
  // environment's PFSPH_MPI_MESSAGE_BYTES (tests: small cases through the large-message paths).
  std::uint64_t message_limit_ = 2147483647;
};

// MPI's lifetime for a process: initialised only when the process was started by an MPI
// launcher (mpirun / srun set PMIX_RANK, OMPI_COMM_WORLD_SIZE or PMI_SIZE), so a plain
// `pfsph run` pays nothing and needs no MPI runtime. Finalised at destruction.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  // Built with MPI support (PFSPH_HAVE_MPI)?
  static bool available();

 private:
  bool initialised_ = false;
};

}  // namespace pfsph
