#include "core/communicator.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
#include <stdexcept>

#include "core/warning_log.hpp"

#ifdef PFSPH_HAVE_MPI
#include <mpi.h>
#endif

namespace pfsph {

#ifdef PFSPH_HAVE_MPI
namespace {
// The largest count one MPI call takes (an int): 2^31 - 1 bytes.
constexpr std::uint64_t kMaxCount = 2147483647;

bool mpi_running() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}

// PFSPH_MPI_MESSAGE_BYTES (a test's setting): messages are cut into pieces of at most this
// many bytes instead of kMaxCount, so that a small case takes the paths a large one needs.
std::uint64_t message_limit_from_environment(bool say) {
  const char* v = std::getenv("PFSPH_MPI_MESSAGE_BYTES");
  if (!v || !*v) return kMaxCount;
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v, &end, 10);
  if (*end || n == 0 || n > kMaxCount) {
    if (say)
      warn(fmt::format("PFSPH_MPI_MESSAGE_BYTES = '{}' ignored: expected a whole number of bytes from 1 to {}", v,
                       (unsigned long long)kMaxCount));
    return kMaxCount;
  }
  return n;
}

// Posts the receive of `n` bytes from `source` and the send of `n_out` bytes to `dest` in
// pieces of at most `limit` bytes each (one tag: MPI keeps their order), appending the
// requests. The piece counts match pairwise: a sender's n_out is its receiver's n. A
// message up to `limit` long, empty ones included, is one piece: what one MPI_Sendrecv
// sends and receives, so that a partner may send it that way.
// (`expected`: each request's count if it is a receive, -1 for a send)
struct Pieces {
  std::vector<MPI_Request> requests;
  std::vector<int> expected;
};
void post_pieces(const char* out, std::uint64_t n_out, int dest, char* in, std::uint64_t n, int source,
                 int tag, std::uint64_t limit, Pieces& pieces) {
  for (std::uint64_t at = 0; at == 0 || at < n; at += limit) {
    pieces.requests.emplace_back();
    pieces.expected.push_back(source == MPI_PROC_NULL ? -1 : int(std::min(limit, n - at)));
    MPI_Irecv(in + at, int(std::min(limit, n - at)), MPI_BYTE, source, tag, MPI_COMM_WORLD, &pieces.requests.back());
  }
  for (std::uint64_t at = 0; at == 0 || at < n_out; at += limit) {
    pieces.requests.emplace_back();
    pieces.expected.push_back(-1);
    MPI_Isend(out + at, int(std::min(limit, n_out - at)), MPI_BYTE, dest, tag, MPI_COMM_WORLD,
              &pieces.requests.back());
  }
}
// Waits for every piece; a piece received shorter than posted (a partner that sent another
// length) is an error, as one MPI_Sendrecv's count check makes it.
void wait_all(Pieces& pieces) {
  std::vector<MPI_Status> status(pieces.requests.size());
  MPI_Waitall(int(pieces.requests.size()), pieces.requests.data(), status.data());
  for (std::size_t k = 0; k < status.size(); ++k) {
    if (pieces.expected[k] < 0) continue;
    int got = 0;
    MPI_Get_count(&status[k], MPI_BYTE, &got);
    if (got != pieces.expected[k])
      throw std::runtime_error("MPI: a neighbour sent a message of the wrong length");
  }
  pieces.requests.clear();
  pieces.expected.clear();
}
}  // namespace

Communicator Communicator::world() {
  Communicator c;
  if (!mpi_running()) return c;
  c.mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  c.message_limit_ = message_limit_from_environment(c.rank_ == 0);
  return c;
}

int Communicator::ranks_on_node() const {
  if (!mpi_) return 1;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  int n = 1;
  MPI_Comm_size(node, &n);
  MPI_Comm_free(&node);
  return n;
}

int Communicator::ranks_on_node_with(std::uint64_t key) const {
  if (!mpi_) return 1;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  int n = 1;
  MPI_Comm_size(node, &n);
  std::vector<std::uint64_t> keys(std::size_t(n), 0);
  MPI_Allgather(&key, 1, MPI_UINT64_T, keys.data(), 1, MPI_UINT64_T, node);
  MPI_Comm_free(&node);
  return int(std::count(keys.begin(), keys.end(), key));
}

double Communicator::max(double v) const {
  if (!mpi_) return v;
  double r;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return r;
}
double Communicator::min(double v) const {
  if (!mpi_) return v;
  double r;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return r;
}
std::uint64_t Communicator::max(std::uint64_t v) const {
  if (!mpi_) return v;
  std::uint64_t r;
  MPI_Allreduce(&v, &r, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
  return r;
}
bool Communicator::any(bool v) const {
  if (!mpi_) return v;
  int a = v ? 1 : 0, r = 0;
  MPI_Allreduce(&a, &r, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return r != 0;
}
std::vector<double> Communicator::sum(const std::vector<double>& v) const {
  if (!mpi_) return v;
  const int n = int(v.size());
  std::vector<double> all(std::size_t(n) * std::size_t(size_));
  MPI_Allgather(v.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, MPI_COMM_WORLD);
  std::vector<double> s(v.size(), 0.0);
  for (int r = 0; r < size_; ++r)
    for (int k = 0; k < n; ++k) s[std::size_t(k)] += all[std::size_t(r) * std::size_t(n) + std::size_t(k)];
  return s;
}
std::uint64_t Communicator::sum(std::uint64_t v) const {
  if (!mpi_) return v;
  std::uint64_t r;
  MPI_Allreduce(&v, &r, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  return r;
}
void Communicator::sendrecv(int dest, const std::string& out, int source, std::string& in, int tag) const {
  in.clear();
  if (!mpi_) {
    if (dest >= 0 || source >= 0) throw std::logic_error("Communicator::sendrecv without MPI");
    return;
  }
  const int d = dest < 0 ? MPI_PROC_NULL : dest, s = source < 0 ? MPI_PROC_NULL : source;
  std::uint64_t n_out = out.size(), n_in = 0;
  MPI_Sendrecv(&n_out, 1, MPI_UINT64_T, d, 2 * tag, &n_in, 1, MPI_UINT64_T, s, 2 * tag,
               MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (s == MPI_PROC_NULL) n_in = 0;
  in.resize(n_in);
  // (in pieces that an int counts, when a message exceeds one)
  Pieces pieces;
  post_pieces(out.data(), d == MPI_PROC_NULL ? 0 : n_out, d, in.data(), n_in, s, 2 * tag + 1, message_limit_,
              pieces);
  wait_all(pieces);
}
void Communicator::sendrecv_sized(int dest, const std::string& out, int source, std::string& in,
                                  std::size_t in_size, int tag) const {
  if (!mpi_) {
    in.clear();
    if (dest >= 0 || source >= 0) throw std::logic_error("Communicator::sendrecv_sized without MPI");
    return;
  }
  const int d = dest < 0 ? MPI_PROC_NULL : dest, s = source < 0 ? MPI_PROC_NULL : source;
  if (s == MPI_PROC_NULL) in_size = 0;
  in.resize(in_size);
  if (out.size() <= message_limit_ && in_size <= message_limit_) {
    MPI_Status status;
    MPI_Sendrecv(out.data(), int(out.size()), MPI_BYTE, d, 2 * tag + 1, in.data(), int(in_size), MPI_BYTE, s,
                 2 * tag + 1, MPI_COMM_WORLD, &status);
    int got = 0;
    MPI_Get_count(&status, MPI_BYTE, &got);
    if (s != MPI_PROC_NULL && std::size_t(got) != in_size)
      throw std::runtime_error("halo: a neighbour sent a message of the wrong length");
    return;
  }
  // (in pieces: a piece up to the limit is what one MPI_Sendrecv sends, so the partner may
  // take either way; a piece of another length is an error, as above)
  Pieces pieces;
  post_pieces(out.data(), d == MPI_PROC_NULL ? 0 : out.size(), d, in.data(), in_size, s, 2 * tag + 1,
              message_limit_, pieces);
  wait_all(pieces);
}

std::vector<std::string> Communicator::alltoall(const std::vector<std::string>& out) const {
  if (!mpi_) return out;
  const std::size_t P = std::size_t(size_);
  std::vector<std::uint64_t> n_out(P), n_in(P);
  for (std::size_t r = 0; r < P; ++r) n_out[r] = out[r].size();
  MPI_Alltoall(n_out.data(), 1, MPI_UINT64_T, n_in.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
  std::uint64_t total_out = 0, total_in = 0;
  for (std::size_t r = 0; r < P; ++r) total_out += n_out[r], total_in += n_in[r];
  std::vector<std::string> in(P);
  // One MPI_Alltoallv while every rank's counts and displacements fit an int (a collective
  // choice: all ranks take the same way); else rank to rank, in pieces.
  if (!any(total_out > message_limit_ || total_in > message_limit_)) {
    std::vector<int> sc(P), sd(P), rc(P), rd(P);
    std::uint64_t at_out = 0, at_in = 0;
    for (std::size_t r = 0; r < P; ++r) {
      sd[r] = int(at_out); sc[r] = int(n_out[r]); at_out += n_out[r];
      rd[r] = int(at_in); rc[r] = int(n_in[r]); at_in += n_in[r];
    }
    std::string send, recv(total_in, '\0');
    send.reserve(total_out);
    for (const auto& o : out) send += o;
    MPI_Alltoallv(send.data(), sc.data(), sd.data(), MPI_BYTE, recv.data(), rc.data(), rd.data(), MPI_BYTE,
                  MPI_COMM_WORLD);
    for (std::size_t r = 0; r < P; ++r) in[r] = recv.substr(std::size_t(rd[r]), std::size_t(rc[r]));
    return in;
  }
  Pieces pieces;
  for (std::size_t r = 0; r < P; ++r) {
    in[r].resize(n_in[r]);
    if (int(r) == rank_) in[r] = out[r];
  }
  for (std::size_t r = 0; r < P; ++r)
    if (int(r) != rank_)
      post_pieces(out[r].data(), n_out[r], int(r), in[r].data(), n_in[r], int(r), 5, message_limit_, pieces);
  wait_all(pieces);
  return in;
}

void Communicator::gather_each(std::string_view bytes,
                               const std::function<void(int, std::string_view)>& take) const {
  if (!mpi_) {
    take(0, bytes);
    return;
  }
  // Rank by rank, in pieces below 1 GiB so that counts fit an int: the root holds one
  // rank's bytes at a time.
  std::uint64_t n = bytes.size();
  std::vector<std::uint64_t> sizes(static_cast<std::size_t>(size_), 0);
  MPI_Gather(&n, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  if (root()) take(0, bytes);  // (the root's own bytes are not sent)
  for (int r = 1; r < size_; ++r) {
    const std::uint64_t kChunk = std::min(std::uint64_t(1) << 30, message_limit_);
    if (rank_ == r)
      for (std::uint64_t off = 0; off < n; off += kChunk)
        MPI_Send(bytes.data() + off, int(std::min(kChunk, n - off)), MPI_BYTE, 0, 77, MPI_COMM_WORLD);
    if (root()) {
      std::string in(sizes[std::size_t(r)], '\0');
      for (std::uint64_t off = 0; off < in.size(); off += kChunk)
        MPI_Recv(in.data() + off, int(std::min<std::uint64_t>(kChunk, in.size() - off)), MPI_BYTE, r, 77,
                 MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      take(r, in);
    }
  }
}
void Communicator::gather_pieces(std::uint64_t n_bytes, const std::function<void(std::string&)>& next,
                                 const std::function<void(std::string_view)>& take) const {
  std::string piece;
  // This rank's pieces, each handed to `give` (a piece of none while bytes are owed: a
  // caller's error, which would otherwise loop for ever).
  auto make_all = [&](const std::function<void(std::string_view)>& give) {
    for (std::uint64_t made = 0; made < n_bytes; made += piece.size()) {
      next(piece);
      if (piece.empty() || piece.size() > n_bytes - made)
        throw std::logic_error("Communicator::gather_pieces: a piece of no bytes, or past the part's end");
      give(piece);
    }
  };
  if (!mpi_) {
    make_all(take);
    return;
  }
  std::uint64_t n = n_bytes;
  std::vector<std::uint64_t> sizes(static_cast<std::size_t>(size_), 0);
  MPI_Gather(&n, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  if (root()) make_all(take);
  for (int r = 1; r < size_; ++r) {
    // (each piece in messages an int counts; the root sizes each from its probe)
    if (rank_ == r)
      make_all([&](std::string_view b) {
        for (std::uint64_t at = 0; at < b.size(); at += message_limit_)
          MPI_Send(b.data() + at, int(std::min<std::uint64_t>(message_limit_, b.size() - at)), MPI_BYTE, 0, 78,
                   MPI_COMM_WORLD);
      });
    if (root()) {
      std::string in;
      for (std::uint64_t got = 0; got < sizes[std::size_t(r)]; got += in.size()) {
        MPI_Status status;
        MPI_Probe(r, 78, MPI_COMM_WORLD, &status);
        int count = 0;
        MPI_Get_count(&status, MPI_BYTE, &count);
        in.resize(std::size_t(count));
        MPI_Recv(in.data(), count, MPI_BYTE, r, 78, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        take(in);
      }
    }
  }
}
std::vector<std::string> Communicator::gather(const std::string& bytes) const {
  std::vector<std::string> out;
  gather_each(bytes, [&out](int, std::string_view b) { out.emplace_back(b); });
  return out;
}
std::string Communicator::broadcast(const std::string& bytes) const {
  if (!mpi_) return bytes;
  std::uint64_t n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  std::string s = root() ? bytes : std::string(n, '\0');
  // (in pieces that an int counts: a broadcast may carry more than 2 GiB)
  for (std::uint64_t at = 0; at < n; at += message_limit_)
    MPI_Bcast(s.data() + at, int(std::min<std::uint64_t>(message_limit_, n - at)), MPI_BYTE, 0, MPI_COMM_WORLD);
  return s;
}
void Communicator::barrier() const {
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
}
void Communicator::abort(int code) const {
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

MpiSession::MpiSession(int& argc, char**& argv) {
  // Started by a launcher? (A plain run does not initialise MPI at all.)
  const bool launched = std::getenv("PMIX_RANK") || std::getenv("OMPI_COMM_WORLD_SIZE") ||
                        std::getenv("PMI_SIZE") || std::getenv("PMI_RANK");
  if (!launched) return;
  int provided = 0;
  // Only the main thread calls MPI (outside OpenMP regions).
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  initialised_ = true;
}
MpiSession::~MpiSession() {
  if (initialised_ && mpi_running()) MPI_Finalize();
}
bool MpiSession::available() { return true; }

#else  // built without MPI: one process

Communicator Communicator::world() { return Communicator(); }
int Communicator::ranks_on_node() const { return 1; }
int Communicator::ranks_on_node_with(std::uint64_t) const { return 1; }
double Communicator::max(double v) const { return v; }
double Communicator::min(double v) const { return v; }
std::uint64_t Communicator::max(std::uint64_t v) const { return v; }
bool Communicator::any(bool v) const { return v; }
std::vector<double> Communicator::sum(const std::vector<double>& v) const { return v; }
std::uint64_t Communicator::sum(std::uint64_t v) const { return v; }
void Communicator::sendrecv(int dest, const std::string&, int source, std::string& in, int) const {
  in.clear();
  if (dest >= 0 || source >= 0) throw std::logic_error("Communicator::sendrecv without MPI");
}
void Communicator::sendrecv_sized(int dest, const std::string&, int source, std::string& in, std::size_t,
                                  int) const {
  in.clear();
  if (dest >= 0 || source >= 0) throw std::logic_error("Communicator::sendrecv_sized without MPI");
}
std::vector<std::string> Communicator::alltoall(const std::vector<std::string>& out) const { return out; }
void Communicator::gather_each(std::string_view bytes,
                               const std::function<void(int, std::string_view)>& take) const {
  take(0, bytes);
}
void Communicator::gather_pieces(std::uint64_t n_bytes, const std::function<void(std::string&)>& next,
                                 const std::function<void(std::string_view)>& take) const {
  std::string piece;
  for (std::uint64_t made = 0; made < n_bytes; made += piece.size()) {
    next(piece);
    if (piece.empty() || piece.size() > n_bytes - made)
      throw std::logic_error("Communicator::gather_pieces: a piece of no bytes, or past the part's end");
    take(piece);
  }
}
std::vector<std::string> Communicator::gather(const std::string& bytes) const { return {bytes}; }
std::string Communicator::broadcast(const std::string& bytes) const { return bytes; }
void Communicator::barrier() const {}
void Communicator::abort(int code) const { std::exit(code); }
MpiSession::MpiSession(int&, char**&) {
  // Started by mpirun on several processes, this build would run the case once per process,
  // each writing the same output: refuse.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v); n && std::atoi(n) > 1) {
      std::fprintf(stderr, "pfsph: error: this pfsph was built without MPI (libopenmpi-dev "
                           "missing at build time: run `make build` again after "
                           "scripts/install-deps.sh); run it without mpirun\n");
      std::exit(2);
    }
}
MpiSession::~MpiSession() {}
bool MpiSession::available() { return false; }

#endif

}  // namespace pfsph
