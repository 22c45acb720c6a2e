#include "sim/start_gate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <vector>

namespace pfsph {

namespace {
// One rank's entry as the root receives it: its error, then the fingerprints, each
// length-prefixed.
std::string pack(const std::string& error, const std::string& a, const std::string& b) {
  std::string out;
  for (const std::string* s : {&error, &a, &b}) out += fmt::format("{}:{}", s->size(), *s);
  return out;
}
std::vector<std::string> unpack(const std::string& in) {
  std::vector<std::string> parts;
  std::size_t at = 0;
  while (at < in.size() && parts.size() < 3) {
    const std::size_t colon = in.find(':', at);
    if (colon == std::string::npos) break;
    const std::size_t n = std::stoull(in.substr(at, colon - at));
    parts.push_back(in.substr(colon + 1, n));
    at = colon + 1 + n;
  }
  parts.resize(3);
  return parts;
}
// "rank 1", "ranks 1, 3"
std::string rank_list(const std::vector<int>& ranks) {
  std::string s = ranks.size() == 1 ? "rank " : "ranks ";
  for (std::size_t k = 0; k < ranks.size(); ++k) s += (k ? ", " : "") + std::to_string(ranks[k]);
  return s;
}
// The root's report: each distinct error once with the ranks that met it, or the ranks whose
// fingerprints differ from its own; "" when the start may go on.
std::string report(const std::vector<std::vector<std::string>>& entries, bool& alike) {
  std::map<std::string, std::vector<int>> by_error;
  for (std::size_t r = 0; r < entries.size(); ++r)
    if (!entries[r][0].empty()) by_error[entries[r][0]].push_back(int(r));
  alike = by_error.size() == 1 && by_error.begin()->second.size() == entries.size();
  std::string out;
  if (alike) return by_error.begin()->first;
  // (in rank order of each message's first rank: the lowest failing rank first)
  std::vector<std::pair<int, std::string>> order;
  for (const auto& [message, ranks] : by_error) order.push_back({ranks.front(), message});
  std::sort(order.begin(), order.end());
  for (const auto& [first, message] : order)
    out += fmt::format("pfsph: error on {}: {}\n", rank_list(by_error[message]), message);
  if (!out.empty()) {
    out += fmt::format("pfsph: error: the start is refused on all {} ranks (every rank must see the same "
                       "files and get the same arguments)\n", entries.size());
    return out;
  }
  for (int part = 1; part <= 2; ++part) {
    std::vector<int> differ;
    for (std::size_t r = 1; r < entries.size(); ++r)
      if (entries[r][std::size_t(part)] != entries[0][std::size_t(part)]) differ.push_back(int(r));
    if (differ.empty()) continue;
    out += fmt::format(
        "pfsph: error: {} {} than rank 0 ({}): every rank must run the same case; check that every node "
        "sees the same files and that mpirun gives every rank the same arguments\n",
        rank_list(differ), differ.size() == 1 ? (part == 1 ? "read another case" : "got other arguments")
                                              : (part == 1 ? "read other cases" : "got other arguments"),
        part == 1 ? "the case file with its --set values resolves to other values"
                  : "--out, --restart, --force or --max-wall-time differ");
    return out;
  }
  return "";
}
}  // namespace

std::string fingerprint(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // (FNV-1a's offset basis; a digit short before session 39)
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;  // (FNV's 64-bit prime)
  }
  return fmt::format("{:016x}", h);
}

StartVerdict start_gate(const Communicator& comm, const std::string& error, const std::string& case_fingerprint,
                        const std::string& argument_fingerprint) {
  if (!comm.parallel()) return error.empty() ? StartVerdict::go : StartVerdict::refused_alike;
  const std::vector<std::string> gathered = comm.gather(pack(error, case_fingerprint, argument_fingerprint));
  std::string verdict;  // (the root's: "g" go, "a" refused alike, "r" refused and printed)
  if (comm.root()) {
    std::vector<std::vector<std::string>> entries;
    for (const std::string& g : gathered) entries.push_back(unpack(g));
    bool alike = false;
    const std::string text = report(entries, alike);
    verdict = text.empty() ? "g" : alike ? "a" : "r";
    if (verdict == "r") std::fputs(text.c_str(), stderr);
  }
  verdict = comm.broadcast(verdict);
  return verdict == "g" ? StartVerdict::go : verdict == "a" ? StartVerdict::refused_alike : StartVerdict::refused;
}

void pass_start_gate(const Communicator& comm, const std::exception_ptr& failed, const std::string& case_fp,
                     const std::string& argument_fp) {
  if (!comm.parallel()) {
    if (failed) std::rethrow_exception(failed);
    return;
  }
  std::string error;
  if (failed) {
    try {
      std::rethrow_exception(failed);
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "an unknown error";
    }
  }
  switch (start_gate(comm, error, case_fp, argument_fp)) {
    case StartVerdict::go: return;
    case StartVerdict::refused_alike: std::rethrow_exception(failed);
    case StartVerdict::refused: throw StartRefused{};
  }
}

}  // namespace pfsph
