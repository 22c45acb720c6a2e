#pragma once
// Start-up on several ranks (mpirun): a rank that meets bad input alone (a node that cannot
// see the case file, a --set given to one rank only) must not leave the others waiting in a
// collective for ever. Every rank passes each start-up gate once, with its own error ("" for
// none) and a fingerprint of what it read (the resolved case, the arguments that shape the
// run); the root gathers them, prints every rank's error once (naming the ranks where not
// every rank met it) or the ranks whose case or arguments differ from its own, and every
// rank learns the verdict. One process: a gate only reports its own error.
#include <exception>
#include <string>

#include "core/communicator.hpp"

namespace pfsph {

enum class StartVerdict {
  go,            // no rank met an error, and every rank read the same
  refused,       // refused: the root printed why (each rank exits 2)
  refused_alike  // every rank met the same error: not printed; the caller prints it as one
                 // process would (the root only)
};

// The gate (collective). `case_fingerprint` and `argument_fingerprint` are compared with
// the root's where no rank met an error (empty: not compared).
StartVerdict start_gate(const Communicator& comm, const std::string& error,
                        const std::string& case_fingerprint = {}, const std::string& argument_fingerprint = {});

// A start refused on several ranks whose reasons the root has printed (run_case: exit 2). Not
// a std::exception: the handlers that add a file's name to an error let it pass.
struct StartRefused {};

// Ends a start-up stage whose rank-local part threw `failed` (null: it did not). One process
// rethrows it; several ranks pass the start gate together: an error of every rank alike is
// rethrown (the root prints it as one process does), one of some ranks only, or ranks that
// read another case, end every rank with StartRefused, the root having said which and why.
// Collective: every rank calls it at the same point, before any collective of its own that
// the failing rank would skip (a rank that reads its own files, its share of a checkpoint,
// the particle files of a build, must pass one before the next collective).
void pass_start_gate(const Communicator& comm, const std::exception_ptr& failed, const std::string& case_fp = {},
                     const std::string& argument_fp = {});

// 64-bit FNV-1a of `text` as 16 hexadecimal digits: a fingerprint short enough to gather (and
// the CASE_FINGERPRINT label of the snapshots, docs/output.md).
std::string fingerprint(const std::string& text);

}  // namespace pfsph
