// The process's printed warnings (warning_log.hpp).
#include "core/warning_log.hpp"

#include <algorithm>
#include <cstdio>
#include <mutex>

namespace pfsph {

namespace {
std::mutex g_mutex;
std::vector<std::string>& said() {
  static std::vector<std::string> list;
  return list;
}
}  // namespace

void warn(const std::string& text) {
  const std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "pfsph: warning: %s\n", text.c_str());
  said().push_back(text);
}

std::vector<std::string> warnings_said() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  return said();
}

std::vector<std::string> merged_warnings(const std::vector<std::vector<std::string>>& lists) {
  std::vector<std::string> all;
  for (const auto& list : lists)
    for (const auto& w : list)
      if (std::find(all.begin(), all.end(), w) == all.end()) all.push_back(w);
  return all;
}

}  // namespace pfsph
