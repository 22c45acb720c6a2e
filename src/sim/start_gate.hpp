#pragma once
// Start-up on several ranks (mpirun): a rank that meets bad input alone (a node that cannot
// see the case file, a --set given to one rank only) must not leave the others waiting in a
// collective for ever. Every rank passes each start-up gate once, with its own error ("" for
// none) and a fingerprint of what it read (the resolved case, the arguments that shape the
// run); the root gathers them, prints every rank's error once (naming the ranks where not
// every rank met it) or the ranks whose case or arguments differ from its own, and every
// rank learns the verdict. One process: a gate only reports its own error.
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

// 64-bit FNV-1a of `text` in hexadecimal: a fingerprint short enough to gather.
std::string fingerprint(const std::string& text);

}  // namespace pfsph
