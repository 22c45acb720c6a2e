#pragma once
// Helpers shared by the tests that write case files and check error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/case_file.hpp"

namespace case_test {

// Writes `text` to <build>/test-tmp/<suite>/<name>.toml and returns the path.
inline std::string write_case(const std::string& suite, const std::string& name,
                              const std::string& text) {
  const std::filesystem::path dir = std::filesystem::path(PFSPH_BINARY_DIR) / "test-tmp" / suite;
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / (name + ".toml");
  std::ofstream(p) << text;
  return p.string();
}

// 1-based line of the first line containing `needle`.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// The message of the CaseError that loading `path` raises (a test failure if none).
inline std::string error_of(const std::string& path,
                            const std::vector<std::string>& overrides = {}) {
  try {
    pfsph::load_case(path, overrides);
  } catch (const pfsph::CaseError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CaseError for " << path;
  return "";
}

}  // namespace case_test

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)
